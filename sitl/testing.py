"""Scripted tests against a running SITL, the way users test missions in CI.

``sitl_instance()`` starts a SITL server in a background thread on free ports of its own
(so tests run side by side) and yields a :class:`SitlClient`: a pymavlink connection
plus small helpers.  The simulation runs ``speedup`` times real time (a client is a
real-time program; at 'max' the vehicle would race through seconds while the script
thinks).  Example (also in the README)::

    from sitl.testing import sitl_instance

    def test_takeoff_and_land():
        with sitl_instance("quad-x", speedup=10) as sitl:
            sitl.wait_heartbeat()
            sitl.set_mode("GUIDED")
            sitl.arm()
            sitl.takeoff(10)
            sitl.wait_altitude(10, tolerance=0.5)
            sitl.set_mode("LAND")
            sitl.wait_disarmed()

A pytest fixture with the same client is ``sitl`` in ``sitl.testing`` (import it into a
conftest.py).  For other clients (MAVProxy, MAVSDK, raw sockets), ``sitl_server(port)``
starts the same SITL sending to a UDP port the client listens on and yields the running
:class:`SitlThread` (its ``server`` shows the vehicle's state).
"""
from __future__ import annotations

import contextlib
import logging
import socket
import threading
import time
from pathlib import Path

from pymavlink import mavutil

from autopilot import Mode
from autopilot.mission import MissionItem, xy_is_latlon
from sitl.mavlink.links import UdpOutLink
from sitl.mavlink.mission import item_from_msg
from sitl.mavlink.signing import timestamp_at
from sitl.missionfile import load_mission, load_plan
from sitl.server import ServerConfig, SitlServer
from skyloop.errors import SkyloopError

M = mavutil.mavlink
log = logging.getLogger(__name__)


def free_udp_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def free_tcp_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def lan_ipv4() -> str | None:
    """A non-loopback IPv4 address of this machine that a socket can bind, or None (a
    machine with loopback only).  Found without sending anything: a UDP socket
    "connected" to a routable address reports the interface it would leave by."""
    candidates = []
    for probe in ("192.0.2.1", "10.255.255.255", "198.51.100.1"):
        with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
            try:
                s.connect((probe, 9))
                candidates.append(s.getsockname()[0])
            except OSError:
                continue
    with contextlib.suppress(OSError):
        candidates += socket.gethostbyname_ex(socket.gethostname())[2]
    for address in candidates:
        if address.startswith("127.") or address == "0.0.0.0":
            continue
        with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
            try:
                s.bind((address, 0))
            except OSError:
                continue
        return address
    return None


class SitlTimeout(SkyloopError, TimeoutError):
    """A wait_* helper gave up."""


class SitlClient:
    """A pymavlink connection to one SITL with waiting helpers (wall-clock timeouts)."""

    def __init__(self, conn, server: SitlServer) -> None:
        self.mav = conn
        self.server = server

    # -- low level -----------------------------------------------------------------------
    def recv(self, types, timeout: float = 5.0, condition=None):
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            msg = self.mav.recv_match(type=types, blocking=True, timeout=min(0.5, end - time.monotonic()))
            if msg is not None and (condition is None or condition(msg)):
                return msg
        raise SitlTimeout(f"no {types} within {timeout} s")

    def wait_statustext(self, text: str, timeout: float = 30.0):
        """The next STATUSTEXT containing ``text`` (autotest's ``wait_statustext``)."""
        return self.recv("STATUSTEXT", timeout, lambda m: text in m.text)

    def wait_heartbeat(self, timeout: float = 30.0):
        hb = self.recv("HEARTBEAT", timeout, lambda m: m.get_srcComponent() == 1)
        self.mav.target_system = hb.get_srcSystem()
        self.mav.target_component = 1
        return hb

    def pump(self, seconds: float) -> None:
        """Keep reading (and dropping) messages for a while instead of sleeping: at a
        speed-up the telemetry would otherwise overflow the socket buffer and the next
        reply would be lost."""
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            self.mav.recv_match(blocking=True, timeout=max(0.0, min(0.1, end - time.monotonic())))

    def command(self, command: int, *params: float, timeout: float = 5.0, retries: int = 3):
        """COMMAND_LONG and its COMMAND_ACK; resent (confirmation 1, 2, ...) when no ACK comes
        within timeout/retries, as QGroundControl and MAVSDK do on a lossy link."""
        p = list(params) + [0.0] * (7 - len(params))
        attempts = max(1, retries)
        for confirmation in range(attempts):
            self.mav.mav.command_long_send(self.mav.target_system, self.mav.target_component, command,
                                           confirmation, *p)
            try:
                return self.recv("COMMAND_ACK", timeout / attempts, lambda m: m.command == command)
            except SitlTimeout:
                continue
        raise SitlTimeout(f"no COMMAND_ACK for command {command} within {timeout} s")

    def setup_signing(self, key: bytes, link_id: int = 0) -> None:
        """Install ``key`` on the vehicle (SETUP_SIGNING, initial timestamp = now) and sign
        everything this client sends from then on; unsigned replies are then refused here
        too (pymavlink with a key and no allow_unsigned_callback).  Call it once the
        connection speaks MAVLink 2 (after :meth:`wait_heartbeat`): pymavlink replaces its
        codec, and forgets the key, when it switches from MAVLink 1."""
        if not self.mav.mavlink20():
            raise SkyloopError("setup_signing: the connection still speaks MAVLink 1; wait_heartbeat() first")
        self.mav.mav.setup_signing_send(self.mav.target_system, self.mav.target_component, list(key),
                                        timestamp_at(time.time()))
        self.mav.setup_signing(bytes(key), sign_outgoing=True, link_id=link_id)

    def send_heartbeat(self) -> None:
        self.mav.mav.heartbeat_send(M.MAV_TYPE_GCS, M.MAV_AUTOPILOT_INVALID, 0, 0, 0)

    # -- actions ------------------------------------------------------------------------
    def set_mode(self, name: str, timeout: float = 30.0) -> None:
        """Change mode, retrying while it is temporarily refused (e.g. waiting for GPS)."""
        mapping = self.mav.mode_mapping()
        # the vehicle's own names (pymavlink's map for the type its HEARTBEAT gave: ArduPlane's
        # for a plane), as autotest's change_mode; ArduCopter's before any heartbeat
        number = int(mapping[name]) if mapping and name in mapping else int(Mode[name])
        end = time.monotonic() + timeout
        while True:
            ack = self.command(M.MAV_CMD_DO_SET_MODE, M.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, number)
            if ack.result == M.MAV_RESULT_ACCEPTED:
                break
            if ack.result not in (M.MAV_RESULT_TEMPORARILY_REJECTED, M.MAV_RESULT_FAILED) \
                    or time.monotonic() > end:
                raise SkyloopError(f"mode {name} refused (result {ack.result})")
            self.pump(0.5)
        self.recv("HEARTBEAT", timeout, lambda m: m.custom_mode == number and m.get_srcComponent() == 1)

    def arm(self, timeout: float = 30.0) -> None:
        """Arm, retrying while pre-arm checks are not yet passing (GPS lock, alignment)."""
        end = time.monotonic() + timeout
        while True:
            ack = self.command(M.MAV_CMD_COMPONENT_ARM_DISARM, 1)
            if ack.result == M.MAV_RESULT_ACCEPTED:
                break
            if time.monotonic() > end:
                raise SitlTimeout(f"arming refused for {timeout} s (result {ack.result})")
            self.pump(0.5)
        self.recv("HEARTBEAT", timeout, lambda m: m.base_mode & M.MAV_MODE_FLAG_SAFETY_ARMED)

    def takeoff(self, alt_m: float) -> None:
        ack = self.command(M.MAV_CMD_NAV_TAKEOFF, 0, 0, 0, 0, 0, 0, alt_m)
        if ack.result != M.MAV_RESULT_ACCEPTED:
            raise SkyloopError(f"takeoff refused (result {ack.result})")

    def wait_altitude(self, alt_m: float, tolerance: float = 0.5, timeout: float = 60.0):
        return self.recv("GLOBAL_POSITION_INT", timeout,
                         lambda m: abs(m.relative_alt / 1000.0 - alt_m) <= tolerance)

    def wait_disarmed(self, timeout: float = 120.0):
        return self.recv("HEARTBEAT", timeout,
                         lambda m: m.get_srcComponent() == 1 and not m.base_mode & M.MAV_MODE_FLAG_SAFETY_ARMED)

    def upload_mission(self, items_or_path, timeout: float = 20.0,
                       mission_type: int = M.MAV_MISSION_TYPE_MISSION) -> int:
        """Upload a mission file (QGC WPL or .plan: its mission) or a MissionItem list (seq 0 =
        home for a mission) as ``mission_type``; returns the MISSION_ACK type."""
        items = load_mission(items_or_path) if isinstance(items_or_path, (str, Path)) else items_or_path
        ts, tc = self.mav.target_system, self.mav.target_component
        self.mav.mav.mission_count_send(ts, tc, len(items), mission_type)
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            msg = self.recv(["MISSION_REQUEST_INT", "MISSION_REQUEST", "MISSION_ACK"], end - time.monotonic(),
                            lambda m: getattr(m, "mission_type", 0) == mission_type)
            if msg.get_type() == "MISSION_ACK":
                return msg.type
            it = items[msg.seq]
            if xy_is_latlon(it.command):
                x, y = int(round(it.x * 1e7)), int(round(it.y * 1e7))
            else:
                x, y = int(round(it.x)), int(round(it.y))
            self.mav.mav.mission_item_int_send(ts, tc, it.seq, it.frame, it.command, 0, it.autocontinue,
                                               it.param1, it.param2, it.param3, it.param4, x, y, it.z,
                                               mission_type)
        raise SitlTimeout("mission upload did not finish")

    def upload_plan(self, path, timeout: float = 20.0) -> dict[str, int]:
        """Upload a mission file's mission, and a .plan's fence and rally points when it has
        them, as QGroundControl does; returns the MISSION_ACK type of each list sent."""
        plan = load_plan(path)
        acks = {"mission": self.upload_mission(plan.mission, timeout)}
        if plan.fence:
            acks["fence"] = self.upload_mission(plan.fence, timeout, M.MAV_MISSION_TYPE_FENCE)
        if plan.rally:
            acks["rally"] = self.upload_mission(plan.rally, timeout, M.MAV_MISSION_TYPE_RALLY)
        return acks

    def download_mission(self, mission_type: int = M.MAV_MISSION_TYPE_MISSION,
                         timeout: float = 20.0) -> list[MissionItem]:
        """Download a list with MISSION_REQUEST_INT, as QGroundControl and MAVProxy do after
        an upload; acknowledges it at the end."""
        ts, tc = self.mav.target_system, self.mav.target_component
        self.mav.mav.mission_request_list_send(ts, tc, mission_type)
        count = self.recv("MISSION_COUNT", timeout, lambda m: m.mission_type == mission_type).count
        items = []
        for seq in range(count):
            self.mav.mav.mission_request_int_send(ts, tc, seq, mission_type)
            msg = self.recv("MISSION_ITEM_INT", timeout, lambda m: m.seq == seq and m.mission_type == mission_type)
            items.append(item_from_msg(msg))
        self.mav.mav.mission_ack_send(ts, tc, M.MAV_MISSION_ACCEPTED, mission_type)
        return items

    def reboot(self, timeout: float = 60.0) -> None:
        """Reboot the flight controller and wait until it is back, as autotest's
        ``reboot_sitl``: MAV_CMD_PREFLIGHT_REBOOT_SHUTDOWN answered ACCEPTED, then
        STAT_BOOTCNT one higher (the link is silent while it boots), then a HEARTBEAT."""
        before = self.get_param("STAT_BOOTCNT")
        ack = self.command(M.MAV_CMD_PREFLIGHT_REBOOT_SHUTDOWN, 1)
        if ack.result != M.MAV_RESULT_ACCEPTED:
            raise SkyloopError(f"reboot refused (result {ack.result})")
        end = time.monotonic() + timeout
        while True:
            try:
                if self.get_param("STAT_BOOTCNT", timeout=1.0) > before:
                    break
            except SitlTimeout:
                pass                            # still booting: nothing answers
            if time.monotonic() > end:
                raise SitlTimeout(f"the vehicle did not come back within {timeout} s of the reboot")
        self.wait_heartbeat(max(1.0, end - time.monotonic()))

    def get_param(self, name: str, timeout: float = 5.0) -> float:
        self.mav.mav.param_request_read_send(self.mav.target_system, self.mav.target_component,
                                             name.encode(), -1)
        return self.recv("PARAM_VALUE", timeout, lambda m: m.param_id == name).param_value

    def set_param(self, name: str, value: float, timeout: float = 5.0) -> float:
        self.mav.mav.param_set_send(self.mav.target_system, self.mav.target_component, name.encode(),
                                    float(value), M.MAV_PARAM_TYPE_REAL32)
        return self.recv("PARAM_VALUE", timeout, lambda m: m.param_id == name).param_value


class SitlThread:
    """A SITL server running in a daemon thread until stopped: with one UDP-out link to
    127.0.0.1:``gcs_port``, or (``gcs_port`` None) the links ``cfg`` configures."""

    def __init__(self, cfg: ServerConfig, gcs_port: int | None) -> None:
        links = None if gcs_port is None else [UdpOutLink("127.0.0.1", gcs_port)]
        self.server = SitlServer(cfg, links=links)
        self._stop = threading.Event()
        self.thread = threading.Thread(target=self._run, name="skyloop-sitl", daemon=True)
        self.error: BaseException | None = None

    def _run(self) -> None:
        srv = self.server
        try:
            wall0, sim0 = time.monotonic(), srv.sim.time_us
            while not self._stop.is_set():
                srv.step()
                if srv.cfg.speedup and srv._ticks % 4 == 0:
                    target = wall0 + (srv.sim.time_us - sim0) * 1e-6 / srv.cfg.speedup
                    while not self._stop.is_set() and time.monotonic() < target:
                        srv.service(poll_timeout_s=max(0.0, min(0.01, target - time.monotonic())))
        except BaseException as exc:          # noqa: BLE001 -- reported by stop()
            log.exception("SITL thread stopped")
            self.error = exc
        finally:
            srv.close()

    def start(self) -> "SitlThread":
        self.thread.start()
        return self

    def stop(self) -> None:
        self._stop.set()
        self.thread.join(timeout=10)
        if self.error is not None:
            raise self.error


def config_for_tests(vehicle: str = "quad-x", speedup: float = 10.0, seed: int = 0, **cfg) -> ServerConfig:
    """A ServerConfig for tests: by default no default ports, no UDP-in/TCP listeners and
    no parameter file (``cfg`` overrides any of these)."""
    fields = dict(default_outs=False, udp_in_port=-1, tcp_port=-1, persist_params=False)
    fields.update(cfg)
    return ServerConfig(vehicle=vehicle, speedup=speedup, seed=seed, **fields)


@contextlib.contextmanager
def sitl_server(gcs_port: int | None, vehicle: str = "quad-x", speedup: float = 10.0, seed: int = 0, **cfg):
    """Start a SITL whose one link sends to UDP 127.0.0.1:``gcs_port`` (and hears replies
    there), for clients that are not pymavlink (MAVProxy, MAVSDK, raw sockets); yield the
    running :class:`SitlThread`.  With ``gcs_port`` None it opens the links ``cfg`` asks
    for instead (``udp_in_port``, ``tcp_port``, ``outs``, ``bind``).  Stopping re-raises an
    error that ended the loop."""
    runner = SitlThread(config_for_tests(vehicle, speedup, seed, **cfg), gcs_port)
    runner.start()
    try:
        yield runner
    finally:
        runner.stop()


@contextlib.contextmanager
def sitl_instance(vehicle: str = "quad-x", speedup: float = 10.0, seed: int = 0, **cfg):
    """Start a SITL on free ports; yield a connected :class:`SitlClient`."""
    config = config_for_tests(vehicle, speedup, seed, **cfg)
    # bind the client first on a port the OS picks and keep it: picking a "free" port and
    # binding it later races with parallel tests (pymavlink sets SO_REUSEADDR)
    conn = mavutil.mavlink_connection("udpin:127.0.0.1:0", source_system=255, dialect="ardupilotmega")
    port = conn.port.getsockname()[1]
    with contextlib.suppress(OSError):        # room for telemetry at a speed-up (capped by the OS)
        conn.port.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 4 << 20)
    runner = SitlThread(config, port)
    runner.start()
    client = SitlClient(conn, runner.server)
    try:
        yield client
    finally:
        conn.close()
        runner.stop()


try:                                          # the pytest fixture, if pytest is there
    import pytest

    @pytest.fixture
    def sitl():
        with sitl_instance() as client:
            client.wait_heartbeat()
            yield client
except ImportError:                           # pragma: no cover
    pass


__all__ = ["SitlClient", "SitlThread", "SitlTimeout", "free_tcp_port", "free_udp_port", "lan_ipv4",
           "sitl_instance", "sitl_server", "config_for_tests"]
