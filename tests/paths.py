"""Where the repository's shipped files are, for tests at any depth."""
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
MISSIONS = ROOT / "missions"
SQUARE = MISSIONS / "square.waypoints"
