"""MAVSDK-Python (PyPI ``mavsdk`` 4, the native binding) flies a mission against the SITL.

The SDK listens (``udpin://0.0.0.0:PORT``) where the SITL's UDP-out link sends, as with
ArduPilot SITL's ``--out``; it then decides everything from the messages it gets: health
from SYS_STATUS / HOME_POSITION / LOCAL_POSITION_NED, mission progress from
MISSION_CURRENT and MISSION_ITEM_REACHED, landed state from EXTENDED_SYS_STATE.
"""
from __future__ import annotations

import asyncio
import contextlib
import math

import pytest

from sitl.testing import free_udp_port, sitl_server

try:        # the package is a test dependency; skip only if its native library cannot load here
    from mavsdk.asyncio import ComponentType, Configuration, Mavsdk
    from mavsdk.asyncio.plugins.action import ActionAsync
    from mavsdk.asyncio.plugins.mission_raw import MissionItem, MissionRawAsync
    from mavsdk.asyncio.plugins.telemetry import LandedState, TelemetryAsync
except OSError as exc:                     # pragma: no cover -- platform without the binary
    pytest.skip(f"mavsdk native library does not load: {exc}", allow_module_level=True)

SPEEDUP = 10.0
HOME_LAT, HOME_LON, HOME_ALT = -35.363261, 149.165230, 584.0      # DEFAULT_HOME
FRAME_GLOBAL, FRAME_GLOBAL_RELATIVE_ALT_INT = 0, 6
NAV_WAYPOINT = 16
D_LAT_20M = 20.0 / 111_320.0                                     # 20 m north in degrees
D_LON_20M = 20.0 / (111_320.0 * math.cos(math.radians(HOME_LAT)))


def raw_item(seq: int, lat: float, lon: float, alt: float, frame: int, current: int = 0) -> MissionItem:
    return MissionItem(seq, frame, NAV_WAYPOINT, current, 1, 0.0, 0.0, 0.0, 0.0,
                       int(round(lat * 1e7)), int(round(lon * 1e7)), alt, 0)


def square_mission() -> list[MissionItem]:
    """Home at seq 0 (ArduPilot), then three waypoints at 10 m; the first is current."""
    rel = FRAME_GLOBAL_RELATIVE_ALT_INT
    return [raw_item(0, HOME_LAT, HOME_LON, HOME_ALT, FRAME_GLOBAL),
            raw_item(1, HOME_LAT + D_LAT_20M, HOME_LON, 10.0, rel, current=1),
            raw_item(2, HOME_LAT + D_LAT_20M, HOME_LON + D_LON_20M, 10.0, rel),
            raw_item(3, HOME_LAT, HOME_LON + D_LON_20M, 10.0, rel)]


async def first(stream, condition, timeout: float, what: str):
    """The first value of an async stream that meets ``condition``, within ``timeout`` s."""
    async def scan():
        async for value in stream:
            if condition(value):
                return value
    try:
        return await asyncio.wait_for(scan(), timeout)
    except asyncio.TimeoutError:
        raise AssertionError(f"MAVSDK: {what} not seen within {timeout} s") from None


@contextlib.asynccontextmanager
async def autopilot_system(port: int):
    """A ground-station MAVSDK listening on UDP ``port`` and the autopilot it found there."""
    config = Configuration.create_with_component_type(ComponentType.GROUND_STATION)
    async with Mavsdk(config) as sdk:
        await sdk.add_any_connection(f"udpin://0.0.0.0:{port}")
        system = await sdk.first_autopilot(timeout_s=30.0)
        assert system is not None, "MAVSDK found no autopilot"
        yield system


async def fly(port: int, sitl) -> None:
    config = Configuration.create_with_component_type(ComponentType.GROUND_STATION)
    async with Mavsdk(config) as sdk:
        await sdk.add_any_connection(f"udpin://0.0.0.0:{port}")
        system = await sdk.first_autopilot(timeout_s=30.0)
        assert system is not None, "MAVSDK found no autopilot"
        assert await system.get_system_id() == 1
        telemetry, action, mission = TelemetryAsync(system), ActionAsync(system), MissionRawAsync(system)
        try:
            health = await first(telemetry.subscribe_health(), lambda h: all(vars(h).values()), 60,
                                 "health all ok (calibration, positions, home, armable)")
            assert health.is_home_position_ok and health.is_armable
            assert await telemetry.health_all_ok()
            home = await telemetry.home()
            assert abs(home.latitude_deg - HOME_LAT) < 1e-4 and abs(home.longitude_deg - HOME_LON) < 1e-4

            items = square_mission()
            await mission.upload_mission(items)
            back = await mission.download_mission()
            assert [(i.seq, i.command) for i in back] == [(i.seq, i.command) for i in items]
            assert [(i.x, i.y) for i in back[1:]] == [(i.x, i.y) for i in items[1:]]
            ap = sitl.server.sim.autopilot
            assert ap.mission.count == len(items)

            await action.set_takeoff_altitude(10.0)
            await action.arm()
            await action.takeoff()
            await first(telemetry.subscribe_position(), lambda p: p.relative_altitude_m > 9.0, 60,
                        "takeoff to 10 m")
            assert await telemetry.in_air()

            # subscribed before the start, so no progress update is missed
            done = asyncio.ensure_future(first(
                mission.subscribe_mission_progress(), lambda p: p.total == len(items) and p.current == p.total,
                120, "mission progress reaching the end"))
            await asyncio.sleep(0.1)
            await mission.start_mission()
            await done
            await first(poll(mission.is_mission_finished), bool, 30, "mission finished")
            assert ap.runner.finished

            await action.return_to_launch()
            await first(telemetry.subscribe_landed_state(), lambda s: s == LandedState.ON_GROUND, 120,
                        "landed after RTL")
            await first(telemetry.subscribe_armed(), lambda armed: not armed, 30, "auto-disarm")
            assert not await telemetry.in_air()
            north, east, _ = sitl.server.sim.aircraft.position_ned
            assert math.hypot(north, east) < 2.0
        finally:
            for plugin in (mission, action, telemetry):
                plugin.destroy()


async def poll(fn, period_s: float = 0.2):
    """An async stream of ``await fn()`` every period."""
    while True:
        yield await fn()
        await asyncio.sleep(period_s)


def test_mavsdk_health_arm_takeoff_mission_rtl_land():
    port = free_udp_port()
    with sitl_server(port, speedup=SPEEDUP) as sitl:
        asyncio.run(asyncio.wait_for(fly(port, sitl), 240))
        assert sitl.server.stats["handler_errors"] == 0


async def watch_health(port: int, sitl) -> list[tuple[float, bool, bool, dict]]:
    """(vehicle time s, filter using GPS, home set, health flags) at each health update
    until everything is ok."""
    config = Configuration.create_with_component_type(ComponentType.GROUND_STATION)
    seen = []
    async with Mavsdk(config) as sdk:
        await sdk.add_any_connection(f"udpin://0.0.0.0:{port}")
        system = await sdk.first_autopilot(timeout_s=30.0)
        assert system is not None, "MAVSDK found no autopilot"
        telemetry = TelemetryAsync(system)
        try:
            async def scan():
                async for h in telemetry.subscribe_health():
                    ap = sitl.server.sim.autopilot
                    seen.append((ap.time_s, ap.nav.using_gps, ap.home is not None, dict(vars(h))))
                    if all(vars(h).values()):
                        return
            await asyncio.wait_for(scan(), 90)
        finally:
            telemetry.destroy()
    return seen


def test_mavsdk_health_goes_from_not_ok_to_ok_when_the_filter_aligns():
    """MAVSDK's health (SYS_STATUS bits, HOME_POSITION) is not ok while the filter
    aligns -- not armable before EKF3 uses the GPS (~30 s), no home before its origin is
    set -- and all ok within seconds of alignment."""
    port = free_udp_port()
    with sitl_server(port, speedup=SPEEDUP) as sitl:
        seen = asyncio.run(watch_health(port, sitl))
    assert not all(seen[0][3].values())
    assert all(using for _, using, _, h in seen if h["is_armable"])      # never armable early
    assert all(home for _, _, home, h in seen if h["is_home_position_ok"])
    t_ok = seen[-1][0]
    t_gps = next(t for t, using, _, _ in seen if using)
    assert 20.0 < t_gps <= t_ok < t_gps + 5.0
