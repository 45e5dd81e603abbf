"""Tracking controllers (pure cores) and the controller node."""
