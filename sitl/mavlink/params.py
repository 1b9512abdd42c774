"""Parameter protocol: PARAM_REQUEST_LIST / PARAM_REQUEST_READ / PARAM_SET -> PARAM_VALUE.

ArduPilot's encoding: every value travels as a float; integer parameters say so in
param_type (INT8/INT16/INT32 by range) and carry the integer cast to float.  Unknown
names and refused values get a STATUSTEXT saying why; a refused value is answered with
the unchanged current value so the ground station stays in sync.  Accepted changes are
saved to the run's parameter file.
"""
from __future__ import annotations

import logging
import math
from collections import deque
from pathlib import Path

from autopilot.params import ParameterTable, ParamDef, read_parm_file
from sitl.mavlink.reboot import banner
from sitl.mavlink.codec import mavlink as M
from skyloop.errors import ParameterError

log = logging.getLogger(__name__)
LIST_BURST = 40                  # PARAM_VALUEs per service tick while streaming the list
INT_ROUNDING = 0.01              # AP_Param::set_float's rounding_addition before the int cast


def param_type(d: ParamDef) -> int:
    if not d.integer:
        return M.MAV_PARAM_TYPE_REAL32
    if -128 <= d.min and d.max <= 127:
        return M.MAV_PARAM_TYPE_INT8
    if -32768 <= d.min and d.max <= 32767:
        return M.MAV_PARAM_TYPE_INT16
    return M.MAV_PARAM_TYPE_INT32


def integer_value(d: ParamDef, value: float) -> float:
    """An integer parameter's value as ArduPilot's AP_Param::set_float casts it: within
    ``INT_ROUNDING`` of a whole number is that number (float32 noise from a GCS); anything
    else is left for the table to refuse."""
    if d.integer and math.isfinite(value) and abs(value - round(value)) <= INT_ROUNDING:
        return float(round(value))
    return value


def _name(raw) -> str:
    if isinstance(raw, bytes):
        raw = raw.decode("ascii", "replace")
    return str(raw).split("\x00", 1)[0].strip()


class ParamStore:
    """The parameter table as the protocol sees it, with the persisted overrides file."""

    def __init__(self, table: ParameterTable, path: Path | None, vehicle: str) -> None:
        self.table = table
        self.path = path
        self.vehicle = vehicle
        self.names = table.names()
        self.index = {n: i for i, n in enumerate(self.names)}

    def load(self) -> list[str]:
        """Apply the saved values; returns problems found (skipped entries)."""
        problems: list[str] = []
        if self.path is None or not self.path.is_file():
            return problems
        text = self.path.read_text()
        first = text.splitlines()[0] if text else ""
        if first.strip() != f"# vehicle {self.vehicle}":
            return [f"{self.path}: saved for another vehicle ({first.strip()!r}); ignored"]
        try:
            values = read_parm_file(self.path)
        except ParameterError as exc:
            return [str(exc)]
        for name, value in values.items():
            try:
                self.table.set(name, value)
            except ParameterError as exc:
                problems.append(f"{self.path}: {exc}")
        return problems

    def save(self) -> None:
        if self.path is None:
            return
        t = self.table
        lines = [f"# vehicle {self.vehicle}", "# skyloop parameters changed from their defaults"]
        lines += [f"{n} {t.values[n]:.9g}" for n in self.names if t.values[n] != t.defaults[n]]
        try:
            self.path.write_text("\n".join(lines) + "\n")
        except OSError as exc:
            log.warning("cannot save parameters to %s: %s", self.path, exc)


class ParamService:
    def __init__(self, link, store: ParamStore, text, broadcast, banner_texts=None) -> None:
        """``banner_texts()``: the lines a PARAM_REQUEST_LIST is answered with first (default
        :func:`sitl.mavlink.reboot.banner` of the link's vehicle)."""
        self.link = link
        self.banner_texts = banner_texts if banner_texts is not None else (lambda: banner(link))
        self.store = store
        self.text = text                     # text(peer, severity, message) -> STATUSTEXT
        self.broadcast = broadcast           # broadcast(bytes) -> every peer
        self.pending: dict[object, deque] = {}

    def value_msg(self, name: str) -> bytes:
        d = self.store.table.defs[name]
        return self.link.encoder.param_value(name.encode(), float(self.store.table.values[name]),
                                             param_type(d), len(self.store.names), self.store.index[name])

    def handle(self, peer, msg) -> bool:
        kind = msg.get_type()
        if kind == "PARAM_REQUEST_LIST":
            if self.link.for_us(msg):
                for text in self.banner_texts():     # as ArduPilot: "a convenient way to get extra information"
                    self.text(peer, M.MAV_SEVERITY_INFO, text)
                self.pending[peer] = deque(self.store.names)
            return True
        if kind == "PARAM_REQUEST_READ":
            if not self.link.for_us(msg):
                return True
            name = _name(msg.param_id)
            if msg.param_index >= 0:
                if msg.param_index >= len(self.store.names):
                    self.text(peer, M.MAV_SEVERITY_WARNING, f"Param index {msg.param_index} out of range")
                    return True
                name = self.store.names[msg.param_index]
            if name not in self.store.index:
                self.text(peer, M.MAV_SEVERITY_WARNING, f"Unknown parameter {name}")
                return True
            peer.send(self.value_msg(name))
            return True
        if kind == "PARAM_SET":
            if not self.link.for_us(msg):
                return True
            self._set(peer, _name(msg.param_id), msg.param_value)
            return True
        return False

    def _set(self, peer, name: str, value: float) -> None:
        table = self.store.table
        if name not in table:
            self.text(peer, M.MAV_SEVERITY_WARNING, f"Param set failed: unknown parameter {name}")
            return
        value = integer_value(table.defs[name], value)
        try:
            table.set(name, value)
        except ParameterError as exc:
            self.text(peer, M.MAV_SEVERITY_WARNING, f"Param set failed: {exc}")
            peer.send(self.value_msg(name))
            return
        self.store.save()
        self.broadcast(self.value_msg(name))

    def service(self) -> None:
        """Stream pending parameter lists (a burst per call)."""
        for peer, queue in list(self.pending.items()):
            for _ in range(min(LIST_BURST, len(queue))):
                peer.send(self.value_msg(queue.popleft()))
            if not queue:
                del self.pending[peer]
