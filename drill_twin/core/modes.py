"""The choices scenarios, studies and the CLI name: the controller laws, the compensator modes, and a
scorecard's noise seeds. Plain values in a module that imports nothing, so that a command's ``--help``
lists them without loading a model kernel."""
from __future__ import annotations

CONTROLLER_MODES = ('pi', 'open_loop', 'soft_torque', 'z_torque', 'lqr', 'lqg')
COMPENSATOR_MODES = ('off', 'model', 'observer')
SCORE_SEEDS = (1, 2, 3, 4, 5)   # a scorecard's noise seeds unless it is told others
