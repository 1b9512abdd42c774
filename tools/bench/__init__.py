"""Benchmarks: ``skyloop bench`` (:mod:`tools.bench.loop`: physics step, simulation and
whole-loop real-time factors) and the recorder's cost (``python -m tools.bench.recording``)."""
