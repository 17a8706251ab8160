"""The top drive's safe state, on the device kernels alone (no DDS): a lost torque command brings the
table to rest under the drive's own speed loop and then releases the string's wound-up torque, with
no backspin; a lost table speed ramps the torque to zero; a fresh command ends the safe state.

The loop here steps every device of the wiring in table order on the previous step's outputs, as
the compiled monolithic loop does, and from the kill on feeds the drive its safe state's inputs, as
its node does when its torque command is dead.
"""
from __future__ import annotations

import numpy as np
import pytest

from conftest import ROOT
from drill_twin.core.config import load_scenario, resolve
from drill_twin.core.drive import DriveParams
from drill_twin.core.params import TimingParams
from drill_twin.core.wiring import TWIN

BACKSPIN_RAD_S = 1.0     # neither the table nor the bit may turn backwards faster than this
RESIDUAL_TORQUE_NM = 100.0


def run(kill_s: float, after_s: float, dead: tuple[bool, bool], revive_s: float | None = None) -> dict:
    """The paper's PI + compensation run; from ``kill_s`` the drive's inputs (t2_command, omega2) marked
    ``dead`` come from its safe state, until ``revive_s``. Returns time series after the kill."""
    records = resolve(None, load_scenario(ROOT / 'scenarios' / 'paper_pi_compensation.yaml'))
    dt = records['plant'][TimingParams].dt
    states = {n: TWIN.devices[n].instance(records[n], dt) for n in TWIN.names}
    values = {s: float(states[n].y[i]) for n in TWIN.names for i, s in enumerate(TWIN.devices[n].output_names)}
    drive = states['top_drive']
    safe = TWIN.devices['top_drive'].safe_state(drive.records, dt)
    kill, end = round(kill_s / dt), round((kill_s + after_s) / dt)
    revive = end if revive_s is None else round(revive_s / dt)
    out = {s: [] for s in ('t', 'omega1', 'omega2', 't2_delivered', 'command_used')}
    for k in range(end):
        new = {}
        for n in TWIN.names:
            u = [values[s] for s in TWIN.sources(n)]
            if n == 'top_drive' and kill <= k < revive:
                u = safe.inputs(u, drive.u.tolist(), dead)
            elif n == 'top_drive' and safe.active:
                safe.reset()
            y = states[n].step(k * dt, u)
            new.update(zip(TWIN.devices[n].output_names, y.tolist()))
        values = new
        if k >= kill:
            out['t'].append((k + 1 - kill) * dt)
            for s in ('omega1', 'omega2', 't2_delivered'):
                out[s].append(values[s])
            out['command_used'].append(float(drive.u[0]))
    return {s: np.array(v) for s, v in out.items()}


# kills at several phases of the bit's oscillation around 10 rad/s (it swings 7-13 rad/s there)
@pytest.mark.parametrize('kill_s', [15.0, 22.0, 33.0, 40.0, 55.0])
def test_a_lost_torque_command_stops_the_table_then_releases_the_torque_without_backspin(kill_s):
    got = run(kill_s, after_s=25.0, dead=(True, False))
    assert got['omega2'][0] > 8.0 and got['omega1'][0] > 5.0          # it was turning
    assert got['omega1'].min() > -BACKSPIN_RAD_S, got['omega1'].min()
    assert got['omega2'].min() > -BACKSPIN_RAD_S, got['omega2'].min()
    late = got['t'] > 3.0 + 12.0   # the hold (stop_delay_s), then the stop and the release
    assert np.abs(got['t2_delivered'][late]).max() < RESIDUAL_TORQUE_NM
    assert np.abs(got['omega2'][late]).max() < 0.5 and np.abs(got['omega1'][late]).max() < 0.5
    # a controlled stop, not a cut: through the hold the table keeps its speed
    hold = got['t'] < 3.0
    assert np.abs(got['omega2'][hold] - got['omega2'][0]).max() < 0.5, got['omega2'][hold]


def test_a_lost_table_speed_ramps_the_torque_to_zero_at_the_safe_ramp():
    got = run(40.0, after_s=3.0, dead=(True, True))
    ramp = DriveParams().safe_torque_ramp * 0.01
    steps = np.diff(got['command_used'])
    assert np.all(steps <= 1e-9) and np.all(steps >= -ramp - 1e-9)
    assert got['command_used'][-1] == 0.0


def test_a_fresh_command_ends_the_safe_state():
    got = run(40.0, after_s=10.0, dead=(True, False), revive_s=42.0)
    back = got['t'] > 2.0 + 0.01
    # the controller's command again (the PI's integral went on; it stays near the 5 kN m it was)
    assert got['command_used'][back].min() > 3000.0
