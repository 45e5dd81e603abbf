"""Benchmarks and the fault matrix: what the graph costs, how fast it goes, what it survives."""
