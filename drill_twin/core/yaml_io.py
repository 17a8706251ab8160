"""The one YAML loader of the project: every scenario, parameter file, study spec, bag metadata and
``--set`` value is read with :func:`load_yaml`.

It is PyYAML's safe loader, stricter where the default would run a wrong or endless job:

- a key given twice in one mapping is refused (the default keeps the last: a 5 s scenario ran 9999 s);
- aliases may expand the document to at most ``MAX_NODES`` nodes (an alias bomb of nested anchors
  otherwise grows without bound in whatever walks it);
- ``1.0e9`` and ``1e9`` are numbers, as in YAML 1.2 (YAML 1.1 reads them as strings);
- every error names its line (and column).
"""
from __future__ import annotations

import re
from typing import Any

import yaml

MAX_NODES = 100_000      # nodes of the document with every alias expanded
MAX_DEPTH = 100          # nesting of collections

FLOAT_12 = re.compile(r'''^(?:[-+]?(?:[0-9][0-9_]*)\.[0-9_]*(?:[eE][-+]?[0-9]+)?
                         |[-+]?(?:[0-9][0-9_]*)(?:[eE][-+]?[0-9]+)
                         |\.[0-9_]+(?:[eE][-+]?[0-9]+)?
                         |[-+]?\.(?:inf|Inf|INF)
                         |\.(?:nan|NaN|NAN))$''', re.X)


class YamlError(ValueError):
    """Text that is not YAML, or YAML this loader refuses; the message names the line."""


class StrictLoader(yaml.SafeLoader):
    """The safe loader refusing duplicate keys; its float resolver is YAML 1.2's."""

    def construct_mapping(self, node: yaml.MappingNode, deep: bool = False) -> dict:
        seen: dict[Any, int] = {}
        for key_node, _ in node.value:
            key = self.construct_object(key_node, deep=True)
            try:
                hash(key)
            except TypeError:
                raise yaml.constructor.ConstructorError(None, None, 'a mapping key that is not a plain value',
                                                        key_node.start_mark) from None
            if key in seen:
                raise yaml.constructor.ConstructorError(
                    None, None, f'key {key!r} given twice (first on line {seen[key] + 1})', key_node.start_mark)
            seen[key] = key_node.start_mark.line
        return super().construct_mapping(node, deep=deep)


# YAML 1.2 floats: replace the 1.1 resolver (which wants a dot and a signed exponent)
StrictLoader.yaml_implicit_resolvers = {k: [r for r in v if r[0] != 'tag:yaml.org,2002:float']
                                        for k, v in yaml.SafeLoader.yaml_implicit_resolvers.items()}
StrictLoader.add_implicit_resolver('tag:yaml.org,2002:float', FLOAT_12, list('-+0123456789.'))


def _expanded_size(node: yaml.Node) -> int:
    """Nodes of ``node`` with every alias expanded (each shared node counted once per use), or raise."""
    sizes: dict[int, int] = {}

    def size(n: yaml.Node, depth: int) -> int:
        if depth > MAX_DEPTH:
            raise YamlError(f'line {n.start_mark.line + 1}: nested deeper than {MAX_DEPTH} levels')
        if id(n) in sizes:
            return sizes[id(n)]
        sizes[id(n)] = MAX_NODES + 1   # a node reached again while it is being measured: a cycle
        if isinstance(n, yaml.MappingNode):
            total = 1 + sum(size(k, depth + 1) + size(v, depth + 1) for k, v in n.value)
        elif isinstance(n, yaml.SequenceNode):
            total = 1 + sum(size(v, depth + 1) for v in n.value)
        else:
            total = 1
        sizes[id(n)] = min(total, MAX_NODES + 1)
        return sizes[id(n)]

    return size(node, 0)


def load_yaml(text: str) -> Any:
    """The value of one YAML document, or YamlError naming the line."""
    loader = None
    try:
        loader = StrictLoader(text)
        node = loader.get_single_node()
        if node is None:
            return None
        if _expanded_size(node) > MAX_NODES:
            raise YamlError(f'more than {MAX_NODES} values with its aliases expanded (an alias bomb?)')
        return loader.construct_document(node)
    except yaml.MarkedYAMLError as exc:
        mark = exc.problem_mark or exc.context_mark
        where = f'line {mark.line + 1}, column {mark.column + 1}: ' if mark is not None else ''
        raise YamlError(f'{where}{exc.problem or exc.context}') from None
    except yaml.YAMLError as exc:
        raise YamlError(str(exc).splitlines()[0] if str(exc) else type(exc).__name__) from None
    except RecursionError:
        raise YamlError(f'nested deeper than {MAX_DEPTH} levels') from None
    finally:
        if loader is not None:
            loader.dispose()


class StrictDumper(yaml.SafeDumper):
    """The safe dumper with the loader's resolvers: a string that :func:`load_yaml` would read as a
    number (``1e9``) is written quoted."""


StrictDumper.yaml_implicit_resolvers = StrictLoader.yaml_implicit_resolvers


def dump_yaml(data: Any, **kw: Any) -> str:
    """``data`` as YAML that :func:`load_yaml` reads back as the same value (keyword arguments: yaml.dump's)."""
    return yaml.dump(data, Dumper=StrictDumper, **kw)
