"""Parameters of the controller device: the paper's PI, the common limits, and the tuning of the
surface-only laws (defaults derived from the paper's string, Table 1)."""
from __future__ import annotations

from dataclasses import dataclass

from .spec import PAPER, ParameterError, param

from .modes import CONTROLLER_MODES  # noqa: E402,F401  (defined there, for the CLI)
ROCK_SCALES = (0.6, 1.5, 0.1)   # [-] lqg_estimate_rock: lowest and highest T_d multiple of Table 1's lqg's gain
                                # tables span, and their spacing (gains linearly between two tables)
ERROR_SIGNS = ('reference_minus_measured', 'paper')
FAIR = "paper: none (studies: the same for every mode, drill_twin.study.cells.FAIR)"


@dataclass(frozen=True)
class ControllerParams:
    """Speed controller: mode, the paper's PI, common limits, and each surface-only law's tuning."""

    mode: str = param('pi', '-', "'pi': the paper's T2 = C2 Omega_ref + u on the true Omega1; 'open_loop': "
                      "T2 = C2 Omega_ref (paper Fig. 5); 'soft_torque', 'z_torque', 'lqr', 'lqg': surface-only laws",
                      'seed, Sections 4-5; surface-only laws: design', choices=CONTROLLER_MODES, runtime=True)
    kp: float = param(2.0, 'N m s/rad', 'k_p: proportional gain (at most 1e6: 1 rad/s of error would then ask 70x '
                      "the drive's 14.4 kN m)", 'seed, Section 5', min=0.0, max=1e6, runtime=True)
    ki: float = param(9.0, 'N m/rad', 'k_i: integral gain (at most 1e6)', 'seed, Section 5', min=0.0, max=1e6,
                      runtime=True)
    c2_feedforward: float = param(425.0, 'N m s/rad', 'C2 used in the feedforward C2 Omega_ref of Eq. (3)',
                                  PAPER, min=0.0, runtime=True)
    error_sign: str = param('reference_minus_measured', '-',
                            "'reference_minus_measured': e = Omega_ref - Omega1 (stabilising); "
                            "'paper': e = Omega1 - Omega_ref as printed (positive feedback)",
                            'docs/model.md: known problems in the paper', choices=ERROR_SIGNS, runtime=True)
    friction_compensation: bool = param(True, '-', 'add the friction estimate T_lob_hat to the command',
                                        'seed, Section 3', runtime=True)
    torque_min: float = param(-14400.0, 'N m', 'lowest torque command (anti-windup clamp)',
                              'drive: -n K_m I_max (studies: -10 kN m)', runtime=True)
    torque_max: float = param(14400.0, 'N m', 'highest torque command (anti-windup clamp)',
                              'drive: n K_m I_max (studies: 10 kN m)', runtime=True)
    setpoint_ramp: float = param(0.0, 'rad/s^2', 'fastest change of the Omega_ref used (0: follow the profile '
                                 'at once, as the paper)', FAIR, min=0.0, max=1e6, runtime=True)
    saturation_tolerance: float = param(0.0, 'N m', 'anti-windup: the integrator holds while the measured '
                                        'T2 falls short of the command by more than this (0: off, as the paper)',
                                        FAIR, min=0.0, max=1e6, runtime=True)
    soft_damping_scale: float = param(1.0, '-', 'soft_torque: damping the top presents to the string, C2 + k_p, as '
                                      'a multiple of sqrt(k J1) (the string impedance that best damps its mode)',
                                      'derived from the model (Kyllingstad & Nessjoen: impedance matching)',
                                      min=0.0, max=100.0, runtime=True)
    soft_ki_scale: float = param(1.0, '-', 'soft_torque: integral gain as a multiple of J2 k / J1 (cancels the table '
                                 "inertia at the string's mode sqrt(k/J1))", 'derived from the model', min=0.0,
                                 max=100.0, runtime=True)
    z_impedance_scale: float = param(1.0, '-', 'z_torque: impedance Z as a multiple of sqrt(k J1)',
                                     'derived from the model', min=0.0, min_exclusive=True, max=100.0, runtime=True)
    z_speed_gain: float = param(2.0, '1/s', 'z_torque: bandwidth of its table speed loop (below the torque '
                                'estimate\'s: 10 with 20 rad/s there chattered between the limits)', 'chosen (studies)',
                                min=0.0, min_exclusive=True, runtime=True)
    z_bandwidth: float = param(5.0, 'rad/s', 'z_torque: bandwidth of its top-end string torque estimate',
                               'chosen (studies)', min=0.0, min_exclusive=True, max=1e4, runtime=True)
    z_mean_time_constant: float = param(10.0, 's', 'z_torque: time constant of the mean string torque',
                                        'chosen', min=0.0, min_exclusive=True, runtime=True)
    lqr_design_slope: float = param(-520.0, 'N m s/rad', 'lqr: friction slope dT_lob/dOmega1 the design assumes '
                                    '(negative: Stribeck)', 'chosen: about the steepest slope of Eq. (4) for T_d up '
                                    'to 1.3 x nominal (-517.9 at Omega1 = 0.921 rad/s; tested)', min=-1e5, max=1e5)
    lqr_q_twist: float = param(1.0, '1/rad^2', 'lqr: weight on the twist error', 'chosen (studies)', min=0.0)
    lqr_q_omega1: float = param(1.0, 's^2/rad^2', 'lqr: weight on the bit speed error', 'chosen (studies)',
                                min=0.0)
    lqr_q_omega2: float = param(1.0, 's^2/rad^2', 'lqr: weight on the table speed error', 'chosen (studies)',
                                min=0.0)
    lqr_q_integral: float = param(1.0, '1/rad^2', 'lqr: weight on the integral of the bit speed error',
                                  'chosen (studies)', min=0.0)
    lqr_friction_time_constant: float = param(5.0, 's', 'lqr: time constant of the low-pass on T_lob_hat before it '
                                              'enters the command and the reference twist', 'chosen (studies)',
                                              min=0.0, min_exclusive=True, runtime=True)
    lqr_twist_holds_friction: bool = param(True, '-', 'lqr, with friction_compensation: the reference twist is the one that holds T_lob_hat '
                                           '(else the integrator must build it)', 'chosen (studies)', runtime=True)
    lqr_omega2_estimate: bool = param(True, '-', "lqr: feed back the observer's Omega2_hat (Omega1_hat + twist rate) "
                                      'instead of the raw measured Omega2 (less noise into T2)', 'chosen (studies)',
                                      runtime=True)
    lqr_torque_scale: float = param(1000.0, 'N m', 'lqr: torque that costs as much as a unit state error',
                                    'chosen (studies)', min=0.0, min_exclusive=True)

    lqg_bias_rate: float = param(0.1, 'N m/s^0.5', 'lqg: random walk its estimate of the rock\'s misfit torque '
                                 'is allowed where the friction curve falls steepest, less in proportion to the '
                                 'slope where it is flatter (larger: follows a wrong rock faster, passes more '
                                 'noise to the bit)',
                                 'chosen (studies)', min=0.0, min_exclusive=True, max=1e5)
    lqg_bias_rate_min: float = param(0.01, 'N m/s^0.5', "lqg: the slowest its misfit torque's random walk gets "
                                     'where the friction curve is flat (a misfit that changes in a run is followed '
                                     'that slowly)', 'chosen (studies)', min=0.0, max=1e5)
    lqg_torque_weight: float = param(5e-11, '1/(N m)^2', 'lqg: LQR weight on torque against the bit speed error '
                                     '[s^2/rad^2] (small: nearly free torque, as the oracle)', 'chosen (studies)',
                                     min=0.0, min_exclusive=True, max=1.0)
    lqg_sigma_omega2: float = param(0.05, 'rad/s', 'lqg: table speed noise a sample its Kalman filter assumes',
                                    'the studies\' noise', min=0.0, min_exclusive=True, max=100.0)
    lqg_design_t_d_scale: float = param(1.0, '-', "lqg: the rock it starts on (0.6-1.5 with lqg_estimate_rock; "
                                        "without it, the one it is designed on), as a multiple of Table 1's T_d (it "
                                        "never reads the twin's rock)", 'Table 1 (nominal)', min=0.0,
                                        min_exclusive=True, max=100.0)
    lqg_estimate_rock: bool = param(True, '-', "lqg: while its filter runs on lqr's commands it estimates the rock "
                                    "(T_d, from the bit torque it estimates) and commands with that rock's gains "
                                    '(else always those of the rock it is designed on)', 'chosen (studies)')
    lqg_grid_step: float = param(0.1, 'rad/s', 'lqg: spacing of the Omega_ref grid its gains are scheduled on '
                                 '(at most 2000 grid points)', 'chosen', min=0.01, max=0.5)
    lqg_grid_max: float = param(20.0, 'rad/s', "lqg: highest Omega_ref of its grid, or the profile's highest "
                                'setpoint (above it, e.g. an operator\'s, its gains there)', 'chosen', min=1.0,
                                max=200.0)
    lqg_handover_band: float = param(0.5, '-', "lqg: it takes over from lqr once the observer's Omega1_hat stays "
                                     'within this share of the reached Omega_ref (and hands back when its own '
                                     'estimate leaves it) ...', 'chosen (studies)', min=0.0, min_exclusive=True,
                                     max=1.0, runtime=True)
    lqg_handover_s: float = param(5.0, 's', '... for this long (lqr again from a new setpoint target on)',
                                  'chosen (studies)', min=0.0, max=1e4, runtime=True)
    lqg_filter_s: float = param(10.0, 's', "lqg: from the handover its Kalman filter runs at least this long on "
                                "lqr's commands before lqg commands (its estimate settles first) ...", 'chosen (studies)',
                                min=0.0, max=1e4, runtime=True)
    lqg_handover_step: float = param(1000.0, 'N m', '... and until its command is within this of the command last '
                                     'sent (the step in the command at the takeover)', 'chosen', min=1.0, max=1e5,
                                     runtime=True)

    def check(self) -> None:
        if not self.torque_min < self.torque_max:
            raise ParameterError(f'torque_min={self.torque_min!r} must be below torque_max={self.torque_max!r}')
        lo, hi, _ = ROCK_SCALES
        if self.lqg_estimate_rock and not lo <= self.lqg_design_t_d_scale <= hi:
            raise ParameterError(f'lqg_design_t_d_scale={self.lqg_design_t_d_scale!r} must be within the rocks lqg '
                                 f'has tables for, {lo:g} to {hi:g}, with lqg_estimate_rock (or set it false)')
        if self.lqg_bias_rate_min > self.lqg_bias_rate:
            raise ParameterError(f'lqg_bias_rate_min={self.lqg_bias_rate_min!r} must be at most '
                                 f'lqg_bias_rate={self.lqg_bias_rate!r}')
        if self.lqg_grid_max / self.lqg_grid_step > 2000.0:
            raise ParameterError(f'lqg_grid_max={self.lqg_grid_max!r} / lqg_grid_step={self.lqg_grid_step!r} '
                                 'must be at most 2000 grid points (each is a Riccati solution)')

    def check_runtime_change(self, before: 'ControllerParams') -> None:
        """A change while running: into lqg only at start-up (its gain tables take about half a second to build,
        50 steps at 100 Hz: its peers would declare the controller dead)."""
        if self.mode == 'lqg' and before.mode != 'lqg':
            raise ParameterError("mode='lqg' is set at start-up only (its gain tables take about half a second to build); "
                                 'restart the controller with mode lqg')
