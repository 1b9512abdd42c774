"""Mission protocol for MISSION, FENCE and RALLY lists (ArduPilot's MissionItemProtocol).

Upload: MISSION_COUNT -> the vehicle requests each item (MISSION_REQUEST_INT, or the legacy
MISSION_REQUEST if that is what the client used) -> MISSION_ITEM_INT / MISSION_ITEM ->
MISSION_ACK.  Each item is checked as it arrives (the MISSION_ACK error names the field);
an out-of-sequence item, an invalid item or a client that stops answering ends the
upload and the stored list is left as it was.  A request is repeated after ``RETRY_S``
without the item and the upload is abandoned ``TIMEOUT_S`` after the last item arrived;
both count in simulation time *and* in wall-clock time (whichever is later), so a
real-time client is not timed out by a fast simulation.  As in ArduPilot, each list type
has its own upload: while one runs, another system's MISSION_COUNT, items, partial write,
clear or download of that type is DENIED, and the uploader may restart with a new count.
Download: MISSION_REQUEST_LIST -> MISSION_COUNT -> item requests -> items.  Sequence 0 of
a mission is home.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, replace

from autopilot.location import Location
from autopilot.mission import (COMMANDS, FENCE_CIRCLE_INCLUSION, FENCE_POLYGON_INCLUSION, MissionItem,
                               MissionItemError, item_problem, validate, xy_is_latlon, zero_unset_params)
from autopilot.copter.failsafe import FenceRegion
from sitl.mavlink.codec import mavlink as M
from sitl.mavlink.messages import mission_current
from sitl.mavlink.state import deg_e7

RETRY_S = 1.0
TIMEOUT_S = 8.0
MAX_ITEMS = 700
TYPES = {M.MAV_MISSION_TYPE_MISSION: "mission", M.MAV_MISSION_TYPE_FENCE: "fence",
         M.MAV_MISSION_TYPE_RALLY: "rally"}
FIELD_RESULT = {"command": M.MAV_MISSION_UNSUPPORTED, "frame": M.MAV_MISSION_UNSUPPORTED_FRAME,
                "sequence": M.MAV_MISSION_INVALID_SEQUENCE, "x": M.MAV_MISSION_INVALID_PARAM5_X,
                "y": M.MAV_MISSION_INVALID_PARAM6_Y, "z": M.MAV_MISSION_INVALID_PARAM7,
                "param1": M.MAV_MISSION_INVALID_PARAM1, "param2": M.MAV_MISSION_INVALID_PARAM2,
                "param3": M.MAV_MISSION_INVALID_PARAM3, "param4": M.MAV_MISSION_INVALID_PARAM4,
                "value": M.MAV_MISSION_INVALID}


PARAM_RESULTS = (M.MAV_MISSION_INVALID_PARAM1, M.MAV_MISSION_INVALID_PARAM2,
                 M.MAV_MISSION_INVALID_PARAM3, M.MAV_MISSION_INVALID_PARAM4)


@dataclass
class Upload:
    peer: object
    sysid: int                 # who started it: only their items are taken
    compid: int
    mission_type: int
    count: int
    start: int                 # first sequence being written (partial writes)
    items: list
    next_seq: int
    use_int: bool
    request_sim_us: int        # when the pending request went out (retries)
    request_wall: float
    item_sim_us: int           # when the last item (or the count) arrived (timeout)
    item_wall: float


def item_from_msg(msg) -> MissionItem:
    """MISSION_ITEM_INT (x/y in degE7, or as they are for the commands whose x/y are not
    coordinates) or MISSION_ITEM (degrees) -> MissionItem; the NaN "unchanged" params a
    command allows (a waypoint's yaw) read back as 0, as ArduCopter does not store them."""
    if msg.get_type() == "MISSION_ITEM_INT" and xy_is_latlon(msg.command):
        x, y = msg.x / 1e7, msg.y / 1e7
    else:
        x, y = float(msg.x), float(msg.y)
    return zero_unset_params(MissionItem(
        seq=msg.seq, command=msg.command, frame=msg.frame, param1=float(msg.param1),
        param2=float(msg.param2), param3=float(msg.param3), param4=float(msg.param4),
        x=x, y=y, z=float(msg.z), current=msg.current, autocontinue=msg.autocontinue))


def non_finite_result(item: MissionItem) -> int | None:
    """The MISSION_ACK error for a NaN/inf field (after the allowed NaNs are replaced)."""
    spec = COMMANDS.get(item.command)
    allowed = spec.nan_params if spec is not None else ()
    for i, (value, result) in enumerate(zip((item.param1, item.param2, item.param3, item.param4),
                                            PARAM_RESULTS), 1):
        if math.isinf(value) or (math.isnan(value) and i not in allowed):
            return result
    for value, result in ((item.x, M.MAV_MISSION_INVALID_PARAM5_X), (item.y, M.MAV_MISSION_INVALID_PARAM6_Y),
                          (item.z, M.MAV_MISSION_INVALID_PARAM7)):
        if not math.isfinite(value):
            return result
    return None


def fence_regions(items: list[MissionItem], home: Location | None) -> list[FenceRegion]:
    """Inclusion polygons and circles from fence items, as NE metres from home."""
    if home is None:
        return []
    regions, i = [], 0
    while i < len(items):
        it = items[i]
        if it.command == FENCE_POLYGON_INCLUSION:
            n = max(3, int(it.param1))
            pts = tuple(home.offset_ned(Location(v.x, v.y, home.alt_m))[0:2] for v in items[i:i + n])
            regions.append(FenceRegion(polygon=pts))
            i += n
            continue
        if it.command == FENCE_CIRCLE_INCLUSION:
            c = home.offset_ned(Location(it.x, it.y, home.alt_m))[0:2]
            regions.append(FenceRegion(center_ne=c, radius_m=it.param1))
        i += 1
    return regions


class MissionService:
    def __init__(self, link, text, broadcast) -> None:
        self.link = link
        self.text = text
        self.broadcast = broadcast
        self.fence: list[MissionItem] = []
        self.rally: list[MissionItem] = []
        self.uploads: dict[int, Upload] = {}        # mission type -> the upload in progress
        self.download_type: dict[object, int] = {}

    # -- stored lists ---------------------------------------------------------------
    def stored(self, mission_type: int) -> list[MissionItem]:
        if mission_type == M.MAV_MISSION_TYPE_MISSION:
            items = list(self.link.ap.mission.items)
            home = self.link.ap.home
            if home is not None:
                h = MissionItem(0, 16, 0, x=home.lat_deg, y=home.lon_deg, z=home.alt_m)
                items = [h] + items[1:] if items else [h]
            return items
        return self.fence if mission_type == M.MAV_MISSION_TYPE_FENCE else self.rally

    def _store(self, mission_type: int, items: list[MissionItem]) -> None:
        ap = self.link.ap
        if mission_type == M.MAV_MISSION_TYPE_MISSION:
            ap.mission.replace(items)
            ap.runner.reset()
        elif mission_type == M.MAV_MISSION_TYPE_FENCE:
            validate(items, "fence")
            self.fence = items
            ap.failsafe.regions = fence_regions(items, ap.home)
        else:
            validate(items, "rally")
            self.rally = items

    # -- messages ---------------------------------------------------------------------
    def ack(self, peer, result: int, mission_type: int, sysid: int | None = None,
            compid: int | None = None) -> None:
        ts = peer.sysid if sysid is None else sysid
        tc = peer.compid if compid is None else compid
        peer.send(self.link.encoder.mission_ack(ts, tc, result, mission_type))

    def request(self, up: Upload) -> None:
        enc = self.link.encoder
        if up.use_int:
            up.peer.send(enc.mission_request_int(up.sysid, up.compid, up.next_seq, up.mission_type))
        else:
            up.peer.send(enc.mission_request(up.sysid, up.compid, up.next_seq, up.mission_type))
        up.request_sim_us = self.link.time_us
        up.request_wall = self.link.wall()

    def _busy(self, peer, mission_type: int, others_only: bool = True) -> bool:
        """Whether an upload of this type blocks the request (then DENIED is sent).  The
        uploader itself may restart (``others_only``)."""
        up = self.uploads.get(mission_type)
        if up is None:
            return False
        if others_only and (peer.sysid, peer.compid) == (up.sysid, up.compid):
            return False
        self.ack(peer, M.MAV_MISSION_DENIED, mission_type)
        return True

    def _begin(self, peer, mission_type: int, count: int, start: int) -> None:
        now, wall = self.link.time_us, self.link.wall()
        up = Upload(peer, peer.sysid, peer.compid, mission_type, count, start, [], start, True,
                    now, wall, now, wall)
        self.uploads[mission_type] = up
        self.request(up)

    def item_msg(self, peer, item: MissionItem, mission_type: int, as_int: bool) -> bytes:
        enc = self.link.encoder
        sysid, compid = peer.sysid, peer.compid
        current = 1 if (mission_type == M.MAV_MISSION_TYPE_MISSION
                        and item.seq == self.link.ap.runner.nav_seq) else 0
        if as_int:
            if xy_is_latlon(item.command):
                x, y = deg_e7(item.x), deg_e7(item.y)
            else:
                x, y = int(round(item.x)), int(round(item.y))
            return enc.mission_item_int(sysid, compid, item.seq, item.frame, item.command, current,
                                        item.autocontinue, item.param1, item.param2, item.param3,
                                        item.param4, x, y, item.z, mission_type)
        return enc.mission_item(sysid, compid, item.seq, item.frame, item.command, current,
                                item.autocontinue, item.param1, item.param2, item.param3,
                                item.param4, item.x, item.y, item.z, mission_type)

    def handle(self, peer, msg) -> bool:
        kind = msg.get_type()
        handler = {"MISSION_COUNT": self._count, "MISSION_ITEM_INT": self._item,
                   "MISSION_ITEM": self._item, "MISSION_REQUEST_LIST": self._request_list,
                   "MISSION_REQUEST_INT": self._request_item, "MISSION_REQUEST": self._request_item,
                   "MISSION_CLEAR_ALL": self._clear, "MISSION_SET_CURRENT": self._set_current,
                   "MISSION_WRITE_PARTIAL_LIST": self._partial, "MISSION_ACK": self._client_ack}.get(kind)
        if handler is None:
            return False
        if self.link.for_us(msg):
            handler(peer, msg)
        return True

    def _type(self, msg) -> int | None:
        mt = getattr(msg, "mission_type", 0)
        return mt if mt in TYPES else None

    def _supported_type(self, peer, msg) -> int | None:
        """The message's mission type, or None after answering MAV_MISSION_UNSUPPORTED."""
        mt = self._type(msg)
        if mt is None:
            self.ack(peer, M.MAV_MISSION_UNSUPPORTED, getattr(msg, "mission_type", 0))
        return mt

    def _count(self, peer, msg) -> None:
        mt = self._supported_type(peer, msg)
        if mt is None:
            return
        if self._busy(peer, mt):
            return
        self.uploads.pop(mt, None)                  # the uploader restarting
        if msg.count > MAX_ITEMS:
            self.text(peer, M.MAV_SEVERITY_WARNING, f"Only {MAX_ITEMS} items are supported")
            self.ack(peer, M.MAV_MISSION_NO_SPACE, mt)
            return
        if msg.count == 0:
            self._store_or_ack(peer, mt, [])
            return
        self._begin(peer, mt, msg.count, 0)

    def _partial(self, peer, msg) -> None:
        """MISSION_WRITE_PARTIAL_LIST: replace items start..end (end may be one past the
        last item: appended), as ArduPilot."""
        mt = self._supported_type(peer, msg)
        if mt is None:
            return
        if self._busy(peer, mt, others_only=False):
            return
        n = len(self.stored(mt))
        if not 0 <= msg.start_index <= msg.end_index <= n or (mt == M.MAV_MISSION_TYPE_MISSION and n == 0):
            self.text(peer, M.MAV_SEVERITY_WARNING, "Flight plan update rejected")
            self.ack(peer, M.MAV_MISSION_ERROR, mt)
            return
        self._begin(peer, mt, msg.end_index - msg.start_index + 1, msg.start_index)

    def _item(self, peer, msg) -> None:
        mt = self._type(msg)
        up = self.uploads.get(mt) if mt is not None else None
        if up is None:
            return                                  # a late repeat after the upload ended
        if peer is not up.peer or (peer.sysid, peer.compid) != (up.sysid, up.compid):
            self.ack(peer, M.MAV_MISSION_DENIED, mt)        # not the uploader's
            return
        if msg.get_type() == "MISSION_ITEM":
            up.use_int = False
        if msg.seq < up.next_seq:
            return                                  # a repeat: our request is still out
        if msg.seq > up.next_seq:
            self._abort(mt, M.MAV_MISSION_INVALID_SEQUENCE,
                        f"item {msg.seq} out of sequence (expected {up.next_seq})")
            return
        item = item_from_msg(msg)
        bad = non_finite_result(item)
        if bad is not None:
            self._abort(mt, bad, f"item {msg.seq}: non-finite value")
            return
        if not (mt == M.MAV_MISSION_TYPE_MISSION and item.seq == 0):
            problem = item_problem(item, up.start + up.count if up.start == 0 else MAX_ITEMS, TYPES[mt])
            if problem:
                self._abort(mt, FIELD_RESULT[problem[0]], f"item {item.seq}: {problem[1]}")
                return
        up.items.append(item)
        up.next_seq += 1
        up.item_sim_us, up.item_wall = self.link.time_us, self.link.wall()
        if up.next_seq < up.start + up.count:
            self.request(up)
            return
        del self.uploads[mt]
        if up.start:
            full = list(self.stored(mt))
            full[up.start:up.start + up.count] = [replace(it, seq=up.start + k) for k, it in enumerate(up.items)]
            items = full
        else:
            items = up.items
        self._store_or_ack(peer, mt, items)

    def _store_or_ack(self, peer, mission_type: int, items: list[MissionItem]) -> None:
        try:
            self._store(mission_type, items)
        except MissionItemError as exc:
            self.text(peer, M.MAV_SEVERITY_WARNING, f"Mission rejected: {exc}")
            self.ack(peer, FIELD_RESULT.get(exc.field, M.MAV_MISSION_ERROR), mission_type)
            return
        self.ack(peer, M.MAV_MISSION_ACCEPTED, mission_type)
        if items or mission_type == M.MAV_MISSION_TYPE_MISSION:
            self.text(peer, M.MAV_SEVERITY_INFO,
                      f"{TYPES[mission_type].capitalize()}: {max(0, len(items) - 1) if mission_type == 0 else len(items)} items stored")

    def _abort(self, mission_type: int, result: int, why: str = "") -> None:
        up = self.uploads.pop(mission_type, None)
        if up is None:
            return
        if why:
            self.text(up.peer, M.MAV_SEVERITY_WARNING, f"{TYPES[mission_type].capitalize()} upload failed: {why}")
        self.ack(up.peer, result, up.mission_type, up.sysid, up.compid)

    def _request_list(self, peer, msg) -> None:
        mt = self._supported_type(peer, msg)
        if mt is None:
            return
        if self._busy(peer, mt, others_only=False):
            return
        self.download_type[peer] = mt
        peer.send(self.link.encoder.mission_count(peer.sysid, peer.compid,
                                                  len(self.stored(mt)), mt))

    def _request_item(self, peer, msg) -> None:
        mt = self._supported_type(peer, msg)
        if mt is None:
            return
        if msg.get_type() == "MISSION_REQUEST_INT" and self._busy(peer, mt, others_only=False):
            return                                  # no download while uploading (ArduPilot)
        items = self.stored(mt)
        if not 0 <= msg.seq < len(items):
            if msg.get_type() == "MISSION_REQUEST_INT":      # tell the GCS the real size
                peer.send(self.link.encoder.mission_count(peer.sysid, peer.compid, len(items), mt))
            self.ack(peer, M.MAV_MISSION_INVALID_SEQUENCE, mt)
            return
        peer.send(self.item_msg(peer, items[msg.seq], mt, msg.get_type() == "MISSION_REQUEST_INT"))

    def _clear(self, peer, msg) -> None:
        mt = self._supported_type(peer, msg)
        if mt is None:
            return
        if self._busy(peer, mt):
            return
        self.uploads.pop(mt, None)
        if mt == M.MAV_MISSION_TYPE_MISSION:
            self.link.ap.mission.clear()
            self.link.ap.runner.reset()
        elif mt == M.MAV_MISSION_TYPE_FENCE:
            self.fence = []
            self.link.ap.failsafe.regions = []
        else:
            self.rally = []
        self.ack(peer, M.MAV_MISSION_ACCEPTED, mt)

    def _set_current(self, peer, msg) -> None:
        ap = self.link.ap
        if ap.runner.set_current(msg.seq):
            if ap.mode == self.link.modes.AUTO:
                ap.mode_obj.enter()
            self.broadcast(mission_current(self.link))
        else:
            self.text(peer, M.MAV_SEVERITY_WARNING, f"Mission: no item {msg.seq}")

    def _client_ack(self, peer, msg) -> None:
        """The end of a download -- or the uploader cancelling (MAVSDK sends
        OPERATION_CANCELLED): the stored list stays as it was."""
        self.download_type.pop(peer, None)
        mt = self._type(msg)
        up = self.uploads.get(mt) if mt is not None else None
        if up is not None and (peer.sysid, peer.compid) == (up.sysid, up.compid) \
                and msg.type != M.MAV_MISSION_ACCEPTED:
            del self.uploads[mt]
            self.text(peer, M.MAV_SEVERITY_WARNING, f"{TYPES[mt].capitalize()} upload cancelled")

    # -- timers --------------------------------------------------------------------------
    def service(self) -> None:
        link = self.link
        for mt, up in list(self.uploads.items()):
            item_quiet = min((link.time_us - up.item_sim_us) * 1e-6, link.wall() - up.item_wall)
            request_quiet = min((link.time_us - up.request_sim_us) * 1e-6, link.wall() - up.request_wall)
            if item_quiet >= TIMEOUT_S:
                self._abort(mt, M.MAV_MISSION_OPERATION_CANCELLED, "timed out waiting for items")
            elif request_quiet >= RETRY_S:
                self.request(up)
