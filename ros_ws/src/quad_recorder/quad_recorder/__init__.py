"""Crash-safe rosbag2 recorder and the bag reader."""
