"""What a headless flight does to the vehicle while it flies: parameter settings at set
times (``SIM_*`` failures such as ``SIM_GPS_DISABLE=1``, ``SIM_ENGINE_FAIL=1``,
``SIM_BATT_SOC=20``, or any autopilot parameter), a ground station that beats at 1 Hz
and falls silent (the GCS failsafe's trigger), and a 1-cosine gust.

Times are seconds of simulation time after the mission starts (the instant ``skyloop
fly`` switches to AUTO, as ``--fail-motor`` counts), so a campaign's "GPS lost at 30 s"
means the same thing whatever the vehicle took to get ready.  ArduPilot's autotest does
the same by setting ``SIM_*`` parameters over MAVLink in the middle of a test.
"""
from __future__ import annotations

import argparse
import math
from dataclasses import dataclass, field

from sitl import argtypes
from sitl.sim_params import SIM_PARAMS, apply_sim_param
from skyloop.errors import SkyloopError
from vehicles import WindSpec
from vehicles.wind import W_GUST_DUR, W_GUST_N, W_GUST_T0

GCS_HEARTBEAT_PERIOD_S = 1.0     # a ground station's HEARTBEAT rate (QGroundControl, MAVProxy)
SIM_PARAM_NAMES = frozenset(d.name for d in SIM_PARAMS)


@dataclass(frozen=True)
class GustSpec:
    """A horizontal 1-cosine gust: peak ``speed_m_s`` from ``from_direction_deg``,
    starting ``start_s`` after the mission starts, lasting ``duration_s``."""

    speed_m_s: float
    from_direction_deg: float
    start_s: float
    duration_s: float


@dataclass
class Injections:
    """Everything injected into one flight; ``set_at``: ``(t_s, NAME, value)`` settings."""

    set_at: list[tuple[float, str, float]] = field(default_factory=list)
    gcs_loss_s: float | None = None       # the GCS beats until this time, then is silent
    gust: GustSpec | None = None

    def __post_init__(self) -> None:
        self.set_at = sorted((float(t), str(n), float(v)) for t, n, v in self.set_at)
        for t, name, _ in self.set_at:
            if not (t >= 0.0 and math.isfinite(t)):
                raise SkyloopError(f"setting {name} at {t} s: the time must be >= 0 s")
        if self.gcs_loss_s is not None and not self.gcs_loss_s >= 0.0:
            raise SkyloopError(f"GCS loss at {self.gcs_loss_s} s: the time must be >= 0 s")
        self._next_set = 0
        self._next_beat_s = math.inf
        self.notes: list[str] = []

    def to_dict(self) -> dict:
        """What a recording keeps to fly the same injections again (:meth:`from_dict`)."""
        g = self.gust
        return {"set_at": [list(s) for s in self.set_at], "gcs_loss_s": self.gcs_loss_s,
                "gust": None if g is None else [g.speed_m_s, g.from_direction_deg, g.start_s, g.duration_s]}

    @classmethod
    def from_dict(cls, data: dict) -> "Injections":
        gust = data.get("gust")
        return cls([tuple(s) for s in data.get("set_at", [])], data.get("gcs_loss_s"),
                   GustSpec(*gust) if gust else None)

    def __bool__(self) -> bool:
        return bool(self.set_at) or self.gcs_loss_s is not None or self.gust is not None

    def start(self, sim, t0_s: float) -> None:
        """The mission starts at simulation time ``t0_s``: the first heartbeat, the gust."""
        self.t0_s = t0_s
        if self.gcs_loss_s is not None:
            self._next_beat_s = 0.0
        if self.gust is not None:
            g = self.gust
            amp = WindSpec(g.speed_m_s, g.from_direction_deg).steady_ned()
            w = sim.aircraft.wind
            w[W_GUST_T0], w[W_GUST_DUR] = t0_s + g.start_s, g.duration_s
            w[W_GUST_N:W_GUST_N + 3] = amp
        self.next_s = self._due()

    def _due(self) -> float:
        t_set = self.set_at[self._next_set][0] if self._next_set < len(self.set_at) else math.inf
        return min(t_set, self._next_beat_s)

    def fire(self, sim, t_s: float) -> None:
        """Whatever is due at ``t_s`` (s after the mission start); then :attr:`next_s`."""
        ap = sim.autopilot
        if t_s >= self._next_beat_s:
            ap.gcs_heartbeat()
            self._next_beat_s += GCS_HEARTBEAT_PERIOD_S
            if self._next_beat_s > self.gcs_loss_s:
                self._next_beat_s = math.inf
                self.notes.append(f"GCS silent from {sim.time_s:.1f} s")
        while self._next_set < len(self.set_at) and self.set_at[self._next_set][0] <= t_s:
            _, name, value = self.set_at[self._next_set]
            self._next_set += 1
            apply_setting(sim, name, value)
            self.notes.append(f"{name}={value:g} at {sim.time_s:.1f} s")
        self.next_s = self._due()


def apply_setting(sim, name: str, value: float) -> None:
    """Set one parameter on the running simulation (a ``SIM_*`` one acts on the physics)."""
    sim.autopilot.params.set(name, value)
    if name in SIM_PARAM_NAMES:
        apply_sim_param(sim, name, value)


def apply_initial_sim_params(sim) -> None:
    """``SIM_*`` parameters given before the flight (``--param SIM_BATT_SOC=30``) act on the
    simulation as the server applies them at start-up."""
    for name, value in sim.config.params.items():
        if name in SIM_PARAM_NAMES:
            apply_sim_param(sim, name, value)


def _parse_set_at(text: str) -> tuple[float, str, float]:
    """'T:NAME=VALUE' -> (T, NAME, VALUE)."""
    at, sep, setting = text.partition(":")
    try:
        name, value = argtypes.name_value(setting)
        return float(at), name, value
    except (ValueError, argparse.ArgumentTypeError):
        raise SkyloopError(f"--set-at: expected SECONDS:NAME=VALUE (e.g. 30:SIM_GPS_DISABLE=1), got {text!r}") from None


def _parse_gust(text: str) -> GustSpec:
    try:
        speed, direction, start, duration = (float(v) for v in text.split(","))
    except ValueError:
        raise SkyloopError(f"--gust: expected SPEED,DIR_DEG,START_S,DURATION_S, got {text!r}") from None
    if not (0.0 <= speed <= 50.0 and duration > 0.0 and start >= 0.0 and math.isfinite(direction)):
        raise SkyloopError(f"--gust: speed 0-50 m/s, start >= 0 s and duration > 0 s, got {text!r}")
    return GustSpec(speed, direction, start, duration)


def injections(args: argparse.Namespace) -> Injections:
    """The --set-at, --gcs-loss and --gust options of ``skyloop fly``."""
    return Injections([_parse_set_at(t) for t in args.set_at], args.gcs_loss,
                      _parse_gust(args.gust) if args.gust else None)
