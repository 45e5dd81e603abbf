"""Analysis of runs: bags read into arrays, metrics, figures and reports (no rclpy)."""
