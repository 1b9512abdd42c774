"""The flight software.  The shared core lives here -- parameters (``params``), the
estimator (``estimator``) and the fast loop's array layout (``layout``), missions
(``mission``), the host interface (``io``: readings in, events out) and the interface the
parts of an autopilot depend on (``api``) -- and each vehicle family has a room of its
own, as ArduPilot has ArduCopter/ over its libraries/: ``copter`` (multirotors).  Never
imports :mod:`vehicles` or MAVLink."""
from autopilot.copter.airframe import Airframe
from autopilot.copter.autopilot import Autopilot
from autopilot.copter.modes import Mode
from autopilot.params import ParameterTable

__all__ = ["Airframe", "Autopilot", "Mode", "ParameterTable"]
