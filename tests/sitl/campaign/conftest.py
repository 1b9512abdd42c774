"""One small campaign flown once per test session and read by the campaign tests that
only look at its rows or its output directory."""
from dataclasses import dataclass
from pathlib import Path

import pytest

from sitl.campaign import run
from tests.sitl.campaign.helpers import small_spec


@dataclass
class SmallCampaign:
    spec: Path                  # small_spec(seeds=1): quad-x, a hop in 0 and 8 m/s wind
    out: Path
    rows: list[dict]


@pytest.fixture(scope="session")
def small_campaign(tmp_path_factory) -> SmallCampaign:
    """Two flights (calm and 8 m/s) on 2 local workers -- each its own task."""
    tmp = tmp_path_factory.mktemp("small")
    spec = small_spec(tmp, seeds=1)
    return SmallCampaign(spec, tmp / "out", run(spec, tmp / "out", workers=2).to_pylist())
