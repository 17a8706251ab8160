"""The model core: physics, control and estimation math. numpy and math only; never rclpy."""
