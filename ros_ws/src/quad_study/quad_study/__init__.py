"""Offline studies over generated scenarios (no rclpy)."""
