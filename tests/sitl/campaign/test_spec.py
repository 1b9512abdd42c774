"""Campaign specs: checked before any flight with errors that name the line; the grid and
its seeds are deterministic; criteria are evaluated safely."""
import re
from dataclasses import replace
from pathlib import Path

import pytest

from sitl.campaign.criteria import compile_criterion
from sitl.campaign.flights import COLUMNS
from sitl.campaign.grid import fingerprint, flights
from sitl.campaign.spec import load_spec
from skyloop.errors import CampaignError, SkyloopError
from tests.paths import MISSIONS

GOOD = f"""\
[campaign]
name = "t"
seed = 7
seeds = 3
vehicles = ["quad-x", "hexa-x"]
missions = ["{MISSIONS}/square.waypoints"]

[conditions]
wind_speed_m_s = [0, 6]
wind_dir_deg = {{min = 0, max = 360}}
turbulence = ["none", "light"]

[conditions.params]
WPNAV_SPEED = [500, 800]

[failures.none]
[failures.gps]
set_at = [{{at_s = {{min = 10, max = 20}}, name = "SIM_GPS_DISABLE", value = 1}}]
[failures.motor]
fail_motor = "1@25"

[criteria]
completed = 'exit == "completed"'
landing = "landing_error_m < 1.5"
"""


def _write(tmp_path: Path, text: str) -> Path:
    path = tmp_path / "spec.toml"
    path.write_text(text)
    return path


def _error(tmp_path, text: str) -> str:
    with pytest.raises(CampaignError) as info:
        load_spec(_write(tmp_path, text))
    assert isinstance(info.value, SkyloopError) and isinstance(info.value, ValueError)
    return str(info.value)


def _line_of(text: str, needle: str) -> int:
    return next(i for i, line in enumerate(text.splitlines(), 1) if needle in line)


def test_a_good_spec_expands_to_cells_times_seeds(tmp_path):
    spec = load_spec(_write(tmp_path, GOOD))
    fl = flights(spec)
    assert len(fl) == 2 * 2 * 2 * 2 * 3 * 3             # vehicles x wind x turb x speed x failures x seeds
    assert len({f.flight_id for f in fl}) == len(fl) and len({f.seed for f in fl}) == len(fl)
    assert len({f.cell for f in fl}) == len(fl) // 3
    drawn = [f.wind_dir_deg for f in fl if f.wind_speed_m_s > 0]
    assert all(0 <= d <= 360 for d in drawn) and len(set(drawn)) == len(drawn)
    assert all(f.wind_dir_deg == 0.0 for f in fl if f.wind_speed_m_s == 0)
    gps = [f for f in fl if f.failure == "gps"]
    assert all(f.set_at[0][1] == "SIM_GPS_DISABLE" and 10 <= f.set_at[0][0] <= 20 for f in gps)
    assert all(f.fail_motor == (1, 25.0) for f in fl if f.failure == "motor")


def test_seeds_are_deterministic_and_stable_when_the_grid_grows(tmp_path):
    a = flights(load_spec(_write(tmp_path, GOOD)))
    b = flights(load_spec(_write(tmp_path, GOOD)))
    assert a == b and fingerprint(a) == fingerprint(b)
    other_seed = flights(load_spec(_write(tmp_path, GOOD.replace("seed = 7", "seed = 8"))))
    assert not {f.seed for f in a} & {f.seed for f in other_seed}
    grown = flights(load_spec(_write(tmp_path, GOOD.replace("[0, 6]", "[0, 6, 9]"))))
    by_id = {f.flight_id: f for f in grown}
    same = [replace(by_id[f.flight_id], flight_index=f.flight_index) == f for f in a]
    assert all(same)                                      # the old cells' flights are unchanged
    assert len(grown) == len(a) * 3 // 2


def test_the_rerun_command_carries_every_condition(tmp_path):
    fl = flights(load_spec(_write(tmp_path, GOOD)))
    f = next(f for f in fl if f.failure == "gps" and f.wind_speed_m_s > 0 and f.turbulence == "light")
    cmd = f.command(cwd=str(tmp_path))
    for part in (f"--vehicle {f.vehicle}", f"--seed {f.seed}", f"--wind 6.0,{f.wind_dir_deg!r}",
                 "--turbulence light", f"--param WPNAV_SPEED={dict(f.params)['WPNAV_SPEED']!r}",
                 f"--set-at {f.set_at[0][0]!r}:SIM_GPS_DISABLE=1.0", str(MISSIONS / "square.waypoints")):
        assert part in cmd
    assert "--fail-motor 1@25.0" in next(x for x in fl if x.failure == "motor").command()


@pytest.mark.parametrize("old, new, needle, words", [
    ("vehicles = [", "vehicels = [", "vehicels", "unknown key 'vehicels'; did you mean 'vehicles'"),
    ("turbulence = [", "turbulance = [", "turbulance", "did you mean 'turbulence'"),
    ('"quad-x", "hexa-x"', '"quad-x", "hexa-z"', "vehicles", "vehicle 'hexa-z'"),
    ("square.waypoints", "nosuch.waypoints", "missions", "mission file"),
    ("wind_speed_m_s = [0, 6]", "wind_speed_m_s = [0, 80]", "wind_speed_m_s", "80 is impossible"),
    ("{min = 0, max = 360}", "{min = 300, max = 30}", "wind_dir_deg", "min 300 > max 30"),
    ("seeds = 3", "seeds = 0", "seeds", "impossible"),
    ('"1@25"', '"7@25"', "fail_motor", "7 is impossible: expected 1 to 4"),
    ("WPNAV_SPEED = [500", "WPNAV_SPEEED = [500", "WPNAV_SPEEED", "unknown parameter 'WPNAV_SPEEED'"),
    ('"landing_error_m < 1.5"', '"landing_eror_m < 1.5"', "landing_eror_m", "did you mean 'landing_error_m'"),
    ('"landing_error_m < 1.5"', "\"__import__('os').system('true')\"", "__import__", "only abs(), min() and max()"),
    ('"landing_error_m < 1.5"', '"landing_error_m.real < 1"', ".real", "Attribute is not allowed"),
    ('"landing_error_m < 1.5"', '"landing_error_m <"', "landing_error_m <", "is not an expression"),
])
def test_a_bad_spec_fails_naming_the_line(tmp_path, old, new, needle, words):
    assert old in GOOD
    text = GOOD.replace(old, new, 1)
    message = _error(tmp_path, text)
    assert words in message
    assert re.match(rf".*spec\.toml:{_line_of(text, needle)}: ", message), message


def test_invalid_toml_names_its_line(tmp_path):
    message = _error(tmp_path, GOOD.replace("seeds = 3", "seeds = = 3"))
    assert "not valid TOML" in message and "line 4" in message


def test_no_flight_flies_for_a_bad_spec(tmp_path):
    from tests.recordings import run_cli
    path = _write(tmp_path, GOOD.replace("seeds = 3", "seedz = 3"))
    proc = run_cli("campaign", str(path), "--out", str(tmp_path / "out"))
    assert proc.returncode == 2 and f"{path}:4: campaign.seedz: unknown key" in proc.stderr
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize("text, row, expected", [
    ("landing_error_m < 1.5", {"landing_error_m": 1.2}, True),
    ("landing_error_m < 1.5", {"landing_error_m": None}, False),          # never landed: fails
    ('exit == "completed" and max_tilt_deg < 35', {"exit": "completed", "max_tilt_deg": 40.0}, False),
    ('exit in ("completed", "timeout")', {"exit": "timeout"}, True),
    ("0 < energy_wh / flight_time_s * 3600 < 400", {"energy_wh": 3.0, "flight_time_s": 40.0}, True),
    ("abs(landing_n_m) < 1 or not ok", {"landing_n_m": -2.0, "ok": False}, True),
    ("energy_wh / flight_time_s > 0", {"energy_wh": 1.0, "flight_time_s": 0.0}, False),   # 1/0: fails
])
def test_criteria_evaluate_safely(text, row, expected):
    assert compile_criterion("c", text, set(COLUMNS)).holds(row) is expected


@pytest.mark.parametrize("name", ["example.toml", "failures.toml"])
def test_the_shipped_campaigns_are_valid(name):
    from tests.paths import ROOT
    spec = load_spec(ROOT / "campaigns" / name)
    fl = flights(spec)
    assert all(Path(f.mission_path).is_file() for f in fl)
    if name == "example.toml":
        assert len(fl) >= 200 and len(spec.vehicles) == 3 and len(spec.missions) == 2
