"""Telemetry streams: which message goes to which peer how often (simulation time).

Every peer starts with ArduPilot SITL-like default rates and its own schedule, changed
by SET_MESSAGE_INTERVAL (per message) or REQUEST_DATA_STREAM (per ArduPilot stream group).
A message due for several peers at the same tick is built once.
"""
from __future__ import annotations

from dataclasses import dataclass, field

from sitl.mavlink.codec import mavlink as M
from sitl.mavlink.messages import BUILDER_BY_ID, BUILDERS

US = 1_000_000
# message -> default rate, Hz (ArduPilot SITL GCS link defaults, SR0_*)
DEFAULT_RATES_HZ = {
    "HEARTBEAT": 1, "SYS_STATUS": 2, "ATTITUDE": 10, "ATTITUDE_QUATERNION": 10,
    "GLOBAL_POSITION_INT": 5, "LOCAL_POSITION_NED": 5, "GPS_RAW_INT": 2, "VFR_HUD": 4,
    "RAW_IMU": 2, "SCALED_IMU": 2, "SCALED_PRESSURE": 2, "BATTERY_STATUS": 1,
    "SERVO_OUTPUT_RAW": 2, "RC_CHANNELS": 2, "EXTENDED_SYS_STATE": 1, "NAV_CONTROLLER_OUTPUT": 2,
    "MISSION_CURRENT": 1, "SYSTEM_TIME": 1, "SIMSTATE": 4, "EKF_STATUS_REPORT": 1,
    "HOME_POSITION": 0.2, "POSITION_TARGET_LOCAL_NED": 2, "GIMBAL_DEVICE_ATTITUDE_STATUS": 1,
}
# REQUEST_DATA_STREAM groups (ArduPilot's streams)
STREAM_GROUPS = {
    M.MAV_DATA_STREAM_RAW_SENSORS: ("RAW_IMU", "SCALED_IMU", "SCALED_PRESSURE"),
    M.MAV_DATA_STREAM_EXTENDED_STATUS: ("SYS_STATUS", "GPS_RAW_INT", "NAV_CONTROLLER_OUTPUT",
                                        "MISSION_CURRENT", "EKF_STATUS_REPORT"),
    M.MAV_DATA_STREAM_RC_CHANNELS: ("SERVO_OUTPUT_RAW", "RC_CHANNELS"),
    M.MAV_DATA_STREAM_POSITION: ("GLOBAL_POSITION_INT", "LOCAL_POSITION_NED"),
    M.MAV_DATA_STREAM_EXTRA1: ("ATTITUDE", "SIMSTATE"),
    M.MAV_DATA_STREAM_EXTRA2: ("VFR_HUD",),
    M.MAV_DATA_STREAM_EXTRA3: ("SYSTEM_TIME", "BATTERY_STATUS", "EXTENDED_SYS_STATE",
                               "GIMBAL_DEVICE_ATTITUDE_STATUS"),
}
MAX_RATE_HZ = 400.0


def msg_id(name: str) -> int:
    return getattr(M, f"MAVLINK_MSG_ID_{name}")


DEFAULT_INTERVALS_US = {msg_id(n): int(US / hz) for n, hz in DEFAULT_RATES_HZ.items()}


@dataclass
class Schedule:
    """One peer's message intervals (us; absent = not streamed) and next due times."""

    intervals: dict[int, int] = field(default_factory=lambda: dict(DEFAULT_INTERVALS_US))
    due: dict[int, int] = field(default_factory=dict)
    next_us: int = 0                      # earliest due time of any message (a cheap skip)

    def set_interval(self, message_id: int, interval_us: float, now_us: int) -> None:
        if interval_us < 0:
            self.intervals.pop(message_id, None)
        elif interval_us == 0:
            if message_id in DEFAULT_INTERVALS_US:
                self.intervals[message_id] = DEFAULT_INTERVALS_US[message_id]
            else:
                self.intervals.pop(message_id, None)
        else:
            self.intervals[message_id] = max(int(interval_us), int(US / MAX_RATE_HZ))
        self.due[message_id] = now_us
        self.next_us = min(self.next_us, now_us)


def supported(message_id: int) -> bool:
    return message_id in BUILDER_BY_ID


class Streams:
    """Schedules for every peer; ``due(now)`` yields (peer, packed bytes)."""

    def __init__(self, link, builders: dict | None = None) -> None:
        """``builders``: message id -> builder (default the copter's, BUILDER_BY_ID)."""
        self.link = link
        self.builders = BUILDER_BY_ID if builders is None else builders
        self.schedules: dict[object, Schedule] = {}

    def schedule(self, peer) -> Schedule:
        s = self.schedules.get(peer)
        if s is None:
            s = self.schedules[peer] = Schedule()
        return s

    def due(self, peers, now_us: int):
        cache: dict[int, bytes | None] = {}
        for peer in peers:
            sched = self.schedule(peer)
            if now_us < sched.next_us:
                continue
            due = sched.due
            earliest = None
            for mid, interval in sched.intervals.items():
                t = due.get(mid, now_us)
                if now_us >= t:
                    t = due[mid] = max(t + interval, now_us - interval)
                    if mid not in cache:
                        cache[mid] = self.builders[mid](self.link)
                    data = cache[mid]
                    if data is not None:
                        yield peer, data
                if earliest is None or t < earliest:
                    earliest = t
            sched.next_us = now_us if earliest is None else earliest

    def request_data_stream(self, peer, stream_id: int, rate_hz: int, start: int, now_us: int) -> None:
        names = (n for group in STREAM_GROUPS.values() for n in group) if stream_id == M.MAV_DATA_STREAM_ALL \
            else STREAM_GROUPS.get(stream_id, ())
        sched = self.schedule(peer)
        for name in names:
            interval = -1 if (not start or rate_hz <= 0) else US / rate_hz
            sched.set_interval(msg_id(name), interval, now_us)

    def build(self, message_id: int) -> bytes | None:
        builder = self.builders.get(message_id)
        return builder(self.link) if builder else None


__all__ = ["BUILDERS", "DEFAULT_RATES_HZ", "Streams", "msg_id", "supported"]
