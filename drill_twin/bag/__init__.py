"""rosbag2 MCAP bags: writing, reading, repairing. No rclpy here."""
