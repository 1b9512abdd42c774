"""Plane flight modes, one class per mode, by ArduPlane number."""
from autopilot.plane.modes.auto import RTL, Auto, Circle, Guided, LoiterMode, TakeoffMode
from autopilot.plane.modes.base import FlightMode, Mode
from autopilot.plane.modes.manual import Cruise, FlyByWireA, FlyByWireB, Manual, Stabilize

MODE_CLASSES: dict[Mode, type[FlightMode]] = {
    Mode.MANUAL: Manual, Mode.CIRCLE: Circle, Mode.STABILIZE: Stabilize, Mode.FBWA: FlyByWireA,
    Mode.FBWB: FlyByWireB, Mode.CRUISE: Cruise, Mode.AUTO: Auto, Mode.RTL: RTL,
    Mode.LOITER: LoiterMode, Mode.TAKEOFF: TakeoffMode, Mode.GUIDED: Guided,
}

__all__ = ["MODE_CLASSES", "FlightMode", "Mode"]
