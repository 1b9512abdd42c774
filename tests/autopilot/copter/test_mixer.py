"""The mixer kernel (autopilot.copter.mixer.mix_nb) on its own: what it delivers, checked as the
wrench the motor thrusts make through the frame's allocation matrix.

Priority under saturation is ArduPilot's: roll and pitch first (scaled only if they alone
exceed the motors' range), the collective moved only as far as they need, yaw from the
headroom left.  Motors never go below MOT_SPIN_MIN while flying; a lost motor on a six- or
more-rotor frame is detected and flown around.
"""
import numpy as np
import pytest

from autopilot.layout import (G, G_BAT_VOLT_MAX, G_SPIN_ARM, G_SPIN_MAX, G_SPIN_MIN, G_THST_EXPO,
                              N_G, N_ST, S_HOVER_THR, S_LIM_RP, S_LIM_THR_HI, S_LIM_THR_LO, S_LIM_YAW,
                              S_MOT_LOST, S_MOTOR, S_VOLT_F, SPOOL_GROUND_IDLE, SPOOL_SHUT_DOWN,
                              SPOOL_THROTTLE_UNLIMITED)
from autopilot.copter.mixer import LOST_FILTER_S, mix_nb, mixer_table
from autopilot.params import ParameterTable
from sitl.simulation import airframe_from_spec
from vehicles import load_vehicle

DT = 1.0 / 400.0
FLY = SPOOL_THROTTLE_UNLIMITED


class Mixer:
    """mix_nb with a vehicle's table and default gains, at full battery voltage (no
    voltage compensation), and the physics to judge it: thrust fractions and wrench."""

    def __init__(self, vehicle: str) -> None:
        self.alloc = airframe_from_spec(load_vehicle(vehicle)).allocation_matrix   # Fz, L, M, N
        self.table = mixer_table(self.alloc)
        self.n = self.alloc.shape[1]
        self.g = np.zeros(N_G)
        ParameterTable.for_vehicle(vehicle).fill_gains(self.g, G)
        self.st = np.zeros(N_ST)
        self.st[S_VOLT_F] = self.g[G_BAT_VOLT_MAX]
        self.st[S_MOT_LOST] = -1.0
        self.per_unit = self.alloc @ self.table[0]     # wrench per unit (roll, pitch, yaw, thrust)

    def mix(self, thrust: float, roll: float = 0.0, pitch: float = 0.0, yaw: float = 0.0,
            spool: int = FLY) -> np.ndarray:
        mix_nb(self.st, self.g, self.table, thrust, roll, pitch, yaw, spool, DT, 1.0)
        return self.commands

    @property
    def commands(self) -> np.ndarray:
        return self.st[S_MOTOR:S_MOTOR + self.n].copy()

    def thrusts(self) -> np.ndarray:
        """Per-motor thrust fraction of the commands (the mixer's curve, full voltage)."""
        c, e = self.commands, self.g[G_THST_EXPO]
        return (1.0 - e) * c + e * c * c

    def wrench(self, skip: int | None = None) -> np.ndarray:
        t = self.thrusts()
        if skip is not None:
            t[skip] = 0.0
        return self.alloc @ t

    def expected(self, thrust: float, roll: float, pitch: float, yaw: float) -> np.ndarray:
        return self.per_unit @ np.array([roll, pitch, yaw, thrust])

    @property
    def t_range(self) -> tuple[float, float]:
        e = self.g[G_THST_EXPO]
        c_lo, c_hi = self.g[G_SPIN_MIN], self.g[G_SPIN_MAX]
        return (1 - e) * c_lo + e * c_lo ** 2, (1 - e) * c_hi + e * c_hi ** 2

    def flags(self) -> tuple[float, float, float, float]:
        st = self.st
        return st[S_LIM_RP], st[S_LIM_THR_HI], st[S_LIM_THR_LO], st[S_LIM_YAW]


@pytest.mark.parametrize("vehicle", ["quad-x", "hexa-x", "y6", "quad-plus"])
def test_unsaturated_demand_is_delivered_exactly(vehicle):
    m = Mixer(vehicle)
    d = (0.45, 0.06, -0.05, 0.04)                       # thrust, roll, pitch, yaw
    m.mix(*d)
    assert m.wrench() == pytest.approx(m.expected(*d), rel=1e-9, abs=1e-12)
    assert m.flags() == (0.0, 0.0, 0.0, 0.0)
    # each axis alone produces only its own moment (the allocation is decoupled)
    m.mix(0.45, roll=0.1)
    w0 = m.expected(0.45, 0.0, 0.0, 0.0)
    dw = m.wrench() - w0
    assert abs(dw[1]) > 0 and np.allclose(dw[[0, 2, 3]], 0.0, atol=1e-12)


@pytest.mark.parametrize("vehicle", ["quad-x", "hexa-x"])
def test_roll_pitch_too_large_scaled_to_fit_and_yaw_dropped(vehicle):
    m = Mixer(vehicle)
    t_lo, t_hi = m.t_range
    m.mix(0.5, roll=2.0, pitch=-1.0, yaw=0.3)
    t = m.thrusts()
    # roll/pitch scaled down together just enough to span the whole usable range
    assert t.max() == pytest.approx(t_hi, rel=1e-9) and t.min() == pytest.approx(t_lo, rel=1e-9)
    w = m.wrench()
    want = m.expected(0.5, 2.0, -1.0, 0.0)
    assert w[1] / w[2] == pytest.approx(want[1] / want[2], rel=1e-9)     # direction kept
    assert abs(w[1]) < abs(want[1])
    assert w[3] == pytest.approx(0.0, abs=1e-12)                          # no room: no yaw
    lim_rp, _, _, lim_yaw = m.flags()
    assert lim_rp == 1.0 and lim_yaw == 1.0


@pytest.mark.parametrize("vehicle", ["quad-x", "hexa-x"])
def test_collective_gives_way_to_roll_and_yaw_gets_the_headroom(vehicle):
    m = Mixer(vehicle)
    t_lo, t_hi = m.t_range
    # near full collective a roll demand that fits the range but not at that collective
    m.mix(0.95, roll=0.3, yaw=0.2)
    w, want = m.wrench(), m.expected(0.95, 0.3, 0.0, 0.2)
    assert w[1] == pytest.approx(want[1], rel=1e-9)            # roll delivered in full
    assert -w[0] < -want[0]                                    # less collective than asked
    assert m.thrusts().max() == pytest.approx(t_hi, rel=1e-9)  # ... exactly as much as fits
    assert w[3] == pytest.approx(0.0, abs=1e-9)                # the top motor is pinned: no yaw
    lim_rp, lim_hi, _, lim_yaw = m.flags()
    assert (lim_rp, lim_hi, lim_yaw) == (0.0, 1.0, 1.0)
    # mid collective, small roll, a yaw demand larger than the headroom: roll and
    # collective exact, yaw scaled until a motor reaches a limit
    m.mix(0.5, roll=0.1, yaw=2.0)
    w, want = m.wrench(), m.expected(0.5, 0.1, 0.0, 2.0)
    assert w[0:3] == pytest.approx(want[0:3], rel=1e-9)
    assert 0.0 < w[3] < want[3]
    t = m.thrusts()
    assert min(t_hi - t.max(), t.min() - t_lo) == pytest.approx(0.0, abs=1e-9)
    assert m.flags() == (0.0, 0.0, 0.0, 1.0)


def test_spin_min_in_flight_spin_arm_on_the_ground_zero_when_shut_down():
    m = Mixer("quad-x")
    c = m.mix(0.0, roll=0.0)
    assert np.all(c == pytest.approx(m.g[G_SPIN_MIN]))
    assert m.flags()[2] == 1.0                                   # collective held up
    c = m.mix(0.0, roll=0.05, yaw=-0.02)                         # torque around spin-min
    assert np.all(c >= m.g[G_SPIN_MIN] - 1e-12)
    w, want = m.wrench(), m.expected(0.0, 0.05, 0.0, 0.0)
    assert w[1] == pytest.approx(want[1], rel=1e-9)              # roll still delivered
    assert np.all(m.mix(0.7, roll=0.5, spool=SPOOL_GROUND_IDLE) == m.g[G_SPIN_ARM])
    assert np.all(m.mix(0.7, roll=0.5, spool=SPOOL_SHUT_DOWN) == 0.0)
    assert np.all(m.mix(1.0, spool=FLY) <= m.g[G_SPIN_MAX] + 1e-12)


def _starve_motor(m: Mixer, k: int, seconds: float) -> float | None:
    """After 2 s of balanced hover, demand what an attitude loop asks for when motor k
    has lost its thrust: full torque toward it.  Returns when (s, after the failure) the
    motor was judged lost, or None."""
    for _ in range(int(2.0 / DT)):
        m.mix(0.35)
    assert m.st[S_MOT_LOST] == -1.0                              # balanced: nothing lost
    roll, pitch = m.table[0][k, 0], m.table[0][k, 1]
    scale = 4.0 / max(abs(roll), abs(pitch))
    for i in range(int(seconds / DT)):
        m.mix(0.5, roll=roll * scale, pitch=pitch * scale)
        if m.st[S_MOT_LOST] >= 0.0:
            return (i + 1) * DT
    return None


def test_lost_motor_detected_on_a_hexa_and_flown_around_without_it():
    m = Mixer("hexa-x")
    k = 2
    t_lost = _starve_motor(m, k, 3.0)
    assert t_lost is not None and int(m.st[S_MOT_LOST]) == k
    assert 0.05 < t_lost < 3 * LOST_FILTER_S                     # through the filter, not at once
    # flown without motor k: its command is spin-min and thrust, roll and pitch come from
    # the other five with the normal mixer's wrench per unit demand; yaw is left free
    d = (0.45, 0.04, -0.03, 0.0)
    c = m.mix(*d)
    assert c[k] == pytest.approx(m.g[G_SPIN_MIN])
    w = m.wrench(skip=k)
    assert w[0:3] == pytest.approx(m.expected(*d)[0:3], rel=1e-9)
    c_yaw = m.mix(0.45, 0.04, -0.03, 0.3)
    assert c_yaw == pytest.approx(c, abs=1e-12)                  # a yaw demand changes nothing
    # back on the ground the verdict is cleared
    m.mix(0.0, spool=SPOOL_GROUND_IDLE)
    assert m.st[S_MOT_LOST] == -1.0
    m.mix(*d)
    assert m.wrench() == pytest.approx(m.expected(*d), rel=1e-9)


def test_a_quad_never_declares_a_motor_lost():
    m = Mixer("quad-x")
    assert _starve_motor(m, 0, 3.0) is None                     # four rotors: nothing to fly around
    assert m.st[S_MOT_LOST] == -1.0


@pytest.mark.parametrize("vehicle", ["quad-x", "hexa-x"])
def test_throttle_mix_min_while_landing_caps_the_collective(vehicle):
    """Low collective (a vehicle on the ground, still descending) and a roll demand: with
    the full mix the collective rises until the roll fits above spin-min (attitude
    first); at MOT_THR_MIX_MIN it may rise only to T (1 - mix) + hover mix, and the roll
    shrinks to fit there instead (ArduPilot's throttle mix min), so the vehicle does not
    lift itself to correct an attitude."""
    m = Mixer(vehicle)
    t_lo, _ = m.t_range
    hover = 0.34
    m.st[S_HOVER_THR] = hover
    thrust, roll = 0.08, 0.2
    m.mix(thrust, roll=roll)
    raised = -m.wrench()[0]
    w_full = m.wrench()
    assert raised > -m.expected(thrust, 0.0, 0.0, 0.0)[0]           # collective raised
    assert w_full[1] == pytest.approx(m.expected(thrust, roll, 0.0, 0.0)[1], rel=1e-9)
    mix = m.g[G["THR_MIX_MIN"]]
    assert mix == pytest.approx(0.1)
    m = Mixer(vehicle)                 # fresh: one unbalanced call can trip lost-motor detection
    m.st[S_HOVER_THR] = hover
    mix_nb(m.st, m.g, m.table, thrust, roll, 0.0, 0.0, FLY, DT, mix)
    cap = thrust * (1.0 - mix) + hover * mix
    w = m.wrench()
    assert -w[0] == pytest.approx(cap * -m.per_unit[0, 3], rel=1e-9)  # collective at the cap
    assert 0.0 < w[1] < w_full[1]                                     # roll shrunk, same sign
    assert m.thrusts().min() == pytest.approx(t_lo, rel=1e-9)        # ... just to fit
    assert m.flags()[0] == 1.0
    # a demand that fits at the capped collective is delivered as in flight
    m = Mixer(vehicle)
    m.st[S_HOVER_THR] = hover
    mix_nb(m.st, m.g, m.table, 0.3, 0.02, 0.0, 0.0, FLY, DT, mix)
    assert m.wrench() == pytest.approx(m.expected(0.3, 0.02, 0.0, 0.0), rel=1e-9, abs=1e-12)
