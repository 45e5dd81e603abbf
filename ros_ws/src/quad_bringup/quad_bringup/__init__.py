"""Scenarios, offline lock-step runner, flight orchestration, reports and benchmarks."""
