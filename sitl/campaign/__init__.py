"""Flight-test campaigns: many seeded ``skyloop fly`` flights over a grid of conditions and
failures, on all cores or on a Dask cluster, with Parquet results, pass rates with their
confidence and an HTML report (``skyloop campaign SPEC.toml``; :func:`run` for notebooks).

Modules: ``spec`` (the TOML spec, checked with line-numbered errors), ``criteria`` (safe
pass expressions), ``grid`` (cells x seeds, SeedSequence seeds), ``flights`` (one flight
and its row).
"""
from sitl.campaign.runner import run

__all__ = ["run"]
