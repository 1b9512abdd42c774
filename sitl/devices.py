"""The simulator's side of the mission devices: what the autopilot's outputs do to the world.

* the gimbal (``vehicles.gimbal``) slews its joints toward the autopilot mount's joint
  targets, at the slow-loop rate;
* the camera takes a photo when the autopilot's camera triggers (its CAMERA event): where
  the vehicle and the camera truly were at the shutter -- position, attitude, the
  gimbal's angles, the ground footprint on flat ground at home -- beside the estimate
  the autopilot reported (:class:`Photo`);
* the payload (``vehicles.payload``) leaves the airframe when the output that works its
  release reads a release PWM: mass and inertia change in the physics, and the autopilot
  learns it only as its hover-thrust estimate follows.  A payload hanging below the
  landing gear (``drop_m``) rests on the ground while held once the vehicle is that low:
  the ground carries its weight.

Everything runs as a simulation observer (or event listener) on the slow-loop ticks of
both the fused and the step-by-step paths, so the two stay identical.
"""
from __future__ import annotations

import logging
from dataclasses import asdict, dataclass, field

import numpy as np

from autopilot.io import Event, EventKind
from vehicles.gimbal import CameraSpec, Gimbal, GimbalSpec, euler_of_dcm, ground_footprint
from vehicles.layout import P_GROUND_D, X_PD
from vehicles.payload import PayloadSpec, combined_mass_properties
from vehicles.rotation import euler_to_quat

log = logging.getLogger(__name__)
RESTING_HYSTERESIS_M = 0.05     # a resting payload is lifted again this much above its touch height


@dataclass
class Photo:
    """One photo: the autopilot's estimate at the shutter (what CAMERA_FEEDBACK says) and
    the truth.  Positions: NED m from the simulation home, geodetic deg / m AMSL; angles
    rad, 3-2-1; ``footprint_ne_m``: the image corners on the ground (NE m), [] if the camera
    does not look at the ground."""

    index: int
    t_us: int
    estimate: dict
    true_position_ned_m: list
    true_latitude_deg: float
    true_longitude_deg: float
    true_altitude_m: float
    true_vehicle_euler_rad: list
    true_camera_euler_rad: list
    gimbal_joints_rad: list
    footprint_ne_m: list = field(default_factory=list)

    def to_dict(self) -> dict:
        return asdict(self)


class SimDevices:
    def __init__(self, sim, payload: PayloadSpec | None, gimbal: GimbalSpec | None = None,
                 optics: CameraSpec | None = None) -> None:
        self.sim = sim
        self.gimbal = Gimbal(gimbal or GimbalSpec())
        self.optics = optics or CameraSpec()
        self.payload = payload
        self.payload_state = "attached" if payload is not None else "none"
        self.notes: list[str] = []
        self.photos: list[Photo] = []
        self._photo_listeners: list = []
        spec = sim.spec
        self._bare = (spec.mass_kg, spec.inertia)
        self._period_s = sim.autopilot.slow_divider * sim.ap_period_us * 1e-6
        if payload is not None:
            sim.aircraft.set_mass_properties(*combined_mass_properties(*self._bare, payload))
        sim.autopilot.on_event(self._on_event)
        sim.observe(self.update, sim.autopilot.slow_divider * sim.ap_period_us)

    def on_photo(self, fn) -> None:
        """Call ``fn(photo)`` for every photo taken (recorders)."""
        self._photo_listeners.append(fn)

    # -- every slow-loop tick -----------------------------------------------------------
    def update(self, sim) -> None:
        self.gimbal.step(self._period_s, sim.autopilot.mount.joint_target_rad)
        if self.payload is not None and self.payload_state != "released":
            self._payload(sim)

    def _payload(self, sim) -> None:
        p, ac = self.payload, sim.aircraft
        pwm = sim.autopilot.servos.pwm[p.release_output - 1]
        if 0 < pwm < p.release_below_pwm:
            self._set_payload("released", sim)
            return
        if p.drop_m <= 0.0:
            return
        height = float(ac._params[P_GROUND_D] - ac.x[X_PD])      # above the resting height, m
        if self.payload_state == "attached" and height <= p.drop_m:
            self._set_payload("resting", sim)
        elif self.payload_state == "resting" and height > p.drop_m + RESTING_HYSTERESIS_M:
            self._set_payload("attached", sim)

    def _set_payload(self, state: str, sim) -> None:
        self.payload_state = state
        ac = sim.aircraft
        if state == "attached":
            ac.set_mass_properties(*combined_mass_properties(*self._bare, self.payload))
        else:
            ac.set_mass_properties(*self._bare)
        note = f"payload {state} at {sim.time_s:.2f} s ({ac.mass_kg:.3f} kg flying)"
        self.notes.append(note)
        log.info(note)

    # -- the shutter ------------------------------------------------------------------------
    def _on_event(self, ev: Event) -> None:
        if ev.kind != EventKind.CAMERA:
            return
        sim = self.sim
        ac = sim.aircraft
        cam = self.gimbal.camera_dcm(ac.quaternion)
        pos = ac.position_ned
        corners = ground_footprint(cam, pos, float(ac._params[P_GROUND_D]), self.optics)
        loc = ac.location
        photo = Photo(int(ev.data["index"]), sim.time_us, dict(ev.data), pos.tolist(), loc.lat_deg,
                      loc.lon_deg, loc.alt_m, [float(v) for v in ac.euler],
                      list(euler_of_dcm(cam)), self.gimbal.joints_rad.tolist(),
                      corners.tolist() if corners is not None else [])
        self.photos.append(photo)
        for fn in self._photo_listeners:
            fn(photo)

    def camera_attitude(self) -> tuple[float, float, float]:
        """The camera's true (roll, pitch, yaw), rad, now."""
        return euler_of_dcm(self.gimbal.camera_dcm(self.sim.aircraft.quaternion))

    def camera_quaternion(self) -> np.ndarray:
        """The camera's true attitude [w, x, y, z] (camera -> NED)."""
        return euler_to_quat(*self.camera_attitude())
