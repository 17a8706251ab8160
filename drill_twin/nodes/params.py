"""ROS parameters declared from the core's parameter records (one Spec, one range)."""
from __future__ import annotations

from dataclasses import fields
from typing import Any, Callable, Sequence

from rcl_interfaces.msg import FloatingPointRange, ParameterDescriptor, ParameterType, SetParametersResult
from rclpy.node import Node
from rclpy.parameter import Parameter

from ..core.params import ParameterError, from_mapping

_TYPES = {bool: ParameterType.PARAMETER_BOOL, str: ParameterType.PARAMETER_STRING,
          float: ParameterType.PARAMETER_DOUBLE, int: ParameterType.PARAMETER_INTEGER,
          tuple: ParameterType.PARAMETER_DOUBLE_ARRAY}


def descriptor(name: str, f: Any) -> ParameterDescriptor:
    spec = f.metadata['spec']
    d = ParameterDescriptor(
        name=name, type=_TYPES[type(f.default)],
        description=f'{spec.description} [{spec.unit}] (default from: {spec.source})',
        additional_constraints=f"allowed: {spec.allowed()}; "
                               f"{'changeable while running' if spec.runtime else 'read at start-up only'}",
        read_only=False)
    if isinstance(f.default, float) and spec.min is not None and spec.max is not None:
        # one-sided and open ranges are stated in additional_constraints and checked by the
        # on-set callback, whose message names the range in the parameter's units
        d.floating_point_range = [FloatingPointRange(from_value=float(spec.min), to_value=float(spec.max), step=0.0)]
    return d


ROS_OWN = {'use_sim_time', 'start_type_description_service'}   # rclpy's own, not ours


class ParameterBinding:
    """Declares the fields of several records on a node and keeps the records current.

    At start-up :meth:`load` validates everything (ParameterError names the bad value and its
    range). While running, a change is refused unless every changed field is ``runtime`` and the
    whole record stays valid; an accepted change calls ``on_change(records)``.
    """

    def __init__(self, node: Node, classes: Sequence[type]) -> None:
        self.node = node
        self.classes = list(classes)
        self.owner: dict[str, type] = {}
        for cls in self.classes:
            for f in fields(cls):
                if f.name in self.owner:
                    raise RuntimeError(f'parameter {f.name} declared twice')
                self.owner[f.name] = cls
                default = list(f.default) if isinstance(f.default, tuple) else f.default
                node.declare_parameter(f.name, default, descriptor(f.name, f))
        self.records: dict[type, Any] = {}
        self.on_change: Callable[[dict[type, Any]], None] | None = None
        self._pending: dict[type, Any] | None = None

    def load(self) -> dict[type, Any]:
        unknown = sorted(n for n in getattr(self.node, '_parameter_overrides', {})
                         if n not in self.owner and n not in ROS_OWN and not n.startswith('qos_overrides.'))
        if unknown:   # a misspelt name in a params file or on the command line would otherwise do nothing
            self.node.get_logger().warning(
                f"ignoring parameters this node does not have: {', '.join(unknown)} "
                f"(it has: {', '.join(sorted(self.owner))})")
        for cls in self.classes:
            values = {f.name: _value(self.node.get_parameter(f.name)) for f in fields(cls)}
            self.records[cls] = from_mapping(cls, values)
        self.node.add_on_set_parameters_callback(self._validate)
        self.node.add_post_set_parameters_callback(self._apply)
        return self.records

    def _validate(self, params: list[Parameter]) -> SetParametersResult:
        changes: dict[type, dict[str, Any]] = {}
        for p in params:
            cls = self.owner.get(p.name)
            if cls is None:
                continue  # e.g. use_sim_time: rclpy's own
            spec = next(f for f in fields(cls) if f.name == p.name).metadata['spec']
            if not spec.runtime:
                return SetParametersResult(successful=False, reason=(
                    f'{p.name} is read at start-up only; restart the node with the new value'))
            changes.setdefault(cls, {})[p.name] = _value(p)
        try:
            pending = {cls: from_mapping(cls, vals, base=self.records[cls]) for cls, vals in changes.items()}
        except ParameterError as exc:
            self.node.get_logger().warning(f'refused: {exc}')
            return SetParametersResult(successful=False, reason=str(exc))
        self._pending = pending
        return SetParametersResult(successful=True)

    def _apply(self, params: list[Parameter]) -> None:
        if self._pending:
            self.records.update(self._pending)
            if self.on_change is not None:
                self.on_change(self.records)
        self._pending = None


def _value(p: Parameter) -> Any:
    v = p.value
    if p.type_ == Parameter.Type.DOUBLE_ARRAY:
        return tuple(v)
    return v
