"""
Shared math and ROS helpers for the quadrotor workspace.

The algorithm modules (:mod:`rotations`, :mod:`jets`, :mod:`trajectories`) are plain numpy and
import no ROS code; :mod:`msgs`, :mod:`qos` and :mod:`node_utils` hold the thin ROS glue that
every node shares, so that each conversion and QoS profile has exactly one home.
"""
