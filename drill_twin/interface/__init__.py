"""The message contract of the twin, in one place: topics and their JointState layouts (derived from
the wiring table), the one decoder (fast path for the twin's own layout, generic fallback), and the
QoS profiles with their rosbag2 form. ROS-free: nodes, recorder, replay and analysis all import it."""
