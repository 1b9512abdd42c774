"""The GCS failsafe on the two clocks of a speed-up (sitl.mavlink.presence), lockstep with a
fake wall clock: a GCS paced on simulation time is lost FS_GCS_TIMEOUT of simulation time
after its last heartbeat; one paced on the wall clock (1 Hz real time at 10x) is never
failsafed while it beats, and is lost FS_GCS_TIMEOUT of wall time after it stops."""
from __future__ import annotations

import pytest

from autopilot import Mode
from tests.sitl.test_services import TICK_S, Harness, M

TIMEOUT_S = 5.0


def gcs_harness(seed: int = 0) -> Harness:
    h = Harness(seed=seed, params={"FS_GCS_ENABLE": 1, "FS_GCS_TIMEOUT": TIMEOUT_S,
                                   "BATT_FS_LOW_ACT": 0, "BATT_FS_CRT_ACT": 0})
    return h.flying(10.0)


def beat(h: Harness) -> None:
    h.send("heartbeat", M.MAV_TYPE_GCS, M.MAV_AUTOPILOT_INVALID, 0, 0, 0)


def run_at(h: Harness, sim_s: float, speedup: float, until=None) -> float:
    """Advance ``sim_s`` of simulation time with the wall clock at 1/speedup of it;
    returns the simulation time spent (stops early when ``until(h)``)."""
    spent = 0.0
    while spent < sim_s - 1e-9:
        h.server.step()
        h.now += TICK_S / speedup
        spent += TICK_S
        if until is not None and until(h):
            break
    h.collect()
    return spent


def rtl(h: Harness) -> bool:
    return h.ap.mode == Mode.RTL


@pytest.mark.parametrize("period_s", [0.5, 1.0, 2.5, 4.5])
@pytest.mark.parametrize("speedup", [2.0, 10.0, 100.0])
def test_sim_paced_gcs_is_lost_timeout_after_its_last_heartbeat(speedup, period_s):
    """Heartbeats once per ``period_s`` of simulation time (at most FS_GCS_TIMEOUT), the
    wall clock 1/speedup of it: RTL FS_GCS_TIMEOUT after the last one (within one slow
    loop), never before -- not FS_GCS_TIMEOUT of wall time later."""
    h = gcs_harness()
    for _ in range(8):
        beat(h)
        run_at(h, period_s, speedup)
        assert h.ap.mode == Mode.GUIDED
    beat(h)
    t_last = h.ap.time_s
    waited = run_at(h, 3 * TIMEOUT_S, speedup, until=rtl)
    assert rtl(h), f"no RTL {3 * TIMEOUT_S} s after the last heartbeat"
    assert TIMEOUT_S <= h.ap.time_s - t_last <= TIMEOUT_S + 0.05, waited
    assert "GCS Failsafe" in h.texts()


@pytest.mark.parametrize("speedup", [10.0, 100.0])
def test_wall_paced_gcs_is_never_lost_while_it_beats_and_lost_on_the_wall_clock(speedup):
    """1 Hz of wall time at a speed-up (10 or 100 simulated s between heartbeats): no
    failsafe in 5 simulated minutes, also when two heartbeats are read in one poll
    (a stalled loop); silent, it is lost FS_GCS_TIMEOUT of wall time later."""
    h = gcs_harness()
    sim_period = 1.0 * speedup                 # 1 s of wall time
    t0 = h.ap.time_s
    n = 0
    while h.ap.time_s - t0 < 300.0:
        beat(h)
        if n == 5:
            beat(h)                          # two at once: the loop read a backlog
        n += 1
        run_at(h, sim_period, speedup)
        assert h.ap.mode == Mode.GUIDED, f"GCS failsafe with 1 Hz wall heartbeats at {speedup}x"
    assert not any("GCS" in t for t in h.texts())
    beat(h)
    wall_last = h.now
    run_at(h, 3 * TIMEOUT_S * speedup, speedup, until=rtl)
    assert rtl(h)
    assert TIMEOUT_S <= h.now - wall_last <= TIMEOUT_S + 0.05 / speedup + 1e-6


def test_a_wall_clock_gcs_whose_first_heartbeats_arrive_together_is_not_lost():
    """A busy machine stalls the loop: a wall-clock GCS's first two heartbeats are read in
    the same poll (an interval of 0 simulated seconds).  That says nothing of its pace --
    it is still counted on the wall clock, and its next heartbeat a wall second (at max
    speed: many simulated seconds) later is on time, not a failsafe."""
    h = gcs_harness()
    beat(h)
    beat(h)                                   # read together with the first
    run_at(h, 30.0, 30.0)                     # a wall second at 30x real time
    for _ in range(5):
        beat(h)
        run_at(h, 20.0, 20.0)                 # 1 Hz of wall time at 20x: 20 simulated s apart
        assert h.ap.mode == Mode.GUIDED, h.texts()
    assert not any("GCS" in t for t in h.texts())
