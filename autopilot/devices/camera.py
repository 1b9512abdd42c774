"""The camera controller (ArduPilot's AP_Camera): when to take a photo -- by distance
travelled (CAM1_TRIGG_DIST, DO_SET_CAM_TRIGG_DIST), by time (IMAGE_START_CAPTURE), on
command (DO_DIGICAM_CONTROL, IMAGE_START_CAPTURE single) -- and what the autopilot knows
at the shutter: its own estimate of position and attitude, which it reports as
CAMERA_FEEDBACK.

A photo is an :class:`~autopilot.io.EventKind.CAMERA` event whose data hold the image
index and that estimate; the simulator's camera listens for it and records where the
vehicle and its gimbal truly were at that instant.  Checked at the slow-loop rate (50 Hz,
as AP_Camera::update), so a distance-triggered photo comes at most one loop period of
travel late.
"""
from __future__ import annotations

import math

from autopilot.io import EventKind, Severity
from autopilot.location import Location


class Camera:
    def __init__(self, ap) -> None:
        self.ap = ap
        self.params = ap.params
        self.image_index = 0
        self.last_shot_s = -1e9
        self.last_location: Location | None = None     # where the distance is counted from
        self.interval_s = 0.0                          # time-lapse interval (0: off)
        self.remaining = 0                             # time-lapse photos left (-1: unlimited)
        # the distance in use: CAM1_TRIGG_DIST, or what DO_SET_CAM_TRIGG_DIST set (as
        # ArduPilot's set() without a save: a later parameter file keeps CAM1_TRIGG_DIST)
        self._param_dist = self.params["CAM1_TRIGG_DIST"]
        self.trigger_distance_m = self._param_dist

    @property
    def present(self) -> bool:
        return self.params["CAM1_TYPE"] != 0

    # -- commands ------------------------------------------------------------------------
    def set_trigger_distance(self, distance_m: float) -> None:
        self.trigger_distance_m = max(0.0, min(1000.0, distance_m))
        self.last_location = None

    def _distance(self) -> float:
        """The trigger distance; a change of CAM1_TRIGG_DIST (a ground station) takes over."""
        if self.params["CAM1_TRIGG_DIST"] != self._param_dist:
            self._param_dist = self.trigger_distance_m = self.params["CAM1_TRIGG_DIST"]
        return self.trigger_distance_m

    def take_multiple_pictures(self, interval_s: float, count: int) -> None:
        """A photo every ``interval_s`` (at least CAM1_INTRVAL_MIN), ``count`` of them (-1:
        until stopped), the first now."""
        self.interval_s = max(interval_s, self.params["CAM1_INTRVAL_MIN"], 0.02)
        self.remaining = count
        if self.take_picture() and self.remaining > 0:
            self.remaining -= 1

    def stop_capture(self) -> None:
        self.interval_s = 0.0
        self.remaining = 0

    def take_picture(self) -> bool:
        """Trigger now (refused without a camera, or sooner than CAM1_INTRVAL_MIN after the
        last); emits the CAMERA event with the estimate at the shutter."""
        ap = self.ap
        if not self.present:
            return False
        if ap.time_s - self.last_shot_s < self.params["CAM1_INTRVAL_MIN"]:
            return False
        self.last_shot_s = ap.time_s
        self.image_index += 1
        loc = ap.location
        self.last_location = loc
        roll, pitch, yaw = ap.euler
        data = {"index": self.image_index, "time_s": ap.time_s,
                "lat": loc.lat_deg if loc else 0.0, "lon": loc.lon_deg if loc else 0.0,
                "alt_msl": loc.alt_m if loc else 0.0, "alt_rel": ap.altitude_above_home_m,
                "roll": roll, "pitch": pitch, "yaw": yaw}
        ap.emit(EventKind.CAMERA, f"Photo {self.image_index}", Severity.DEBUG, data)
        return True

    # -- loop ----------------------------------------------------------------------------
    def update(self) -> None:
        if not self.present or (self.interval_s == 0.0 and self._distance() <= 0
                                and self.last_location is None):
            return
        ap = self.ap
        if self.interval_s > 0 and self.remaining != 0 and ap.time_s - self.last_shot_s >= self.interval_s - 1e-9:
            if self.take_picture() and self.remaining > 0:
                self.remaining -= 1
        self._distance_trigger()

    def _distance_trigger(self) -> None:
        """AP_Camera_Backend::update: a photo each CAM1_TRIGG_DIST m of (estimated,
        horizontal) travel from the last one, with a 3D fix, in AUTO if CAM1_AUTO_ONLY."""
        ap = self.ap
        dist = self._distance()
        if dist <= 0:
            self.last_location = None
            return
        if ap.gps is None or ap.gps.fix_type < 3 or not ap.position_ok:
            return
        if self.params["CAM1_AUTO_ONLY"] and not getattr(ap.mode_obj, "is_auto", False):
            return
        here = ap.location
        if self.last_location is None:
            self.last_location = here
            return
        if math.isclose(here.distance_m(self.last_location), 0.0) or here.distance_m(self.last_location) < dist:
            return
        self.take_picture()
