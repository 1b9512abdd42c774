"""Closed-loop behaviour of the pilot and recovery modes on the nonlinear simulation with
the estimator in the loop: STABILIZE (sticks -> lean angles, yaw rate), BRAKE (stops as
fast as its lean limit and drag allow, then holds), RTL (climbs to RTL_ALT first)."""
import math

import numpy as np
import pytest

from autopilot import Mode

from tests.autopilot.helpers import airborne, record
from tests.conftest import spec_of

G0 = 9.80665
LOOP_TOL_DEG = 0.3           # the attitude loop on the estimated attitude
TILT_BUDGET_DEG = 2.5        # the estimator's tilt error (tests/autopilot/test_estimator.py)


def _settled(sim, seconds: float, last_s: float = 0.75) -> tuple[np.ndarray, np.ndarray]:
    """(true, estimated) roll and pitch, deg, over the last ``last_s`` of ``seconds``."""
    n = int(round(seconds / (sim.ap_period_us * 1e-6)))
    first = n - int(round(last_s / (sim.ap_period_us * 1e-6)))
    true, est = [], []
    for k in range(n):
        sim.tick()
        if k >= first:
            true.append(sim.aircraft.euler[0:2])
            est.append(sim.autopilot.euler[0:2])
    return np.degrees(np.array(true)), np.degrees(np.array(est))


def test_stabilize_sticks_give_lean_angles_and_yaw_rate():
    sim = airborne("quad-x", alt_m=20.0, seed=31)
    ap = sim.autopilot
    angle_max = ap.params["ANGLE_MAX"] / 100.0
    sim.pilot.throttle = 0.5                       # mid stick: hover thrust
    assert ap.set_mode(Mode.STABILIZE).ok
    sim.run_for(1.0)
    for roll, pitch in ((0.5, 0.0), (0.0, -0.4), (-1.0, 0.0), (0.0, 0.0)):
        sim.pilot.roll, sim.pilot.pitch = roll, pitch
        true, est = _settled(sim, 2.0)
        want = np.array([roll, pitch]) * angle_max
        assert np.abs(est - want).max() < LOOP_TOL_DEG, (roll, pitch, est[-1])
        assert np.abs(true - want).max() < TILT_BUDGET_DEG, (roll, pitch, true[-1])
    # a step of the roll stick is followed within 0.6 s (the attitude loop's shaping and
    # rate limits; the roll-step acceptance is 1 s to settle in ALT_HOLD)
    sim.pilot.roll = 0.5
    t, _, eul = record(sim, 1.0)
    rise = t[np.argmax(eul[:, 0] > 0.95 * math.radians(0.5 * angle_max))] - t[0]
    assert 0.1 < rise < 0.6
    sim.pilot.roll = 0.0
    sim.run_for(1.5)
    # yaw stick: rate = stick * ATC_RATE_Y_MAX
    sim.pilot.yaw = 0.5
    sim.run_for(1.0)
    _, _, eul = record(sim, 1.0)
    rate = math.degrees(np.unwrap(eul[:, 2])[-1] - np.unwrap(eul[:, 2])[0]) / 1.0
    assert rate == pytest.approx(0.5 * ap.params["ATC_RATE_Y_MAX"], rel=0.1)
    assert not sim.aircraft.crashed


@pytest.mark.parametrize("speed_m_s", [5.0, 10.0])
def test_brake_stops_within_its_deceleration_distance(speed_m_s):
    """From a straight leg at speed v, BRAKE stops in at most v tau + v^2 / (2 a) with a
    the lean-limited deceleration g tan(ANGLE_MAX) (BRAKE's own 8 m/s^2 is the larger)
    and tau = 0.5 s to tilt; and in no less than the kinematics allow even at a few
    degrees past ANGLE_MAX with the drag at v helping all the way.  Then it holds."""
    sim = airborne("quad-x", alt_m=15.0, seed=32)
    ap = sim.autopilot
    ap.params.set("WPNAV_SPEED", speed_m_s * 100.0)
    target = ap.position_ned + np.array([300.0, 0.0, 0.0])
    ap.mode_obj.goto(target)
    assert sim.run_until(lambda s: s.aircraft.velocity_ned[0] > 0.9 * speed_m_s, 40.0)
    sim.run_for(3.0)
    v0 = float(np.hypot(*sim.aircraft.velocity_ned[0:2]))
    p0 = sim.aircraft.position_ned
    assert ap.set_mode(Mode.BRAKE).ok
    t, pos, _ = record(sim, 8.0)
    speed = np.hypot(*np.gradient(pos[:, 0:2], t, axis=0).T)
    stop = int(np.argmax(speed < 0.1))
    assert stop > 0
    d = float(np.hypot(*(pos[stop, 0:2] - p0[0:2])))
    spec = spec_of("quad-x")
    angle_max = math.radians(ap.params["ANGLE_MAX"] / 100.0)
    a_lean = min(8.0, G0 * math.tan(angle_max))
    upper = v0 * 0.5 + v0 ** 2 / (2.0 * a_lean)
    # drag deceleration at v0 and sea-level density (more than it gets at 584 m AMSL and
    # below v0): an upper bound on its help
    drag = (spec.drag.linear_n_s_m[0] * v0 + spec.drag.quadratic_n_s2_m2[0] * v0 ** 2) / spec.mass_kg
    lower = v0 ** 2 / (2.0 * (G0 * math.tan(angle_max + math.radians(3.0)) + drag))
    assert lower < d < upper, (v0, lower, d, upper)
    # then it holds the stopping point
    held = pos[stop:, 0:2]
    assert np.hypot(*(held - held[0]).T).max() < 0.3
    assert not sim.aircraft.crashed


@pytest.mark.parametrize("start_alt_m", [5.0, 25.0])
def test_rtl_climbs_to_rtl_alt_before_returning(start_alt_m):
    """RTL from 5 m climbs straight up to RTL_ALT (15 m) before it moves toward home; from
    25 m it returns at 25 m (it never descends to return); it lands at home."""
    sim = airborne("quad-x", alt_m=start_alt_m, seed=33)
    ap = sim.autopilot
    rtl_alt = ap.param_m("RTL_ALT")
    target = ap.position_ned + np.array([30.0, 10.0, 0.0])
    ap.mode_obj.goto(target)
    assert sim.run_until(lambda s: np.linalg.norm(s.autopilot.position_ned - target) < 0.3
                         and np.linalg.norm(s.aircraft.velocity_ned) < 0.2, 40.0)
    start = sim.aircraft.position_ned
    assert ap.set_mode(Mode.RTL).ok
    samples = []
    while ap.armed and len(samples) < 90 * 50:
        sim.run_for(0.02)
        samples.append(sim.aircraft.position_ned)
    p = np.array(samples)
    alt = -p[:, 2]
    moved = np.hypot(p[:, 0] - start[0], p[:, 1] - start[1])
    from_home = np.hypot(p[:, 0], p[:, 1])                 # home is the take-off point
    cruise = max(rtl_alt, start_alt_m)
    up = int(np.argmax(alt > cruise - 0.3))
    assert alt.max() == pytest.approx(cruise, abs=0.5)
    assert moved[:up + 1].max() < 0.5                         # straight up first
    away = from_home > 2.0
    returning = away & (np.arange(len(p)) > up)
    assert alt[returning].min() > cruise - 0.5                # the return at RTL altitude
    assert not ap.armed and not sim.aircraft.crashed
    assert from_home[-1] < 1.5 and alt[-1] < 0.2              # landed at home
