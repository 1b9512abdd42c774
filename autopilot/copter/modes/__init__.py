"""Flight modes, one class per mode, chosen from :data:`MODE_CLASSES` by ArduCopter number."""
from autopilot.copter.modes.auto import Auto
from autopilot.copter.modes.base import FlightMode, Mode
from autopilot.copter.modes.guided import Guided
from autopilot.copter.modes.manual import AltHold, Stabilize
from autopilot.copter.modes.position import Brake, Loiter
from autopilot.copter.modes.rtl_land import RTL, Land

MODE_CLASSES: dict[Mode, type[FlightMode]] = {
    Mode.STABILIZE: Stabilize, Mode.ALT_HOLD: AltHold, Mode.AUTO: Auto, Mode.GUIDED: Guided,
    Mode.LOITER: Loiter, Mode.RTL: RTL, Mode.LAND: Land, Mode.BRAKE: Brake,
}

__all__ = ["MODE_CLASSES", "FlightMode", "Mode"]
