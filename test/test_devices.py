"""Drive, controller and setpoint devices of the core."""
from __future__ import annotations

import math

import pytest

from drill_twin.core.controller import CONTROLLER
from drill_twin.core.drive import TOP_DRIVE
from drill_twin.core.params import ControllerParams, DriveParams, SetpointParams
from drill_twin.core.setpoint import SetpointProfile

DP = DriveParams()


class TopDrive:
    """The top_drive device stepped directly: torque command [N m] and table speed [rad/s] in."""

    def __init__(self, params: DriveParams, dt: float) -> None:
        self.s = TOP_DRIVE.instance({DriveParams: params}, dt)

    def step(self, command: float, omega2: float) -> None:
        self.s.step(0.0, [command, omega2])

    torque = property(lambda self: self.s.value('t2_delivered'))
    current = property(lambda self: self.s.value('current'))
    voltage = property(lambda self: self.s.value('voltage'))


class Controller:
    """The controller device stepped directly; returns the torque command [N m]."""

    def __init__(self, params: ControllerParams, setpoint: SetpointParams, dt: float) -> None:
        self.s = CONTROLLER.instance({ControllerParams: params, SetpointParams: setpoint}, dt)

    def step(self, omega1: float, t_lob_hat: float, t_sample: float, **others: float) -> float:
        values = {'omega1': omega1, 't_lob_hat': t_lob_hat, **others}
        return float(self.s.step(t_sample, [values.get(name, 0.0) for name in CONTROLLER.inputs])[0])

    integral = property(lambda self: float(self.s.x[0]))


def test_drive_follows_torque_command_as_first_order_lag():
    drive = TopDrive(DP, 0.0001)
    command = 4250.0
    tau = DP.current_loop_time_constant
    for _ in range(int(round(tau / 0.0001))):
        drive.step(command, 0.0)
    assert drive.torque == pytest.approx(command * (1 - math.exp(-1)), rel=1e-6)
    for _ in range(1000):
        drive.step(command, 10.0)
    assert drive.torque == pytest.approx(command, rel=1e-9)
    assert drive.voltage == pytest.approx(DP.resistance * drive.current + DP.torque_constant * 10.0, rel=1e-6)


def test_drive_respects_voltage_and_current_limits():
    drive = TopDrive(DP, 0.01)
    volts = []
    for _ in range(200):
        drive.step(1e6, 0.0)       # far above the current limit
        volts.append(abs(drive.voltage))
    assert max(volts) <= DP.voltage_limit
    assert drive.current == pytest.approx(DP.current_limit)
    # at a table speed whose back-EMF exceeds the voltage limit the current reverses
    for _ in range(200):
        drive.step(1000.0, 40.0)
    assert drive.voltage == pytest.approx(DP.voltage_limit)
    assert drive.current < 0.0


def test_controller_error_sign_and_feedforward():
    ctrl = Controller(ControllerParams(friction_compensation=False), SetpointParams(), 0.01)
    cmd = ctrl.step(omega1=8.0, t_lob_hat=0.0, t_sample=1.0)
    assert cmd == pytest.approx(425.0 * 10.0 + 2.0 * 2.0)      # ff + kp e, integral still 0
    assert ctrl.integral == pytest.approx(0.02)
    paper = Controller(ControllerParams(friction_compensation=False, error_sign='paper'), SetpointParams(), 0.01)
    assert paper.step(8.0, 0.0, 1.0) == pytest.approx(425.0 * 10.0 - 2.0 * 2.0)


def test_controller_adds_the_friction_estimate_only_when_enabled():
    on = Controller(ControllerParams(), SetpointParams(), 0.01)
    off = Controller(ControllerParams(friction_compensation=False), SetpointParams(), 0.01)
    assert on.step(10.0, 500.0, 1.0) - off.step(10.0, 500.0, 1.0) == pytest.approx(500.0)


def test_controller_anti_windup_holds_the_integral_while_saturated():
    p = ControllerParams(torque_max=5000.0, friction_compensation=False)
    ctrl = Controller(p, SetpointParams(setpoint_values=(20.0,)), 0.01)   # ff alone = 8500 > 5000
    for _ in range(100):
        assert ctrl.step(0.0, 0.0, 1.0) == 5000.0
    assert ctrl.integral == 0.0
    ctrl.step(30.0, 0.0, 1.0)          # error reverses: the integral moves again
    assert ctrl.integral < 0.0


def test_open_loop_commands_feedforward_and_holds_integral():
    ctrl = Controller(ControllerParams(mode='open_loop'), SetpointParams(), 0.01)
    assert ctrl.step(3.0, 900.0, 1.0) == pytest.approx(4250.0)
    assert ctrl.integral == 0.0


def test_setpoint_profiles():
    step = SetpointProfile(SetpointParams(setpoint_times=(0.0, 10.0), setpoint_values=(5.0, 10.0)))
    assert (step(-1.0), step(0.0), step(9.99), step(10.0), step(99.0)) == (0.0, 5.0, 5.0, 10.0, 10.0)
    ramp = SetpointProfile(SetpointParams(setpoint_times=(0.0, 20.0, 30.0), setpoint_values=(0.0, 10.0, 4.0),
                                          setpoint_interpolation='linear'))
    assert ramp(5.0) == pytest.approx(2.5)
    assert ramp(25.0) == pytest.approx(7.0)
    assert ramp(50.0) == 4.0


def test_every_mode_follows_the_setpoint_ramp_and_torque_limit():
    """Omega_ref used rises at setpoint_ramp; each mode's command stays within the limit."""
    for mode in ('pi', 'soft_torque', 'z_torque', 'lqr', 'lqg'):
        ctrl = Controller(ControllerParams(mode=mode, setpoint_ramp=1.0, torque_min=-10000.0, torque_max=10000.0),
                          SetpointParams(setpoint_values=(10.0,)), 0.01)
        refs, commands = [], []
        for k in range(300):
            commands.append(ctrl.step(0.0, 0.0, k * 0.01))
            refs.append(ctrl.s.value('omega_ref'))
        assert refs[99] == pytest.approx(1.0) and refs[299] == pytest.approx(3.0), mode
        assert max(abs(c) for c in commands) <= 10000.0, mode


def test_integrator_resets_when_the_setpoint_steps_to_zero():
    sp = SetpointParams(setpoint_times=(0.0, 1.0), setpoint_values=(5.0, 0.0))
    ctrl = Controller(ControllerParams(friction_compensation=False), sp, 0.01)
    for k in range(100):
        ctrl.step(0.0, 0.0, k * 0.01)
    assert ctrl.integral == pytest.approx(5.0 * 1.0, rel=1e-9)
    ctrl.step(0.0, 0.0, 1.0)
    assert ctrl.integral == 0.0


def test_integrator_holds_while_the_drive_delivers_less_than_commanded():
    """Anti-windup on the drive: the measured T2 lags the command (3 steps back) by more than the tolerance."""
    p = ControllerParams(friction_compensation=False, saturation_tolerance=1000.0)
    ctrl = Controller(p, SetpointParams(setpoint_values=(10.0,)), 0.01)
    for k in range(10):                      # the drive delivers what was asked: integrates
        ctrl.step(0.0, 0.0, k * 0.01, t2_measured=ctrl.s.x[6])
    held = ctrl.integral
    assert held == pytest.approx(10 * 10.0 * 0.01)
    for k in range(10, 20):                  # the drive is stuck at zero torque: holds
        ctrl.step(0.0, 0.0, k * 0.01, t2_measured=0.0)
    assert ctrl.integral == held
