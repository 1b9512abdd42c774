"""NAV_PAYLOAD_PLACE (ArduCopter's PayloadPlace): fly to the location at the current altitude,
descend at PLDP_SPEED_DN (or LAND_SPEED), learn the thrust the steady descent takes, and
when the thrust falls below PLDP_THRESH of it for half a second -- the payload is resting
on the ground -- (or the vehicle lands) release the gripper, wait PLDP_DELAY, and climb
back to where the descent began.  param1 > 0 limits the descent (m).
"""
from __future__ import annotations

from enum import Enum

import numpy as np

from autopilot.io import Severity
from autopilot.layout import S_THRUST, S_VEL_TGT
from autopilot.copter.modes.nav_base import Carry, Nav

THRUST_CAL_S = 2.0            # descent_thrust_cal_duration_ms
PLACED_CHECK_S = 0.5          # placed_check_duration_ms
DESCENT_ESTABLISHED = 0.95    # the descent counts as steady at this fraction of its speed
ASCENT_DONE_M = 0.5
PREFIX = "PayloadPlace:"


class State(Enum):
    FLY = "fly to location"
    DESCENT_START = "descent start"
    DESCENT = "descent"
    RELEASE = "release"
    RELEASING = "releasing"
    DELAY = "delay"
    ASCENT = "ascent"
    DONE = "done"


class PayloadPlace(Nav):
    from_ground = True

    def start(self) -> None:
        m = self.mode
        carry = m.take_carry()
        self.hold_ne = carry.pos[0:2].copy()
        self.max_descent_m = max(0.0, self.item.param1)
        m.yaw.hold()
        if self.item.has_position:
            dest = m.destination(self.item, carry.pos)
            dest[2] = carry.pos[2]
            self.seg = m.make_leg(carry.pos, dest, m.speed_xy(), 0.0, carry.speed)
            self.hold_ne = dest[0:2].copy()
            self.state = State.FLY
        else:
            self.state = State.DESCENT_START

    # -- the state machine ----------------------------------------------------------------------
    def update(self, dt: float) -> bool:
        ap = self.ap
        now = ap.time_s
        gripper = ap.servos.gripper
        if gripper.valid and gripper.released():
            if self.state in (State.FLY, State.DESCENT_START):
                ap.text(f"{PREFIX} Abort: Gripper Open")
                self.start_d = ap.position_ned[2]
                self.state = State.DONE
            elif self.state == State.DESCENT:
                ap.text(f"{PREFIX} Manual release")
                self.state = State.RELEASE
        if self.state == State.FLY:
            self.mode.nav_limits(self.mode.speed_xy())
            self.mode.fly_segment(self.seg, dt)
            if self.seg.done:
                self.state = State.DESCENT_START
            return False
        if self.state == State.DESCENT_START:
            self.start_d = ap.position_ned[2]
            self.established_s = now
            speed = ap.params["PLDP_SPEED_DN"] or ap.param_m("LAND_SPEED")
            self.descent_speed = min(speed, ap.param_m("WPNAV_SPEED_DN"))
            self.descent_thrust = 1.0
            self.place_start_s = now
            self.state = State.DESCENT
        if self.state == State.DESCENT:
            self._descent(now)
        if self.state == State.RELEASE:
            if gripper.valid:
                ap.text(f"{PREFIX} Releasing the gripper")
                gripper.release()
                self.state = State.RELEASING
            else:
                self.state = State.DELAY
        if self.state == State.RELEASING and (not gripper.valid or gripper.released()):
            self.state = State.DELAY
        if self.state == State.DELAY and now - self.place_start_s >= PLACED_CHECK_S + ap.params["PLDP_DELAY"]:
            self.state = State.ASCENT
            if ap.landed:
                ap.start_flying()
        if self.state == State.ASCENT and abs(ap.position_ned[2] - self.start_d) < ASCENT_DONE_M:
            self.state = State.DONE
        self._command()
        return self.state == State.DONE

    def _descent(self, now: float) -> None:
        ap = self.ap
        if self.max_descent_m > 0 and ap.position_ned[2] - self.start_d > self.max_descent_m:
            ap.text(f"{PREFIX} Reached maximum descent", Severity.WARNING)
            self.state = State.ASCENT
            return
        thrust = float(ap.st[S_THRUST])
        # the descent is steady once the target reached its rate -- and, before the thrust is
        # calibrated, the vehicle too (the thrust dips while it still accelerates downward)
        calibrated = now - self.established_s >= THRUST_CAL_S
        speed = ap.st[S_VEL_TGT + 2] if calibrated else min(ap.st[S_VEL_TGT + 2], ap.velocity_ned[2])
        if speed < DESCENT_ESTABLISHED * self.descent_speed:
            self.established_s = now                         # not yet at the descent rate
        elif now - self.established_s < THRUST_CAL_S:
            self.descent_thrust = min(self.descent_thrust, thrust)
            self.place_start_s = now
        elif thrust > ap.params["PLDP_THRESH"] * self.descent_thrust:
            self.place_start_s = now
        elif now - self.place_start_s > PLACED_CHECK_S:
            self.state = State.RELEASE
            ap.text(f"{PREFIX} payload release thrust threshold: "
                    f"{ap.params['PLDP_THRESH'] * self.descent_thrust:f}")

    def _command(self) -> None:
        """Setpoints of the state: descend, hold the altitude, or climb back."""
        m, ap = self.mode, self.ap
        if ap.landed and self.state != State.ASCENT:
            ap.ground_idle()
            return
        m.nav_limits(m.speed_xy())
        ne = self.hold_ne
        if self.state == State.DESCENT:
            m.t.horizontal_position(ne)
            m.t.climb_rate(self.descent_speed)
        elif self.state in (State.RELEASE, State.RELEASING, State.DELAY):
            m.t.horizontal_position(ne)
            m.t.climb_rate(0.0)
        else:
            m.t.position(np.array([ne[0], ne[1], self.start_d]))

    def on_landed(self) -> bool:
        if self.state == State.DESCENT:
            self.ap.text(f"{PREFIX} landed")
            self.place_start_s = self.ap.time_s
            self.state = State.RELEASE
        return False

    def destination(self) -> np.ndarray:
        return np.array([self.hold_ne[0], self.hold_ne[1], self.ap.position_ned[2]])

    def carry(self) -> Carry:
        return Carry(np.array([self.hold_ne[0], self.hold_ne[1], self.start_d]))
