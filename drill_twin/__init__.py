"""drill_twin: a ROS 2 digital twin of a rotary drilling rig's torsional (stick-slip) dynamics."""
__version__ = '0.1.0'


def load(bag, arrays: bool = False):
    """A recorded run as a pandas DataFrame (or numpy arrays): see :mod:`drill_twin.data`."""
    from .data import load as _load
    return _load(bag, arrays)
