"""Multirotor analysis: hover trim and the controller gains designed from the hover
linearisation (``python -m tools.analysis.multirotor.design_gains``)."""
