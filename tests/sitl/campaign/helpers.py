"""Small campaign specs for the campaign tests (a few flights each)."""
from pathlib import Path

from tests.paths import MISSIONS


def small_spec(tmp_path: Path, seeds: int = 2, winds=(0, 8), extra: str = "", criteria: str = "",
               name: str = "small", wall_timeout_s: float = 120.0) -> Path:
    """quad-x on the square mission, ``len(winds) x seeds`` flights."""
    path = tmp_path / f"{name}.toml"
    path.write_text(f"""\
[campaign]
name = "{name}"
seed = 3
seeds = {seeds}
vehicles = ["quad-x"]
missions = ["{MISSIONS}/square.waypoints"]
wall_timeout_s = {wall_timeout_s}

[conditions]
wind_speed_m_s = {list(winds)}
wind_dir_deg = {{min = 0, max = 360}}
{extra}
[criteria]
completed = 'exit == "completed"'
{criteria or 'landing = "landing_error_m < 1.5"'}
""")
    return path


def metrics(rows: list[dict]) -> dict:
    """Per flight id, every column that the flight itself decides (not wall time, worker
    or where its log went)."""
    skip = {"wall_s", "worker", "log", "command", "flight_index"}
    return {r["flight_id"]: {k: v for k, v in r.items() if k not in skip} for r in rows}
