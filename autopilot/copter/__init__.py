"""ArduCopter-like flight software for multirotors, over the shared core of
:mod:`autopilot`: the :class:`~autopilot.copter.autopilot.Autopilot` (fast loop + slow
layer), its position/attitude/rate controllers and mixer (numba), waypoint navigation,
flight modes, arming checks and failsafes.  Modes, the failsafe monitor and the arming
checks depend on the small interface in :mod:`autopilot.copter.api`, not on the class."""
