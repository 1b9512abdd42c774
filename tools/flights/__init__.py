"""Statistics over many seeded simulated flights (e.g. ``python -m
tools.flights.hover_hold``): what one flight cannot show."""
