"""Shared fixtures: every test that touches DDS gets a ROS domain of its own."""
from __future__ import annotations

import itertools
import os
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
BIN = Path(sys.executable).parent
_domains = itertools.count()


def next_domain() -> int:
    # 1..100; the pid spreads concurrent pytest runs apart
    return 1 + (os.getpid() * 7 + next(_domains)) % 100


@pytest.fixture
def ros_domain(monkeypatch: pytest.MonkeyPatch) -> int:
    """A fresh ROS_DOMAIN_ID with localhost-only discovery, for this process and its children."""
    domain = next_domain()
    monkeypatch.setenv('ROS_DOMAIN_ID', str(domain))
    monkeypatch.setenv('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
    return domain


@pytest.fixture
def rclpy_context(ros_domain: int):
    """An initialised rclpy context on this test's own domain."""
    import rclpy
    context = rclpy.Context()
    rclpy.init(context=context)
    yield context
    rclpy.try_shutdown(context=context)
