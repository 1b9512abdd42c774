"""Offline work on models, logs and many flights, a room per job: ``analysis`` (trim,
linearise, modes, responses, gain design), ``logs`` (recordings: info, replay, plots,
analysis, export), ``flights`` (statistics over many seeded flights), ``bench`` (how fast
the simulator runs).  Tools may import every other package; nothing imports them but the
command line (:mod:`skyloop.cli`)."""
