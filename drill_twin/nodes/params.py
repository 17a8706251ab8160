"""ROS parameters declared from the core's parameter records (one Spec, one range)."""
from __future__ import annotations

import sys
from dataclasses import fields
from typing import Any, Callable, Sequence

from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor, ParameterType, SetParametersResult
from rclpy.node import Node
from rclpy.parameter import Parameter

from ..core.config import ALL_PARAMETERS, unknown_parameter
from ..core.params import ParameterError, from_mapping, validate_value

_TYPES = {bool: ParameterType.PARAMETER_BOOL, str: ParameterType.PARAMETER_STRING,
          float: ParameterType.PARAMETER_DOUBLE, int: ParameterType.PARAMETER_INTEGER,
          tuple: ParameterType.PARAMETER_DOUBLE_ARRAY}


INT_MAX = 2**63 - 1


def descriptor(name: str, f: Any) -> ParameterDescriptor:
    """The parameter's ROS descriptor: a start-up-only parameter is read_only; a bounded number gets
    its range (an open side as the type's largest value, so rqt_reconfigure draws a slider; an
    exclusive bound is included here and refused by the on-set check, which names it)."""
    spec = f.metadata['spec']
    d = ParameterDescriptor(
        name=name, type=_TYPES[type(f.default)],
        description=f'{spec.description} [{spec.unit}] (default from: {spec.source})',
        additional_constraints=f"allowed: {spec.allowed()}; "
                               f"{'changeable while running' if spec.runtime else 'read at start-up only'}",
        read_only=not spec.runtime)
    if spec.min is None and spec.max is None or isinstance(f.default, bool):
        return d
    if isinstance(f.default, float):
        lo, hi = _bounds(spec, float, sys.float_info.max)
        d.floating_point_range = [FloatingPointRange(from_value=lo, to_value=hi, step=0.0)]
    elif isinstance(f.default, int):
        lo, hi = _bounds(spec, int, INT_MAX)
        d.integer_range = [IntegerRange(from_value=lo, to_value=hi, step=0)]
    return d


def _bounds(spec: Any, kind: type, largest: Any) -> tuple[Any, Any]:
    return (kind(spec.min) if spec.min is not None else -largest, kind(spec.max) if spec.max is not None else largest)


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
        overrides = getattr(node, '_parameter_overrides', {})
        for cls in self.classes:
            for f in fields(cls):
                if f.name in self.owner:
                    raise RuntimeError(f'parameter {f.name} declared twice')
                self.owner[f.name] = cls
                if f.name in overrides:   # ours first: the message names the range in the parameter's units
                    validate_value(cls, f.name, _value(overrides[f.name]))
                default = list(f.default) if isinstance(f.default, tuple) else f.default
                node.declare_parameter(f.name, default, descriptor(f.name, f))
        self.records: dict[type, Any] = {}
        self.on_change: Callable[[dict[type, Any]], None] | None = None
        self._pending: dict[type, Any] | None = None

    def load(self) -> dict[type, Any]:
        unknown = sorted(n for n in getattr(self.node, '_parameter_overrides', {})
                         if n not in self.owner and n not in ROS_OWN and not n.startswith('qos_overrides.'))
        # a misspelt name in a params file or on the command line would otherwise do nothing: refused,
        # unless another node of the twin has it (a /** section of a params file is for every node)
        refusal = unknown_parameter([n for n in unknown if n not in ALL_PARAMETERS], self.owner)
        if refusal is not None:
            raise ParameterError(f'{self.node.get_name()}: {refusal}')
        if unknown:
            self.node.get_logger().info(f"parameters of other nodes, not this one's: {', '.join(unknown)}")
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
            for cls, record in pending.items():   # a record may refuse a change only while running
                check = getattr(record, 'check_runtime_change', None)
                if check is not None:
                    check(self.records[cls])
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
