"""The DDS environment every drill_twin process sets before it creates a ROS context.

- ``FASTRTPS_DEFAULT_PROFILES_FILE``: drill_twin's Fast DDS profile (``fastdds_profile.xml``: 50 ms
  heartbeats, unlimited keep-all histories), unless the user names a profile file of their own.
- ``ROS_AUTOMATIC_DISCOVERY_RANGE``: ``LOCALHOST`` unless the user sets it (``SUBNET`` to reach other
  machines): a twin on one machine stays on that machine.

Child processes started by the launcher inherit both. ROS-free: only the environment is touched.
"""
from __future__ import annotations

import os
from pathlib import Path
from typing import MutableMapping

PROFILE = Path(__file__).with_name('fastdds_profile.xml')
DEFAULTS = {
    'FASTRTPS_DEFAULT_PROFILES_FILE': str(PROFILE),
    'ROS_AUTOMATIC_DISCOVERY_RANGE': 'LOCALHOST',
}


def configure(env: MutableMapping[str, str] | None = None) -> MutableMapping[str, str]:
    """Fill in drill_twin's DDS defaults where ``env`` (default: this process's) has none; returns it."""
    env = os.environ if env is None else env
    for key, value in DEFAULTS.items():
        if not env.get(key):
            env[key] = value
    return env
