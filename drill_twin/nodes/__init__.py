"""ROS 2 shells around the model core: one node per device."""
