"""The project's exception hierarchy.

Every error skyloop raises on purpose derives from :class:`SkyloopError` and from the
built-in exception that describes its kind, so callers may catch either.  Messages say
what was expected and what arrived.
"""


class SkyloopError(Exception):
    """Root of every exception skyloop raises deliberately."""


class VehicleConfigError(SkyloopError, ValueError):
    """A vehicle definition (TOML file or dataclass) is missing a field or is unphysical."""


class VehicleKindError(SkyloopError, ValueError):
    """A valid vehicle of a kind the requested tool does not handle (e.g. an aircraft
    given to the multirotor autopilot)."""


class ParameterError(SkyloopError, ValueError):
    """A parameter name is unknown or its value is out of range."""


class MissionError(SkyloopError, ValueError):
    """A mission (file or uploaded items) is malformed or holds an unsupported item."""


class TrimError(SkyloopError, RuntimeError):
    """No equilibrium could be found for the requested flight condition."""


class LogError(SkyloopError, ValueError):
    """A flight log is not readable (not MCAP, empty, truncated beyond repair)."""


class SimulationError(SkyloopError, RuntimeError):
    """The simulation was asked for something it cannot do in its present state (e.g.
    reboot the autopilot while it is armed)."""


class LinkError(SkyloopError, OSError):
    """A MAVLink port cannot be opened (taken by another program, not allowed)."""
