"""Experiment campaigns: seeded runs over axes on Dask, one table, one report (no ROS)."""
