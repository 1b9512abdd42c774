"""Linear analysis of the vehicle models: trim, linearise, modes, responses, sweeps and
gain design.  One module per job that every vehicle kind shares (``linearize``, ``modes``,
the command glue in ``commands``), and a room per kind where the maths differs:
``multirotor`` (hover trim, pole-placement controller gains) and ``aircraft`` (level-flight
trim, decoupled longitudinal/lateral models, responses, derivative sweeps, stability
augmentation)."""
