"""Small campaign specs for the campaign tests (a few short flights each)."""
from pathlib import Path

# a short hop: take off to 3 m, 10 m north, land there (~18 s armed; the square takes 42)
HOP = """QGC WPL 110
0\t1\t0\t16\t0\t0\t0\t0\t-35.363261\t149.165230\t584.0\t1
1\t0\t3\t22\t0\t0\t0\t0\t0\t0\t3.0\t1
2\t0\t3\t16\t0\t0\t0\t0\t-35.36317117\t149.165230\t3.0\t1
3\t0\t3\t21\t0\t0\t0\t0\t-35.36317117\t149.165230\t0.0\t1
"""


def small_spec(tmp_path: Path, seeds: int = 2, winds=(0, 8), extra: str = "", criteria: str = "",
               name: str = "small", wall_timeout_s: float = 120.0) -> Path:
    """quad-x on a short hop, ``len(winds) x seeds`` flights."""
    mission = tmp_path / "hop.waypoints"
    mission.write_text(HOP)
    path = tmp_path / f"{name}.toml"
    path.write_text(f"""\
[campaign]
name = "{name}"
seed = 3
seeds = {seeds}
vehicles = ["quad-x"]
missions = ["hop.waypoints"]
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
    skip = {"wall_s", "cpu_s", "worker", "log", "command", "flight_index"}
    return {r["flight_id"]: {k: v for k, v in r.items() if k not in skip} for r in rows}


def skyloop(capsys, *args: str) -> tuple[int, str, str]:
    """``skyloop ARGS`` in this process -- the command line's parser, handler and exit
    status without a new interpreter's imports and kernel loading (``tests.recordings.run_cli``
    where the process itself matters: signals, SIGKILL); exit status, stdout, stderr."""
    from skyloop.cli import _main
    capsys.readouterr()
    code = _main(list(args))
    out, err = capsys.readouterr()
    return code, out, err
