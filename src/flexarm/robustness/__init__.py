"""Robustness campaigns: the runs of each criterion, where they run (threads, processes, Dask), and
their scores."""
from flexarm.robustness.campaign import QUICK, RobustnessConfig, run_campaign

__all__ = ["QUICK", "RobustnessConfig", "run_campaign"]
