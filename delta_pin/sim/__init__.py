"""Closed-loop simulation: scenarios, the runner, run results and their files, metrics."""
