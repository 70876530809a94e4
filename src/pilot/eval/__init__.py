"""Evaluation: the paper's metrics, Monte Carlo runs and their tables and figures."""
