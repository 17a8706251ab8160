"""drill_twin: a ROS 2 digital twin of a rotary drilling rig's torsional (stick-slip) dynamics."""
__version__ = '0.1.0'
