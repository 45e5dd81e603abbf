"""Offline lock-step runners of the node graph cores (no ROS)."""
