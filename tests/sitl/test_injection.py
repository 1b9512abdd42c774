"""Failures injected into a headless flight (sitl.injection): timed settings, SIM_* from the
start, a ground station that falls silent, a gust -- through the library and `skyloop fly`."""
import json

import pytest

from sitl.fly import Exit, fly
from sitl.injection import GustSpec, Injections
from sitl.missionfile import load_mission
from sitl.simulation import SimConfig
from skyloop.errors import SkyloopError
from tests.paths import SQUARE
from tests.recordings import run_cli


@pytest.fixture(scope="module")
def square():
    return load_mission(SQUARE)


@pytest.fixture(scope="module")
def clean(square):
    return fly(square, SimConfig(seed=4))


def _events(report, word: str) -> list[str]:
    return [e for e in report.events if word in e]


def test_gps_lost_mid_mission_lands_on_the_ekf_failsafe(square, clean):
    assert clean.ok and not _events(clean, "failsafe")
    lost = fly(square, SimConfig(seed=4), inject=Injections([(10.0, "SIM_GPS_DISABLE", 1.0)]))
    assert lost.exit != Exit.COMPLETED
    assert _events(lost, "EKF failsafe")
    assert any("SIM_GPS_DISABLE=1 at" in n for n in lost.notes)


def test_sim_params_act_from_the_start(square):
    report = fly(square, SimConfig(seed=4, params={"SIM_GPS_DISABLE": 1.0}), timeout_s=60.0)
    assert report.exit == Exit.ARM_REFUSED


def test_gcs_loss_triggers_the_gcs_failsafe_only_when_enabled(square, clean):
    lost = fly(square, SimConfig(seed=4, params={"FS_GCS_ENABLE": 1.0}), inject=Injections(gcs_loss_s=8.0))
    texts = _events(lost, "GCS failsafe")
    assert texts, lost.events
    t_fs = float(texts[0].split()[0])
    t_start = t_fs - 8.0 - 5.0                     # FS_GCS_TIMEOUT 5 s after the last beat at 8 s
    assert abs(t_start - (clean.sim_time_s - clean.flight_time_s)) < 0.1
    off = fly(square, SimConfig(seed=4), inject=Injections(gcs_loss_s=8.0))
    assert not _events(off, "GCS failsafe") and off.ok


def test_a_gust_tilts_the_vehicle_more(square, clean):
    gusty = fly(square, SimConfig(seed=4), inject=Injections(gust=GustSpec(12.0, 90.0, 10.0, 4.0)))
    assert gusty.max_tilt_deg > clean.max_tilt_deg + 3.0


def test_energy_is_reported(clean):
    hover_w = 100.0                                  # well below a 1.5 kg quad's hover power
    assert clean.energy_wh > hover_w * clean.flight_time_s / 3600.0
    assert clean.battery_used_mah > 0.0


def test_a_bad_setting_fails_before_the_flight(square):
    with pytest.raises(SkyloopError, match="NO_SUCH"):
        fly(square, SimConfig(), inject=Injections([(5.0, "NO_SUCH_PARAM", 1.0)]))
    with pytest.raises(SkyloopError, match=">= 0"):
        Injections([(-1.0, "SIM_GPS_DISABLE", 1.0)])


def test_fly_command_line_injections_and_their_resim(tmp_path):
    path = tmp_path / "f.mcap"
    proc = run_cli("fly", "--mission", str(SQUARE), "--seed", "2", "--set-at", "12:SIM_GPS_GLITCH_X=0.00005",
                   "--gust", "8,0,5,3", "--log", str(path), "--json")
    assert proc.returncode in (0, 1), proc.stderr
    assert any("SIM_GPS_GLITCH_X" in n for n in json.loads(proc.stdout)["notes"])
    resim = run_cli("replay", str(path), "--resim", "--json")
    assert resim.returncode == 0, resim.stderr
    assert json.loads(resim.stdout)["match"]
    bad = run_cli("fly", "--mission", str(SQUARE), "--no-log", "--set-at", "soon:SIM_GPS_DISABLE=1")
    assert bad.returncode == 2 and "--set-at: expected SECONDS:NAME=VALUE" in bad.stderr
