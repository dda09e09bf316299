"""Workflows that run things: calibration sets, experiments, single solves."""
