"""PNG figures of runs against simulation time (matplotlib, no display needed)."""
from __future__ import annotations

from pathlib import Path
from typing import Sequence

import matplotlib

matplotlib.use('Agg')
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from .recording import Recording  # noqa: E402


def plot_run(rec: Recording, out: Path) -> Path:
    """Bit and table speed, torques and twist of one run."""
    js = rec.joint_states
    c = js.columns
    fig, axes = plt.subplots(3, 1, figsize=(10, 9), sharex=True)
    ax = axes[0]
    ax.plot(js.t, c['omega1'], label='bit speed Ω1')
    ax.plot(js.t, c['omega2'], label='table speed Ω2')
    ref = rec.reference_at_joint_states()
    if not np.isnan(ref).all():
        ax.plot(js.t, ref, 'k--', lw=1, label='setpoint Ω_ref')
    fe = rec.series.get('/friction_estimate')
    if fe is not None and 'omega1_hat' in fe.columns:   # bags from before the observer have no Omega1_hat
        ax.plot(fe.t, fe.columns['omega1_hat'], ':', lw=1, label='estimate Ω̂1 (surface observer)')
    ax.set_ylabel('speed [rad/s]')
    ax.legend(loc='best')
    ax = axes[1]
    ax.plot(js.t, c['t2_applied'], label='table torque T2')
    ax.plot(js.t, c['t_lob'], label='torque on bit T_lob')
    if '/friction_estimate' in rec.series:
        fe = rec['/friction_estimate']
        ax.plot(fe.t, fe.columns['t_lob_hat'], ':', label='estimate T̂_lob')
    ax.set_ylabel('torque [N m]')
    ax.legend(loc='best')
    ax = axes[2]
    ax.plot(js.t, c['phi2'] - c['phi1'], label='twist φ2 − φ1')
    ax.set_ylabel('twist [rad]')
    ax.set_xlabel('simulation time [s]')
    for a in axes:
        a.grid(True, alpha=0.3)
    fig.suptitle(rec.name)
    fig.tight_layout()
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=100)
    plt.close(fig)
    return out


def plot_signal(recs: Sequence[Recording], column: str, out: Path, title: str, ylabel: str,
                reference: bool = True) -> Path:
    """One joint_states column of several runs overlaid (the paper's figures are of this kind)."""
    fig, ax = plt.subplots(figsize=(10, 4.5))
    for rec in recs:
        ax.plot(rec.joint_states.t, rec.joint_states.columns[column], label=rec.name)
    if reference and recs:
        ref = recs[0].reference_at_joint_states()
        if not np.isnan(ref).all():
            ax.plot(recs[0].joint_states.t, ref, 'k--', lw=1, label='Ω_ref')
    ax.set_xlabel('simulation time [s]')
    ax.set_ylabel(ylabel)
    ax.set_title(title)
    ax.grid(True, alpha=0.3)
    ax.legend(loc='best')
    fig.tight_layout()
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=100)
    plt.close(fig)
    return out


def plot_map(omega_refs: np.ndarray, rows: dict[str, tuple[np.ndarray, np.ndarray, np.ndarray]], out: Path) -> Path:
    """Late-window bit-speed range against the setpoint, one band per controller; stuck runs marked."""
    fig, ax = plt.subplots(figsize=(10, 4.5))
    for label, (lo, hi, stuck) in rows.items():
        line, = ax.plot(omega_refs, hi, marker='^', label=f'{label}: max Ω1')
        ax.plot(omega_refs, lo, marker='v', color=line.get_color(), label=f'{label}: min Ω1')
        ax.fill_between(omega_refs, lo, hi, color=line.get_color(), alpha=0.15)
        ax.scatter(omega_refs[stuck], lo[stuck], s=120, facecolors='none', edgecolors='red')
    ax.plot(omega_refs, omega_refs, 'k--', lw=1, label='Ω1 = Ω_ref')
    ax.set_xlabel('setpoint Ω_ref [rad/s]')
    ax.set_ylabel('bit speed, late window [rad/s]')
    ax.set_title('Where the bit sticks and slips (red circles: the bit stops)')
    ax.grid(True, alpha=0.3)
    ax.legend(loc='upper left', fontsize=8)
    fig.tight_layout()
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=100)
    plt.close(fig)
    return out
