"""What a device of the twin is: parameters, state, one update and one output function, and the
named signals it reads and writes.

Every device follows python-control's pattern for a discrete-time system (``updfcn(t, x, u,
params)``, ``outfcn``), written for numba so that the nodes and the compiled monolithic loop run the
very same code:

- ``update(t, x, u, p)`` advances the state ``x`` (float64 array, in place) over one exchange
  period, with the inputs ``u`` (float64 array, one value per input signal, in ``inputs`` order)
  sampled at ``t`` [s], the time of step k-1;
- ``output(x, p, y)`` writes the device's outputs (in ``outputs`` order) into ``y``.

``pack(records, dt)`` turns the device's parameter records into the float64 vector ``p`` its
kernels read, and ``initial(records, dt)`` gives the state of step 0. A device may also take
*commands*: values an operator sends on a plain topic (``std_msgs/Float64``), which the node checks
against a parameter spec and writes into ``p`` with ``command``.

No rclpy here: a device knows nothing of topics; :mod:`drill_twin.core.wiring` says which
device feeds which.
"""
from __future__ import annotations

from collections import namedtuple
import math
import sys
from dataclasses import dataclass
from typing import Any, Callable, Mapping, Sequence

import numpy as np
from .errors import NonFiniteStateError  # noqa: F401  (defined there, for the CLI)

Records = Mapping[type, Any]


def slots(names: Sequence[str], start: int = 0) -> Any:
    """Named indices into a kernel's vector, ``start`` onwards: ``X = slots(STATE); x[X.integral]``. A namedtuple
    of ints, which numba reads as compile-time constants (so a kernel names its slots at no cost)."""
    return namedtuple('Slots', names)(*range(start, start + len(names)))


@dataclass(frozen=True)
class Signal:
    """A named quantity a device writes, with its SI unit and meaning."""

    name: str
    unit: str
    description: str
    bound: float = math.inf   # |value| a reader accepts; larger values are clamped at its input door


@dataclass(frozen=True)
class Command:
    """An operator input on a plain ``std_msgs/Float64`` topic, checked against the spec of
    ``record.field`` and applied to ``p`` by ``apply(p, value)``."""

    topic: str
    record: type
    field: str
    apply: Callable[[np.ndarray, float], None]
    description: str


@dataclass(frozen=True)
class Device:
    """One device: see the module docstring for the contract of each member."""

    name: str                                   # also the name of its ROS node and executable
    description: str
    records: tuple[type, ...]                   # parameter records (ROS parameters of its node)
    inputs: tuple[str, ...]                     # signals read (outputs of other devices), step k-1
    outputs: tuple[Signal, ...]                 # signals written, step k
    state: tuple[str, ...]                      # names of the entries of x
    pack: Callable[[Records, float], np.ndarray]
    initial: Callable[[Records, float], np.ndarray]
    update: Callable[[float, np.ndarray, np.ndarray, np.ndarray], None]
    output: Callable[[np.ndarray, np.ndarray, np.ndarray], None]
    commands: tuple[Command, ...] = ()
    finite_state: bool = True                   # a non-finite state after update is a failure
    # realtime, an input declared dead: its safe state, made from (records, dt): an object whose
    # ``inputs(newest, used, dead)`` gives the input vector to use from the newest samples, the vector
    # used the step before and which inputs are dead, and whose ``reset()`` ends the safe state
    safe_state: Callable[[Records, float], Any] | None = None
    # an along-the-device profile at a lower rate, beside the stepped outputs: (x, p) -> (positions [m],
    # speeds [rad/s], torques [N m]) at fixed points, published on ``profile_topic`` every
    # 1 / profile_rate_hz s (a sensor_msgs/JointState: one joint per point)
    profile: Callable[[np.ndarray, np.ndarray], tuple[np.ndarray, np.ndarray, np.ndarray]] | None = None
    profile_topic: str = ''
    profile_rate_hz: float = 10.0

    def profile_every(self, rate_hz: float) -> int:
        """Steps between two profile samples at exchange rate ``rate_hz`` (steps 0, n, 2n, ...)."""
        return max(1, round(rate_hz / self.profile_rate_hz))

    @property
    def output_names(self) -> tuple[str, ...]:
        return tuple(s.name for s in self.outputs)

    def instance(self, records: Records, dt: float) -> 'DeviceState':
        return DeviceState(self, records, dt)


def reference(device: Device) -> str | None:
    """``module:ATTRIBUTE`` under which ``device`` is defined (beside its update function), if any."""
    module = sys.modules.get(getattr(device.update, '__module__', ''))
    name = next((k for k, v in vars(module).items() if v is device), None) if module is not None else None
    return f'{module.__name__}:{name}' if name is not None else None


class DeviceState:
    """A device at run time: its parameter vector, state, and outputs of the current step.

    The node of a device holds one; the monolithic loop uses the same kernels on arrays of its own.
    """

    def __init__(self, device: Device, records: Records, dt: float) -> None:
        from .schedule import compiled_step
        self.device = device
        ref = reference(device)
        self._step = compiled_step(ref, device.finite_state) if ref is not None else None
        self.dt = dt
        self.records = {**{cls: cls() for cls in device.records}, **records}   # a record not given: its defaults
        self.p = device.pack(self.records, dt)
        self.x = device.initial(self.records, dt)
        self.u = np.zeros(len(device.inputs))
        self.y = np.zeros(len(device.outputs))
        self.commands: dict[str, float] = {}
        device.output(self.x, self.p, self.y)

    def set_records(self, records: Records) -> None:
        """New parameters (a runtime change): repack, keeping the operator's commands."""
        self.records = dict(records)
        p = self.device.pack(self.records, self.dt)
        for command in self.device.commands:
            if command.topic in self.commands:
                command.apply(p, self.commands[command.topic])
        self.p = p

    def command(self, command: Command, value: float) -> None:
        self.commands[command.topic] = value
        command.apply(self.p, value)

    def step(self, t: float, inputs: Any) -> np.ndarray:
        """Advance with ``inputs`` (one per input signal) sampled at ``t`` [s]; returns the outputs."""
        u = self.u
        for i, v in enumerate(inputs):
            if not math.isfinite(v):   # never into the state: the node's input door drops these first
                raise NonFiniteStateError(f'{self.device.name}: input {self.device.inputs[i]}={v!r} refused '
                                          '(not finite); the state is unchanged')
            u[i] = v
        if self._step is not None:
            ok = self._step(t, self.x, u, self.p, self.y)
        else:
            self.device.update(t, self.x, u, self.p)
            ok = not self.device.finite_state or bool(np.isfinite(self.x).all())
            if ok:
                self.device.output(self.x, self.p, self.y)
        if not ok:
            raise NonFiniteStateError(
                f'{self.device.name}: state {dict(zip(self.device.state, self.x.tolist()))} is not finite '
                f'after inputs {dict(zip(self.device.inputs, u.tolist()))}')
        return self.y

    def value(self, name: str) -> float:
        return float(self.y[self.device.output_names.index(name)])
