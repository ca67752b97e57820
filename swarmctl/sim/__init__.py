"""Offline runs: the flight's twin on a model clock (`run`: `simulate`), sweeps over seeds and
betas, on this machine or a Dask cluster (`sweep`), and a sweep's page (`report`)."""

from .run import SimResult, round_record, simulate

__all__ = ["SimResult", "simulate", "round_record"]
