"""Fixed-wing analysis: level/climbing/turning trim, the decoupled longitudinal and
lateral state-space models (numeric and from the stability derivatives), mode
characteristics, doublet/step responses, derivative sweeps, stability-augmentation design
and their plots; ``commands`` holds the aircraft side of the command line."""
