"""The twin's discrete-time loop: four devices and the schedule that couples them.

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
:func:`run_monolithic` loop below and the four ROS nodes execute exactly these updates through
the same kernels; the tests hold them to agree.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from .controller import controller_update
from .drive import drive_advance
from .friction import t_lob
from .jit import kernel
from .params import (ControllerParams, DriveParams, DrillstringParams, FrictionParams, InitialState,
                     SetpointParams, TimingParams)
from .plant import plant_advance
from .setpoint import SetpointProfile, setpoint_at


class NonFiniteStateError(RuntimeError):
    """The plant state became NaN or infinite (or the integrator gave up)."""


@dataclass(frozen=True)
class TwinConfig:
    """Every parameter of one twin run."""

    drillstring: DrillstringParams = field(default_factory=DrillstringParams)
    friction: FrictionParams = field(default_factory=FrictionParams)          # the rock (plant)
    friction_model: FrictionParams = field(default_factory=FrictionParams)    # what the compensator assumes
    initial: InitialState = field(default_factory=InitialState)
    drive: DriveParams = field(default_factory=DriveParams)
    controller: ControllerParams = field(default_factory=ControllerParams)
    setpoint: SetpointParams = field(default_factory=SetpointParams)
    timing: TimingParams = field(default_factory=lambda: TimingParams(clock_mode='lockstep'))


# --- devices: state + one step, shared by the nodes and (through the same kernels) the runner


def _plant_vector(d: DrillstringParams, f: FrictionParams) -> tuple[float, ...]:
    return (d.j1, d.j2, d.c1, d.c2, d.k, f.t_d, f.alpha1, f.alpha2, f.alpha3)


@dataclass
class PlantSample:
    """What the plant publishes for one step (joint_states)."""

    phi1: float      # bit angle [rad]
    phi2: float      # table angle [rad]
    omega1: float    # bit speed [rad/s]
    omega2: float    # table speed [rad/s]
    t2: float        # table torque applied over the step that ended here [N m]
    t_lob: float     # torque on bit at this sample [N m]


class Plant:
    """Drillstring state; :meth:`step` advances one exchange period."""

    def __init__(self, drillstring: DrillstringParams, friction: FrictionParams, initial: InitialState,
                 dt: float) -> None:
        self.p = _plant_vector(drillstring, friction)
        self.friction = friction
        self.dt = dt
        self.phi1, self.omega1, self.phi, self.omega2 = 0.0, initial.omega1_0, initial.phi_0, initial.omega2_0
        self.h = dt
        self.t2 = 0.0

    def sample(self) -> PlantSample:
        f = self.friction
        return PlantSample(self.phi1, self.phi1 + self.phi, self.omega1, self.omega2, self.t2,
                           t_lob(self.omega1, f.t_d, f.alpha1, f.alpha2, f.alpha3))

    def step(self, t2: float) -> PlantSample:
        """Advance with table torque ``t2`` [N m] held over one period; raises NonFiniteStateError."""
        x = plant_advance(self.phi1, self.omega1, self.phi, self.omega2, self.h, t2, self.dt, *self.p)
        if not all(math.isfinite(v) for v in x):
            raise NonFiniteStateError(
                f'plant state is not finite after applying T2={t2!r} N m to Omega1={self.omega1!r} rad/s, '
                f'phi={self.phi!r} rad, Omega2={self.omega2!r} rad/s')
        self.phi1, self.omega1, self.phi, self.omega2, self.h = x
        self.t2 = t2
        return self.sample()


class FrictionCompensator:
    """Model-based estimate T_lob_hat = T_lob(Omega1) with the compensator's own friction model."""

    def __init__(self, model: FrictionParams) -> None:
        self.model = model
        self.estimate = 0.0

    def step(self, omega1: float) -> float:
        m = self.model
        self.estimate = t_lob(omega1, m.t_d, m.alpha1, m.alpha2, m.alpha3)
        return self.estimate


class Controller:
    """PI + compensation; ``params`` and ``setpoint`` may be replaced between steps."""

    def __init__(self, params: ControllerParams, setpoint: SetpointParams, dt: float) -> None:
        self.params = params
        self.profile = SetpointProfile(setpoint)
        self.dt = dt
        self.integral = 0.0
        self.command = 0.0
        self.reference = 0.0
        self.override: float | None = None   # an operator's Omega_ref from /speed_setpoint

    def set_setpoint(self, setpoint: SetpointParams) -> None:
        self.profile = SetpointProfile(setpoint)

    def step(self, omega1: float, t_lob_hat: float, t_sample: float) -> float:
        """Command [N m] from the bit speed and estimate sampled at ``t_sample`` [s]."""
        c = self.params
        self.reference = self.profile(t_sample) if self.override is None else self.override
        self.integral, self.command = controller_update(
            self.integral, omega1, t_lob_hat, self.reference, self.dt, c.mode == 'pi',
            _sign(c.error_sign), c.friction_compensation, c.kp, c.ki, c.c2_feedforward,
            c.torque_min, c.torque_max)
        return self.command


def _sign(error_sign: str) -> float:
    return -1.0 if error_sign == 'paper' else 1.0


class TopDrive:
    """Motor current state; :meth:`step` follows a torque command for one period."""

    def __init__(self, params: DriveParams, dt: float) -> None:
        self.params = params
        self.dt = dt
        self.current = 0.0
        self.voltage = 0.0

    @property
    def torque(self) -> float:
        """Delivered table torque T2 = K I [N m]."""
        return self.params.torque_constant * self.current

    def step(self, torque_command: float, omega2: float) -> float:
        d = self.params
        self.current, self.voltage = drive_advance(
            self.current, torque_command, omega2, self.dt, d.torque_constant, d.resistance, d.inductance,
            d.voltage_limit, d.current_limit, d.current_loop_time_constant, d.current_loop_rate_hz)
        return self.torque


def warm_up() -> None:
    """Load (or compile) every kernel now, so that no step pays for it later (numba: ~0.1-0.5 s)."""
    d, f = DrillstringParams(), FrictionParams()
    Plant(d, f, InitialState(), 0.01).step(0.0)
    FrictionCompensator(f).step(0.0)
    Controller(ControllerParams(), SetpointParams(), 0.01).step(0.0, 0.0, 0.0)
    TopDrive(DriveParams(), 0.01).step(0.0, 0.0)


# --- the monolithic runner


SIGNALS = ('t', 'phi1', 'phi2', 'omega1', 'omega2', 't2_applied', 't_lob', 't_lob_hat',
           't2_command', 'omega_ref', 't2_delivered', 'current', 'voltage')


@dataclass
class Trajectory:
    """Everything the twin publishes, one row per step k = 0..N (SI units, see SIGNALS)."""

    data: np.ndarray  # shape (N + 1, len(SIGNALS))

    def __getattr__(self, name: str) -> np.ndarray:
        try:
            return self.data[:, SIGNALS.index(name)]
        except ValueError:
            raise AttributeError(name) from None


@kernel
def _run_loop(out, x, plant_p, model_p, ctrl_p, closed_loop, sign, compensate, drive_p,
              sp_times, sp_values, sp_linear, dt, period_ns):
    """Jacobi loop over out.shape[0] - 1 steps; returns the number of steps completed."""
    phi1, w1, phi, w2 = x[0], x[1], x[2], x[3]
    h = dt
    t2_applied = 0.0
    that = 0.0
    integral = 0.0
    cmd = 0.0
    ref = 0.0
    cur = 0.0
    volt = 0.0
    k_t = drive_p[0]
    n = out.shape[0]
    for k in range(n):
        if k > 0:
            t_prev = (k - 1) * period_ns * 1e-9
            y_w1, y_w2 = w1, w2
            prev_that, prev_cmd, prev_t2 = that, cmd, k_t * cur
            phi1, w1, phi, w2, h = plant_advance(phi1, w1, phi, w2, h, prev_t2, dt, plant_p[0], plant_p[1],
                                                 plant_p[2], plant_p[3], plant_p[4], plant_p[5],
                                                 plant_p[6], plant_p[7], plant_p[8])
            if not (math.isfinite(w1) and math.isfinite(w2) and math.isfinite(phi)):
                return k - 1
            t2_applied = prev_t2
            that = t_lob(y_w1, model_p[0], model_p[1], model_p[2], model_p[3])
            ref = setpoint_at(t_prev, sp_times, sp_values, sp_linear)
            integral, cmd = controller_update(integral, y_w1, prev_that, ref, dt, closed_loop, sign, compensate,
                                              ctrl_p[0], ctrl_p[1], ctrl_p[2], ctrl_p[3], ctrl_p[4])
            cur, volt = drive_advance(cur, prev_cmd, y_w2, dt, k_t, drive_p[1], drive_p[2], drive_p[3],
                                      drive_p[4], drive_p[5], drive_p[6])
        row = out[k]
        row[0] = k * period_ns * 1e-9
        row[1] = phi1
        row[2] = phi1 + phi
        row[3] = w1
        row[4] = w2
        row[5] = t2_applied
        row[6] = t_lob(w1, plant_p[5], plant_p[6], plant_p[7], plant_p[8])
        row[7] = that
        row[8] = cmd
        row[9] = ref
        row[10] = k_t * cur
        row[11] = cur
        row[12] = volt
    return n - 1


def run_monolithic(config: TwinConfig, steps: int | None = None) -> Trajectory:
    """Run the twin's loop in this process without ROS; ``steps`` defaults to the timing's duration."""
    timing = config.timing
    n = timing.steps if steps is None else steps
    if n < 1:
        raise ValueError(f'steps={n!r}: a monolithic run needs duration_s > 0 or steps >= 1')
    c, d, sp = config.controller, config.drive, SetpointProfile(config.setpoint)
    out = np.zeros((n + 1, len(SIGNALS)))
    x = np.array([0.0, config.initial.omega1_0, config.initial.phi_0, config.initial.omega2_0])
    done = _run_loop(
        out, x, np.array(_plant_vector(config.drillstring, config.friction)),
        np.array([config.friction_model.t_d, config.friction_model.alpha1, config.friction_model.alpha2,
                  config.friction_model.alpha3]),
        np.array([c.kp, c.ki, c.c2_feedforward, c.torque_min, c.torque_max]),
        c.mode == 'pi', _sign(c.error_sign), c.friction_compensation,
        np.array([d.torque_constant, d.resistance, d.inductance, d.voltage_limit, d.current_limit,
                  d.current_loop_time_constant, d.current_loop_rate_hz]),
        sp.times, sp.values, sp.linear, timing.dt, timing.period_ns)
    if done < n:
        raise NonFiniteStateError(f'plant state not finite at step {done + 1} (t = {(done + 1) * timing.dt:.6g} s)')
    return Trajectory(out)
