"""The SITL server: one simulated vehicle, its MAVLink links and protocol services, and
the pacer that ties simulation time to the wall clock.

Every autopilot tick (400 Hz of simulation time) advances the physics; every
``SERVICE_TICKS`` ticks the links are polled, inbound messages dispatched to the
services, telemetry that is due is sent and the protocol timers run.  With a speed-up
X the loop sleeps so that simulation time runs X times the wall clock (and reports how
late it runs when it cannot keep up -- it never drifts); with ``speedup = 0`` (max) it
runs lockstep as fast as it can.  Nothing a client sends can stop the loop: every
handler is guarded, and what fails is logged and dropped.
"""
from __future__ import annotations

import errno
import logging
import time
from collections import deque
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from autopilot.io import EventKind, Severity
from sitl.mavlink.codec import mavlink as M
from sitl.mavlink.boot import BootBeacon
from sitl.mavlink.reboot import RebootSequence
from sitl.mavlink.commands import CommandService
from sitl.mavlink.devices import camera_feedback, camera_trigger
from sitl.mavlink.ftp import FtpService
from sitl.mavlink.inputs import RC_OVERRIDE_TIMEOUT_S, InputService
from sitl.mavlink.links import (LOOPBACK, Link, LinkSet, Peer, TcpServerLink, UdpInLink, UdpOutLink,
                                bind_address, is_loopback)
from sitl.mavlink.messages import home_position
from sitl.mavlink.plane import PLANE_BUILDER_BY_ID
from sitl.mavlink.mission import MissionService
from sitl.mavlink.params import ParamService, ParamStore
from sitl.mavlink.signing_key import KeyFile
from sitl.mavlink.signing_service import SigningService
from sitl.mavlink.state import VehicleLink
from sitl.mavlink.streams import Streams
from sitl.sim_params import LINK_PARAMS, SIM_PARAMS, apply_sim_param
from sitl.simulation import SimConfig, Simulation, flyable_spec, vehicle_table
from skyloop.errors import LinkError
from vehicles import DEFAULT_HOME, GeoPoint, WindSpec

log = logging.getLogger(__name__)
SERVICE_TICKS = 4                       # links and telemetry at 100 Hz of simulation time
CATCH_UP_MIN_S = 0.25                   # a warm-up longer than this is caught up
GCS_PORT, API_PORT, TCP_PORT, UDP_IN_PORT = 14550, 14540, 5760, 14555
PORT_STEP = 10                          # per instance (ArduPilot's -I convention)
SEVERITY = {Severity.EMERGENCY: M.MAV_SEVERITY_EMERGENCY, Severity.ALERT: M.MAV_SEVERITY_ALERT,
            Severity.CRITICAL: M.MAV_SEVERITY_CRITICAL, Severity.ERROR: M.MAV_SEVERITY_ERROR,
            Severity.WARNING: M.MAV_SEVERITY_WARNING, Severity.NOTICE: M.MAV_SEVERITY_NOTICE,
            Severity.INFO: M.MAV_SEVERITY_INFO, Severity.DEBUG: M.MAV_SEVERITY_DEBUG}
CAPABILITIES = (M.MAV_PROTOCOL_CAPABILITY_MISSION_FLOAT | M.MAV_PROTOCOL_CAPABILITY_PARAM_FLOAT
                | M.MAV_PROTOCOL_CAPABILITY_MISSION_INT | M.MAV_PROTOCOL_CAPABILITY_COMMAND_INT
                | M.MAV_PROTOCOL_CAPABILITY_SET_POSITION_TARGET_LOCAL_NED
                | M.MAV_PROTOCOL_CAPABILITY_SET_POSITION_TARGET_GLOBAL_INT
                | M.MAV_PROTOCOL_CAPABILITY_SET_ATTITUDE_TARGET | M.MAV_PROTOCOL_CAPABILITY_MAVLINK2
                | M.MAV_PROTOCOL_CAPABILITY_MISSION_FENCE | M.MAV_PROTOCOL_CAPABILITY_MISSION_RALLY)
# events that are no STATUSTEXT: parameter changes (PARAM_VALUE says them), the takeoff
# (the mode says 'Takeoff to N m' / the mission 'Mission: 1 ...', as ArduCopter says it once)
SILENT_EVENTS = (EventKind.PARAM, EventKind.TAKEOFF)
FW_VERSION = (4 << 24) | (5 << 16) | (7 << 8) | 255     # reported like ArduCopter 4.5.7 (official)


@dataclass
class ServerConfig:
    vehicle: str = "quad-x"
    seed: int = 0
    home: GeoPoint = DEFAULT_HOME
    wind: WindSpec = field(default_factory=WindSpec)
    speedup: float = 1.0                  # 0: as fast as possible (lockstep)
    duration_s: float | None = None
    instance: int = 0
    outs: list[str] = field(default_factory=list)
    default_outs: bool = True
    udp_in_port: int | None = None        # None: UDP_IN_PORT + 10 N; -1: none
    tcp_port: int | None = None           # None: TCP_PORT + 10 N; -1: none
    bind: str = LOOPBACK                  # address of the listening ports ("0.0.0.0": every interface)
    param_file: Path | None = None        # None: ./skyloop-I<N>.parm
    persist_params: bool = True           # False: neither read nor write the parameter file
    wipe: bool = False                    # forget the saved parameters and signing key
    params: dict[str, float] = field(default_factory=dict)
    signing_key: bytes | None = field(default=None, repr=False)   # MAVLink 2 signing key to use
    signing_trust_local_tcp: bool = False  # unsigned OK from TCP clients on 127.0.0.1 (ArduPilot's USB)

    def port(self, base: int) -> int:
        return base + PORT_STEP * self.instance

    def param_path(self) -> Path | None:
        """The parameter file (None: nothing persisted); the signing key file is beside it."""
        if not self.persist_params:
            return None
        return self.param_file or Path.cwd() / f"skyloop-I{self.instance}.parm"

    def listens_beyond_loopback(self) -> bool:
        """Whether a UDP-in or TCP port is open to other machines (``bind`` not loopback)."""
        listening = (self.udp_in_port is None or self.udp_in_port > 0) or \
            (self.tcp_port is None or self.tcp_port > 0)
        return listening and not is_loopback(bind_address(self.bind))


def parse_out(text: str) -> tuple[str, int]:
    """'udp:HOST:PORT' -> (host, port)."""
    parts = text.split(":")
    if len(parts) != 3 or parts[0] != "udp":
        raise ValueError(f"--out: expected udp:HOST:PORT, got {text!r}")
    try:
        port = int(parts[2])
    except ValueError:
        raise ValueError(f"--out: port must be a number, got {text!r}") from None
    if not 0 < port < 65536:
        raise ValueError(f"--out: port out of range in {text!r}")
    return parts[1], port


def port_message(what: str, exc: OSError, instance: int) -> str:
    """Why a port could not be opened, and what to do about it."""
    if exc.errno == errno.EADDRINUSE:
        return (f"{what} is already in use (another `skyloop run`, or ArduPilot SITL?); start this "
                f"vehicle as instance {instance + 1} with `-I {instance + 1}` (every port + 10), or "
                f"choose the port")
    return f"{what}: {exc.strerror or exc}"


class SitlServer:
    """Simulation + links + services.  Use :meth:`run` or drive :meth:`step` yourself."""

    def __init__(self, cfg: ServerConfig, links: list | None = None,
                 sim_config: SimConfig | None = None, boot_beacon: bool = False,
                 powered_on_at: float | None = None) -> None:
        """``links``: None opens the configured sockets; ``sim_config`` overrides the
        simulation configuration built from ``cfg`` (re-simulation of a recording);
        ``boot_beacon``: send BOOT heartbeats from the moment the sockets are open until
        :meth:`warm_up` is done (building the vehicle and loading or compiling its kernels
        takes seconds, longer on a fresh install); ``powered_on_at``: the time.monotonic()
        at which the vehicle counts as switched on (the process's launch for `skyloop
        run`; default: now if there is a boot beacon, else the warm-up's start) -- a paced
        run's boot clock counts from it (:meth:`_catch_up_boot_clock`)."""
        self.cfg = cfg
        self.recorder = None
        self.stats = {"rx": 0, "tx": 0, "dropped": 0, "handler_errors": 0, "signing_rejected": 0}
        # what a user can get wrong -- the vehicle, a --param -- is refused before any
        # socket is opened (so the error never depends on the ports being free)
        spec = flyable_spec(sim_config.vehicle if sim_config is not None else cfg.vehicle)
        bind = bind_address(cfg.bind)
        table_extra = LINK_PARAMS + SIM_PARAMS
        params = vehicle_table(cfg.vehicle, extra=table_extra)
        params.set("SYSID_THISMAV", cfg.instance + 1)
        for name, value in cfg.params.items():
            params.set(name, value)
        path = cfg.param_path()
        keyfile = KeyFile(path.with_suffix(".signing")) if path is not None else None
        if cfg.wipe and path is not None:
            path.unlink(missing_ok=True)
            keyfile.delete()
        # a damaged key file stops the start here, before any socket is open
        self.signing = SigningService(keyfile, cfg.signing_key, cfg.signing_trust_local_tcp)
        self.store = ParamStore(params, path, spec.name)
        for problem in self.store.load():
            log.warning(problem)
        for name, value in cfg.params.items():
            params.set(name, value)
        self.links = LinkSet(links if links is not None else self._open_links(bind))
        self.signing.wire(self.links)           # the boot beacon's heartbeats are signed too
        self._beacon = self._boot_beacon().start() if boot_beacon else None
        self._booted_at = powered_on_at if powered_on_at is not None else \
            (time.monotonic() if boot_beacon else None)     # power-on: the boot clock starts
        self.on_ready = None                    # on_ready(): once, at the first position estimate
        try:
            if sim_config is None:
                sim_config = SimConfig(vehicle=cfg.vehicle, seed=cfg.seed, home=cfg.home, wind=cfg.wind)
            self.sim = Simulation(sim_config, table=params)
        except BaseException:
            self.close()
            raise
        self.link = VehicleLink(self.sim, sysid=cfg.instance + 1, speedup=cfg.speedup)
        self.signing.attach(self.link, self.text, self._signing_event)
        params.on_change(self._param_changed)
        for d in SIM_PARAMS:
            if params[d.name] != d.default:
                apply_sim_param(self.sim, d.name, params[d.name])
        for lk in self.links.links:
            lk.tap = self._tap_out
        self.streams = Streams(self.link, PLANE_BUILDER_BY_ID if self.sim.is_plane else None)
        self.params = ParamService(self.link, self.store, self.text, self.broadcast)
        self.missions = MissionService(self.link, self.text, self.broadcast)
        self.boot = RebootSequence(self)
        self.commands = CommandService(self.link, self.streams, self.text, self.send_autopilot_version,
                                       self.boot.request)
        self.inputs = InputService(self.link, self.text)
        self.services = (self.inputs, self.commands, self.params, self.missions,
                         FtpService(self.link), self.signing)
        self.boot.count_boot()
        self._events: list = []
        self.sim.autopilot.on_event(self._events.append)
        self._ticks = 0
        self.lateness_s: deque[float] = deque(maxlen=200_000)   # per service tick, s

    # -- setup -----------------------------------------------------------------------------
    def _open_links(self, bind: str) -> list:
        cfg = self.cfg
        links = []
        if cfg.default_outs:
            links += [UdpOutLink("127.0.0.1", cfg.port(GCS_PORT)), UdpOutLink("127.0.0.1", cfg.port(API_PORT))]
        for text in cfg.outs:
            host, port = parse_out(text)
            links.append(UdpOutLink(host, port))
        udp_in = cfg.port(UDP_IN_PORT) if cfg.udp_in_port is None else cfg.udp_in_port
        tcp = cfg.port(TCP_PORT) if cfg.tcp_port is None else cfg.tcp_port
        for make, port, what in ((UdpInLink, udp_in, "UDP port {} (--udp-in)"),
                                 (TcpServerLink, tcp, "TCP port {} (--tcp)")):
            if port and port > 0:
                try:
                    links.append(make(port, bind))
                except OSError as exc:
                    for lk in links:
                        lk.close()
                    raise LinkError(port_message(what.format(port), exc, cfg.instance)) from None
        return links

    def _param_changed(self, name: str, value: float) -> None:
        if name.startswith("SIM_"):
            apply_sim_param(self.sim, name, value)

    # -- output ---------------------------------------------------------------------------------
    def _signing_event(self, text: str, data: dict) -> None:
        if self.recorder is not None:
            self.recorder.event(self.sim.time_us, "signing", text, Severity.NOTICE, data)

    def _tap_out(self, peer: Peer, data: bytes) -> None:
        self.stats["tx"] += 1
        if self.recorder is not None:
            self.recorder.mavlink(self.sim.time_us, "out", peer.name, data)

    def broadcast(self, data: bytes) -> None:
        self.links.broadcast(data)

    def text(self, peer: Peer | None, severity: int, message: str) -> None:
        for data in self.link.encoder.statustexts(severity, message):
            if peer is None:
                self.broadcast(data)
            else:
                peer.send(data)

    def heartbeat(self) -> bytes:
        """This vehicle's HEARTBEAT now (a copter's or a plane's, as its streams build it)."""
        return self.streams.build(M.MAVLINK_MSG_ID_HEARTBEAT)

    def send_autopilot_version(self, peer: Peer) -> None:
        uid = 0x5359_4C4F_4F50_0000 + self.cfg.instance
        peer.send(self.link.encoder.autopilot_version(
            CAPABILITIES, FW_VERSION, 0, 0, 0, b"skyloop\0", b"\0" * 8, b"\0" * 8, 0x1209, 0x5741, uid,
            [0] * 18))

    # -- loop ----------------------------------------------------------------------------------------
    def step(self) -> None:
        """One autopilot period of simulation; links and telemetry every SERVICE_TICKS."""
        self.sim.tick()
        self._ticks += 1
        if self._ticks % SERVICE_TICKS == 0:
            self.service()

    def service(self, poll_timeout_s: float = 0.0) -> None:
        if self.boot.step(poll_timeout_s):          # rebooting: the link is silent
            return
        ap = self.sim.autopilot
        if ap.home is None and ap.position_ok:   # ArduCopter update_home_from_EKF: home at first fix
            ap.set_home_here()                  # before this poll's commands: "ready" precedes the
            if self.on_ready is not None:       # first GUIDED they can see accepted
                self.on_ready()
        for peer, data in self.links.poll(poll_timeout_s):
            self.receive(peer, data)
        self._gcs_presence()
        self._rc_override_timeout()
        self._flush_events()
        self._guard(self._telemetry)
        self._guard(self.params.service)
        self._guard(self.missions.service)
        self._guard(self.signing.service)

    def _telemetry(self) -> None:
        for peer, data in self.streams.due(self.links.peers(), self.sim.time_us):
            peer.send(data)

    def receive(self, peer: Peer, data: bytes) -> None:
        """Bytes from a peer: parse (garbage dropped); each message that passes signing
        (when a key is set) is recorded -- the frame as it came, a SETUP_SIGNING without
        its key -- and dispatched.  The recording thus holds exactly what the services
        saw, which is what re-simulation feeds them again (it has no key to verify with).
        While the flight controller reboots nobody reads the link: the bytes are dropped."""
        if self.boot.booting:
            self.stats["dropped"] += 1
            return
        signing = self.signing
        for msg in peer.parser.feed(data):
            self.stats["rx"] += 1
            sysid, compid = msg.get_srcSystem(), msg.get_srcComponent()
            if sysid == self.link.sysid and compid == self.link.compid:
                continue                        # our own packets echoed back
            if signing.active and not signing.admit(peer, msg):
                self.stats["signing_rejected"] += 1
                continue
            peer.sysid, peer.compid = sysid, compid
            if self.recorder is not None:
                self.recorder.mavlink(self.sim.time_us, "in", peer.name, msg.get_msgbuf())
            self._guard(self._dispatch, peer, msg)

    def _dispatch(self, peer: Peer, msg) -> None:
        for service in self.services:
            if service.handle(peer, msg):
                return
        if msg.get_type() == "REQUEST_DATA_STREAM":
            if msg.target_system in (0, self.link.sysid):
                self.streams.request_data_stream(peer, msg.req_stream_id, msg.req_message_rate,
                                                 msg.start_stop, self.sim.time_us)

    def _guard(self, fn, *args) -> None:
        try:
            fn(*args)
        except Exception:                        # noqa: BLE001 -- the loop must survive any input
            self.stats["handler_errors"] += 1
            log.warning("MAVLink handler failed (input dropped)", exc_info=True)

    def _gcs_presence(self) -> None:
        """The GCS's silence, on the clock it is paced on, to the autopilot (presence.py)."""
        self.inputs.presence.update(SERVICE_TICKS * self.sim.ap_period_us * 1e-6)

    def _rc_override_timeout(self) -> None:
        inp = self.inputs
        if inp.override_time > -1e8 and self.sim.time_s - inp.override_time > RC_OVERRIDE_TIMEOUT_S:
            self.sim.rc_released()
            inp.override_time = -1e9

    def _flush_events(self) -> None:
        events, self._events[:] = list(self._events), []
        beat = False
        for ev in events:
            if ev.kind in (EventKind.ARMED, EventKind.DISARMED, EventKind.MODE):
                beat = True
            if ev.kind == EventKind.ITEM_REACHED:
                self.broadcast(self.link.encoder.mission_item_reached(int(ev.data["seq"])))
            if ev.kind == EventKind.CAMERA:
                self.broadcast(camera_feedback(self.link, ev.data))
                self.broadcast(camera_trigger(self.link, ev.data))
            if ev.kind == EventKind.HOME:
                data = home_position(self.link)
                if data:
                    self.broadcast(data)
            if ev.text and ev.severity <= Severity.INFO and ev.kind not in SILENT_EVENTS:
                self.text(None, SEVERITY[ev.severity], ev.text)
        if beat:
            self.broadcast(self.heartbeat())

    def _boot_beacon(self) -> BootBeacon:
        from sitl.mavlink.state import MAV_TYPE_BY_NAME
        from vehicles import load_vehicle
        mav_type = MAV_TYPE_BY_NAME.get(load_vehicle(self.cfg.vehicle).mav_type, M.MAV_TYPE_GENERIC)
        return BootBeacon(self.links, self.cfg.instance + 1, mav_type, self.store)

    def warm_up(self) -> None:
        """Run the first ticks -- they compile or load the numba kernels (on a first run
        the two biggest in parallel, see :mod:`sitl.warmup`) -- with the boot beacon
        answering meanwhile (a ground station sees the vehicle at once); then stop it
        and hand the parameter lists it was still sending to the loop's service."""
        from sitl.warmup import warm_up
        if self._booted_at is None:
            self._booted_at = time.monotonic()
        beacon = self._beacon or self._boot_beacon()
        beacon.start()
        try:
            warm_up(self.sim, ticks=2 * SERVICE_TICKS * 2)
            self._catch_up_boot_clock()
        finally:
            beacon.stop()
            self._beacon = None
        if beacon.params is not None:
            self.params.pending.update(beacon.params.pending)

    def _catch_up_boot_clock(self) -> None:
        """Paced runs only: after the warm-up (seconds on a first run's compiling), run the
        simulation ahead in lockstep -- the vehicle on the ground, the navigation filter
        aligning, the beacon still answering -- until its clock shows the wall time since
        power-on (``powered_on_at``; times ``--speedup``), as an autopilot's boot clock
        counts.  The alignment's ~30 s then overlap the compiling instead of following
        it.  The simulation's events and the recording are kept; telemetry starts after."""
        speedup = self.cfg.speedup
        if not speedup or not self.sim.autopilot.landed:
            return
        target_us = int((time.monotonic() - self._booted_at) * speedup * 1e6)
        if target_us - self.sim.time_us < CATCH_UP_MIN_S * 1e6:
            return
        log.info("boot clock: %.1f s of simulation in lockstep to catch up with the warm-up",
                 (target_us - self.sim.time_us) * 1e-6)
        while self.sim.time_us < target_us:
            self.sim.tick()
            self._ticks += 1

    def run(self) -> None:
        """Run until the duration (simulation time) or a KeyboardInterrupt."""
        cfg = self.cfg
        end_us = None if cfg.duration_s is None else self.sim.time_us + int(cfg.duration_s * 1e6)
        self.warm_up()
        wall0, sim0 = time.monotonic(), self.sim.time_us
        late_warned = wall0
        try:
            while end_us is None or self.sim.time_us < end_us:
                self.sim.tick()
                self._ticks += 1
                if self._ticks % SERVICE_TICKS:
                    continue
                if not cfg.speedup:
                    self.service()
                    continue
                # the simulation is ahead of the wall clock: wait for this batch's deadline
                # in select() (inbound packets are served meanwhile), then note how late
                # the batch really runs -- wake-up jitter, or falling behind
                target = wall0 + (self.sim.time_us - sim0) * 1e-6 / cfg.speedup
                self.service(poll_timeout_s=max(0.0, target - time.monotonic()))
                while time.monotonic() < target:
                    self.service(poll_timeout_s=max(0.0, target - time.monotonic()))
                now = time.monotonic()
                late = now - target
                self.lateness_s.append(late)
                if late > 0.25 and now - late_warned > 10.0:
                    log.warning("running %.0f ms behind real time", late * 1000)
                    late_warned = now
        finally:
            self.close()

    def close(self) -> None:
        if self._beacon is not None:
            self._beacon.stop()
        self.signing.close()
        self.links.close()

    def run_metadata(self) -> dict[str, str]:
        """What re-simulating this run needs besides the recorder's own metadata."""
        cfg = self.cfg
        return {"speedup": repr(float(cfg.speedup)), "instance": str(cfg.instance),
                "sysid": str(self.link.sysid), "service_ticks": str(SERVICE_TICKS),
                "signing": "on" if self.signing.active else "off"}


class _SilentLink(Link):
    """A link without sockets whose replies go nowhere (re-simulation)."""

    name = "resim"

    def sockets(self):
        return []

    def peers(self):
        return []

    def send_to(self, peer, data):
        pass


def resimulate(recording: dict, inbound: list[tuple[int, str, bytes]], sinks: list | None = None):
    """Re-run a ``skyloop run`` recording: the same vehicle, configuration, parameters at
    start and seed, the recorded inbound MAVLink fed to the services at the simulation
    times it was received, the loop ticking exactly as :meth:`SitlServer.run` does (the
    warm-up ticks, then services every ``SERVICE_TICKS``).  Returns the ``/truth`` rows
    of the new run (numpy structured arrays, one per recorder batch).

    ``recording``: ``tools.logs.resim.recording_config`` of the file (keys ``sim_config``,
    ``parameters``, ``metadata``).  Exact for lockstep and real-time runs alike, with one
    exception: a GCS paced on the wall clock has its silence counted in wall time
    (:mod:`sitl.mavlink.presence`), which a recording does not hold.  The re-run takes the
    wall clock as simulation time over the speed-up (exact while the run kept pace); at
    max it keeps the GCS present up to its last recorded heartbeat and counts the silence
    after it in simulation time.  That matters only to a GCS failsafe (FS_GCS_ENABLE).
    """
    from sitl.recording import Recorder
    from sitl.recording.config import config_from_dict
    from sitl.recording.sinks import TruthSink

    meta = recording.get("metadata", {})
    run = meta.get("run", {})
    sim_config = config_from_dict(recording["sim_config"])
    params = dict(recording.get("parameters", {}))
    cfg = ServerConfig(vehicle=sim_config.vehicle, seed=sim_config.seed, home=sim_config.home,
                       wind=sim_config.wind, speedup=float(run.get("speedup", "0")),
                       instance=int(run.get("instance", "0")), persist_params=False, params=params)
    server = SitlServer(cfg, links=[], sim_config=sim_config)
    truth = TruthSink()
    peers: dict[str, Peer] = {}
    silent = _SilentLink()
    result = meta.get("result", {})
    try:
        end_us = int(float(result["sim_time_us"]))
    except (KeyError, ValueError):
        end_us = (inbound[-1][0] if inbound else 0) + 5_000_000
    gcs_span = _gcs_heartbeat_span_us(inbound, int(params.get("SYSID_MYGCS", 255)))
    server.link.wall = _resim_wall_clock(server.sim, cfg.speedup, gcs_span)
    with Recorder(list(sinks or []) + [truth], kind="run") as rec:
        rec.attach(server.sim)
        sim = server.sim
        server.warm_up()
        i = 0
        while sim.time_us < end_us:
            sim.tick()
            server._ticks += 1
            if server._ticks % SERVICE_TICKS:
                continue
            while i < len(inbound) and inbound[i][0] <= sim.time_us:
                _, name, data = inbound[i]
                peer = peers.get(name)
                if peer is None:
                    peer = peers[name] = Peer(name, silent)
                server.receive(peer, data)
                i += 1
            server.service()
    return truth.parts


def _resim_wall_clock(sim: Simulation, speedup: float, gcs_span: tuple[int, int] | None):
    """The wall clock a re-simulation stands in for the run's (see :func:`resimulate`)."""
    if speedup > 0.0:
        return lambda: sim.time_us * 1e-6 / speedup
    last_us = gcs_span[1] if gcs_span is not None else -1
    return lambda: 0.0 if sim.time_us <= last_us else float("inf")


def _gcs_heartbeat_span_us(inbound, gcs_sysid: int) -> tuple[int, int] | None:
    """Sim times of the first and last HEARTBEAT from the GCS system id in ``inbound``."""
    from sitl.mavlink.codec import Parser
    first = last = None
    parsers: dict[str, Parser] = {}
    for t_us, name, data in inbound:
        parser = parsers.setdefault(name, Parser())
        for msg in parser.feed(data):
            if msg.get_type() == "HEARTBEAT" and msg.get_srcSystem() == gcs_sysid:
                first = t_us if first is None else first
                last = t_us
    return None if first is None else (first, last)


def lateness_percentiles(samples: list[float]) -> dict[str, float]:
    if not samples:
        return {"p50_ms": 0.0, "p99_ms": 0.0}
    a = np.array(samples) * 1000.0
    return {"p50_ms": float(np.percentile(a, 50)), "p99_ms": float(np.percentile(a, 99))}
