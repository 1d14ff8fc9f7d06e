"""Demonstrations: the synthetic human demonstrator, simulated capture, raw CSV files."""
