"""The twin's discrete-time loop: the devices of the wiring table and the schedule that couples them.

Devices (each a sampled system with its own state):

- plant: drillstring, Eqs. (1)-(2); publishes the joint sample y_k
- friction compensator: T_lob_hat_k = T_lob(Omega1) of a friction model
- controller: PI + compensation -> torque command
- top drive: DC motor + current regulator -> delivered torque T2

Schedule (Jacobi, one sample per hop, like devices on a field bus): every device computes its
output of step k from its own state and the outputs *of step k-1* of the devices it listens
to. All four can therefore compute step k at the same time, which is what lets four processes
run one DDS hop per step instead of four. Concretely, with dt = 1/rate_hz:

    plant:       x_k    = advance(x_{k-1}, T2 = drive_{k-1}.T2, dt)
    compensator: That_k = T_lob_model(y_{k-1}.Omega1)
    controller:  (z_k, cmd_k) = PI(z_{k-1}, y_{k-1}.Omega1, That_{k-1}, Omega_ref(t_{k-1}))
    top drive:   (I_k, V_k)   = drive(I_{k-1}, cmd_{k-1}, y_{k-1}.Omega2, dt);  T2_k = K I_k

Step 0 is the initial state of every device (torque command and estimate 0). The
:func:`run_monolithic` loop (generated from the wiring, :mod:`drill_twin.core.schedule`) and the
ROS nodes execute exactly these updates through the same device kernels; the tests hold them to agree.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Mapping, Sequence

import numpy as np

from .device import NonFiniteStateError
from .params import (CompensatorParams, ControllerParams, DriveParams, DrillstringParams, FrictionParams,
                     InitialState, NoiseParams, ObserverParams, SetpointParams, TimingParams)
from .plugins import choices_of, plugged
from .schedule import compiled_loop
from .string_plant import StringPlantParams
from .wiring import PLANT_MODELS, TWIN, Wiring

__all__ = ['NonFiniteStateError', 'TwinConfig', 'Trajectory', 'run_monolithic', 'warm_up']


@dataclass(frozen=True)
class TwinConfig:
    """Every parameter of one twin run."""

    drillstring: DrillstringParams = field(default_factory=DrillstringParams)
    friction: FrictionParams = field(default_factory=FrictionParams)          # the rock (plant)
    friction_model: FrictionParams = field(default_factory=FrictionParams)    # what the compensator assumes
    drillstring_model: DrillstringParams = field(default_factory=DrillstringParams)  # what observer, controller assume
    initial: InitialState = field(default_factory=InitialState)
    drive: DriveParams = field(default_factory=DriveParams)
    controller: ControllerParams = field(default_factory=ControllerParams)
    setpoint: SetpointParams = field(default_factory=SetpointParams)
    timing: TimingParams = field(default_factory=lambda: TimingParams(clock_mode='lockstep'))
    noise: NoiseParams = field(default_factory=NoiseParams)                   # on the measured Omega2, T2
    compensator: CompensatorParams = field(default_factory=CompensatorParams)
    observer: ObserverParams = field(default_factory=ObserverParams)
    plant_model: str = 'two_inertia'                                         # a key of wiring.PLANT_MODELS
    string: StringPlantParams = field(default_factory=StringPlantParams)     # the string plant's file
    # node -> the records of the plugin device it runs (a DeviceChoice naming it among them: core/plugins.py)
    plugins: Mapping[str, Mapping[type, Any]] = field(default_factory=dict)

    @property
    def wiring(self) -> Wiring:
        """The wiring of this config's plant model, with its plugins in their places."""
        return plugged(PLANT_MODELS[self.plant_model], choices_of(self.plugins))

    def device_records(self, wiring: Wiring = TWIN) -> dict[str, dict[type, Any]]:
        """Per device of ``wiring``, its records from this config (the compensator's FrictionParams is
        ``friction_model``; a record type this config does not hold gets its defaults)."""
        by_type = {DrillstringParams: self.drillstring, FrictionParams: self.friction, InitialState: self.initial,
                   DriveParams: self.drive, ControllerParams: self.controller, SetpointParams: self.setpoint,
                   TimingParams: self.timing, NoiseParams: self.noise, CompensatorParams: self.compensator,
                   ObserverParams: self.observer, StringPlantParams: self.string}
        out = {n: {cls: by_type.get(cls) or cls() for cls in (TimingParams, *d.records)}
               for n, d in wiring.devices.items()}
        roles = wiring.roles
        if roles.estimator in out:
            out[roles.estimator][FrictionParams] = self.friction_model
        for name in (roles.estimator, roles.controller):
            if name in out and DrillstringParams in out[name]:
                out[name][DrillstringParams] = self.drillstring_model
        for name, records in self.plugins.items():
            if name in out and wiring.entry(name).plugin:
                out[name].update({cls: r for cls, r in records.items() if cls is not StringPlantParams})
        return out   # (a plugin that reads StringPlantParams reads the twin's string: it is stated once)


@dataclass
class Trajectory:
    """Everything the twin's devices output, one row per step k = 0..N (SI units): column 0 is the
    time ``t`` [s], then every signal of the wiring (``columns``), readable as attributes."""

    data: np.ndarray                      # shape (N + 1, len(columns))
    columns: tuple[str, ...] = ('t', *TWIN.signals)

    def __getattr__(self, name: str) -> np.ndarray:
        try:
            return self.data[:, self.columns.index(name)]
        except ValueError:
            raise AttributeError(name) from None


def wiring_of(records: Mapping[str, Mapping[type, Any]]) -> Wiring:
    """The wiring whose devices take these per-device records: the string plant's if the plant has a
    string file, else the two-inertia twin; with the plugins their DeviceChoice names."""
    model = 'string' if StringPlantParams in records.get(TWIN.roles.plant, {}) else 'two_inertia'
    return plugged(PLANT_MODELS[model], choices_of(records))


def run_monolithic(config: TwinConfig | Mapping[str, Mapping[type, Any]], steps: int | None = None,
                   wiring: Wiring | None = None) -> Trajectory:
    """Run the wiring's loop in this process without ROS. ``config`` is a TwinConfig or, per device,
    its records (as the nodes get them: TimingParams included); ``steps`` defaults to the duration;
    ``wiring`` defaults to the config's plant model."""
    if wiring is None:
        wiring = config.wiring if isinstance(config, TwinConfig) else wiring_of(config)
    records = config.device_records(wiring) if isinstance(config, TwinConfig) else config
    timing: TimingParams = records[wiring.clock_source][TimingParams]
    n = timing.steps if steps is None else steps
    if n < 1:
        raise ValueError(f'steps={n!r}: a monolithic run needs duration_s > 0 or steps >= 1')
    devices = wiring.devices
    xs = [devices[name].initial(records[name], timing.dt) for name in wiring.names]
    ps = [devices[name].pack(records[name], timing.dt) for name in wiring.names]
    out = np.zeros((n + 1, 1 + len(wiring.signals)))
    done = compiled_loop(wiring)(out, *xs, *ps, timing.period_ns)
    if done < n:
        raise NonFiniteStateError(f'device state not finite at step {done + 1} (t = {(done + 1) * timing.dt:.6g} s)')
    return Trajectory(out, ('t', *wiring.signals))


def warm_up(wiring: Wiring = TWIN, names: Sequence[str] | None = None) -> None:
    """Load (or compile) the kernels of the devices ``names`` (default: every device) now, so that no step
    pays for it later (numba: ~0.1-0.5 s)."""
    records = TwinConfig().device_records(wiring)
    for name in wiring.names if names is None else names:
        device = wiring.devices[name]
        device.instance(records[name], 0.01).step(0.0, np.zeros(len(device.inputs)))
