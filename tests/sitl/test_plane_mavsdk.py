"""MAVSDK-Python (PyPI ``mavsdk`` 4 and its mavsdk_server) flies the aerosonde against
``skyloop run --vehicle aerosonde`` on its ArduPilot-plane path: health, a raw mission
(NAV_TAKEOFF, waypoints, a loiter, DO_LAND_START, approach, NAV_LAND) uploaded and read
back, arm, start (AUTO), ``return_to_launch`` (RTL) and ``hold`` (LOITER) in flight, then
the mission's landing from DO_LAND_START to the disarm.  MAVSDK decides from the
messages: the flight mode from HEARTBEAT's ArduPlane custom mode (MAV_TYPE_FIXED_WING),
health from SYS_STATUS / HOME_POSITION, progress from MISSION_CURRENT, the landed state
from EXTENDED_SYS_STATE.  Lockstep at max speed."""
from __future__ import annotations

import asyncio

import pytest

from autopilot.mission import DO_LAND_START
from sitl.missionfile import load_mission
from sitl.testing import free_udp_port, sitl_server

from tests.paths import MISSIONS
from tests.sitl.test_mavsdk import autopilot_system, first, poll, watch_health

try:        # the package is a test dependency; skip only if its native library cannot load here
    from mavsdk.asyncio.plugins.action import ActionAsync
    from mavsdk.asyncio.plugins.mission_raw import MissionItem, MissionRawAsync
    from mavsdk.asyncio.plugins.telemetry import FlightMode, LandedState, TelemetryAsync
except OSError as exc:                     # pragma: no cover -- platform without the binary
    pytest.skip(f"mavsdk native library does not load: {exc}", allow_module_level=True)

SPEEDUP = 0.0                              # lockstep, as fast as it runs
FRAME_GLOBAL, FRAME_GLOBAL_RELATIVE_ALT, FRAME_GLOBAL_RELATIVE_ALT_INT = 0, 3, 6


def circuit_items() -> list[MissionItem]:
    """missions/plane_circuit.waypoints as MAVSDK raw items (MISSION_ITEM_INT: degrees
    x 1e7, the relative frame as its _INT form); home at seq 0 as ArduPilot's."""
    out = []
    for it in load_mission(MISSIONS / "plane_circuit.waypoints"):
        frame = FRAME_GLOBAL_RELATIVE_ALT_INT if it.frame == FRAME_GLOBAL_RELATIVE_ALT else it.frame
        out.append(MissionItem(it.seq, frame, it.command, 1 if it.seq == 1 else 0, it.autocontinue,
                               it.param1, it.param2, it.param3, it.param4,
                               int(round(it.x * 1e7)), int(round(it.y * 1e7)), it.z, 0))
    return out


async def fly(port: int, sitl) -> None:
    async with autopilot_system(port) as system:
        telemetry, action, mission = TelemetryAsync(system), ActionAsync(system), MissionRawAsync(system)
        ap = sitl.server.sim.autopilot
        try:
            await first(telemetry.subscribe_health(), lambda h: all(vars(h).values()), 120,
                        "health all ok (calibration, positions, home, armable)")
            items = circuit_items()
            await mission.upload_mission(items)
            back = await mission.download_mission()
            # seq 0 comes back as the vehicle's home (ArduPilot's), the rest as sent
            assert [(i.seq, i.command) for i in back] == [(i.seq, i.command) for i in items]
            assert [(i.x, i.y, i.z) for i in back[1:]] == [(i.x, i.y, i.z) for i in items[1:]]
            assert ap.mission.count == len(items)
            assert await telemetry.flight_mode() == FlightMode.MANUAL

            await action.arm()
            await mission.start_mission()                                   # AUTO
            await first(telemetry.subscribe_flight_mode(), lambda m: m == FlightMode.MISSION, 30, "MISSION (AUTO)")
            assert ap.mode.name == "AUTO"
            await first(telemetry.subscribe_position(), lambda p: p.relative_altitude_m > 35.0, 120,
                        "NAV_TAKEOFF's climb")
            assert await telemetry.in_air()
            await first(mission.subscribe_mission_progress(), lambda p: p.current >= 3, 120,
                        "the mission at its second waypoint")

            await action.return_to_launch()                                 # RTL
            await first(telemetry.subscribe_flight_mode(), lambda m: m == FlightMode.RETURN_TO_LAUNCH, 30, "RTL")
            assert ap.mode.name == "RTL"
            await first(poll(lambda: _async(ap.mode_obj.home_reached)), bool, 180, "RTL at home")

            await action.hold()                                             # LOITER
            await first(telemetry.subscribe_flight_mode(), lambda m: m == FlightMode.HOLD, 30, "HOLD (LOITER)")
            assert ap.mode.name == "LOITER" and await telemetry.in_air()

            # goto_location: MAVSDK's ArduPilot path sets GUIDED, then DO_REPOSITION (AMSL)
            home = await telemetry.home()
            await action.goto_location(home.latitude_deg + 0.003, home.longitude_deg, home.absolute_altitude_m + 70, 0)
            assert ap.mode.name == "GUIDED"          # MAVSDK-Python's FlightMode has no GUIDED (UNKNOWN)
            target = ap.mode_obj.task.centre
            assert abs(target[0] - ap.home_ned[0] - 0.003 * 111_320) < 5 and abs(ap.mode_obj.task.height_m - ap.home_height_m - 70) < 1

            land_start = next(i.seq for i in items if i.command == DO_LAND_START)
            await mission.set_current_mission_item(land_start)
            await mission.start_mission()                                   # AUTO, the landing
            await first(telemetry.subscribe_flight_mode(), lambda m: m == FlightMode.MISSION, 30, "MISSION again")
            await first(telemetry.subscribe_landed_state(), lambda s: s == LandedState.ON_GROUND, 300,
                        "landed on the runway")
            await first(telemetry.subscribe_armed(), lambda armed: not armed, 60, "disarm after LAND_DISARMDELAY")
            sim = sitl.server.sim
            assert not sim.aircraft.crashed and sim.aircraft.on_ground
            along = abs(sim.truth_relative_to_autopilot()[0] - ap.home_ned[0])       # the runway runs north-south
            assert along < 300.0, along
        finally:
            for plugin in (mission, action, telemetry):
                plugin.destroy()


async def _async(value):
    return value


def test_mavsdk_flies_the_aerosonde_mission_rtl_hold_and_landing():
    port = free_udp_port()
    with sitl_server(port, vehicle="aerosonde", speedup=SPEEDUP) as sitl:
        asyncio.run(asyncio.wait_for(fly(port, sitl), 400))
        assert sitl.server.stats["handler_errors"] == 0


def test_mavsdk_plane_health_local_position_only_once_the_filter_aids():
    """MAVSDK counts any LOCAL_POSITION_NED as "local position ok": ArduPilot sends none
    before the filter aids from its origin (AP_AHRS::get_relative_position_NED_origin), so
    the aircraft's local position is never ok before EKF3 uses the GPS -- it flickered
    True/False every second from boot (LOCAL_POSITION_NED vs SYS_STATUS's GPS bit)."""
    port = free_udp_port()
    with sitl_server(port, vehicle="aerosonde", speedup=SPEEDUP) as sitl:
        seen = asyncio.run(watch_health(port, sitl))
    assert not all(seen[0][3].values())
    assert all(using for _, using, _, h in seen if h["is_local_position_ok"])
    assert all(using for _, using, _, h in seen if h["is_armable"])
    assert all(seen[-1][3].values())
