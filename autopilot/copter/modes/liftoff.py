"""Leaving the ground as ArduCopter's auto takeoff does (``Mode::auto_takeoff_run``
while ``land_complete``), for GUIDED takeoff and AUTO's NAV_TAKEOFF.

Until the vehicle moves, nothing steers it: the throttle rises from zero by
1/TKOFF_SLEW_TIME per second with the attitude held level at the present heading, the
rate and position integrators reset every update and no horizontal navigation -- so a
vehicle standing in a strong wind does not lean into it on its feet (the position loop
would tilt the target ~30 deg at 15 m/s, the attitude error on the ground would wind the
rate loop up and saturate the mixer, and a Y6 never left the ground).  It has left the
ground once the throttle reaches min(TKOFF_THR_MAX, 0.9), or it climbs faster than a
tenth of WPNAV_SPEED_UP, or it accelerates upwards at more than half the takeoff's
vertical acceleration limit (ArduCopter's WPNAV_ACCEL_Z default, 1 m/s^2); then the
flight mode flies the climb from where the vehicle is, its target starting at the
vehicle's climb rate (``FlightMode.climb_from_here``); a takeoff that settles back onto
its feet runs the ramp again (:meth:`LiftoffRamp.resume`).
"""
from __future__ import annotations

from autopilot.layout import SP_RESET

CLIMB_FRACTION = 0.1                # of WPNAV_SPEED_UP: "velocity > 10% maximum velocity"
LIFTOFF_ACCEL_M_S2 = 0.5            # half WPNAV_ACCEL_Z's default 100 cm/s/s
THROTTLE_CEILING = 0.9              # MIN(TKOFF_THR_MAX, 0.9)


class LiftoffRamp:
    """The ground phase of one takeoff; :meth:`update` (each mode update) answers whether
    the vehicle has left the ground (and tells the autopilot so)."""

    def __init__(self, ap) -> None:
        self.ap = ap
        self.heading_rad = float(ap.euler[2])
        self.throttle = 0.0
        p = ap.params
        self.slew_s = max(0.25, float(p["TKOFF_SLEW_TIME"]))
        self.ceiling = min(float(p["TKOFF_THR_MAX"]), THROTTLE_CEILING)
        self.climb_m_s = CLIMB_FRACTION * float(p["WPNAV_SPEED_UP"]) / 100.0

    @classmethod
    def resume(cls, ap) -> "LiftoffRamp":
        """The ramp again, from the throttle the vehicle has now, for a takeoff that has
        settled back onto its feet before the climb was done (ArduCopter's auto takeoff
        runs its ground branch whenever land_complete is set, throttle continuing from
        the attitude controller's throttle in)."""
        ramp = cls(ap)
        ramp.throttle = min(ap.throttle_demand, ramp.ceiling)
        return ramp

    def update(self, dt: float) -> bool:
        ap = self.ap
        self.throttle = min(1.0, self.throttle + dt / self.slew_s)
        climb = -float(ap.velocity_ned[2])
        accel_up = -float(ap.accel_ef_filtered[2])
        if self.throttle >= self.ceiling or climb >= self.climb_m_s or accel_up >= LIFTOFF_ACCEL_M_S2:
            ap.lifted_off()
            return True
        t = ap.targets
        t.angles(0.0, 0.0)
        t.yaw(self.heading_rad)
        t.throttle(self.throttle)
        ap.sp[SP_RESET] = 1.0              # the integrators start from zero at liftoff
        return False
