"""Survey numbers from photos: lines, along/across-track spacing, footprint overlap."""
import numpy as np
import pytest

from tools.logs.photos import lines_of, overlap, survey


def photo(n: float, e: float, half_n: float = 15.0, half_e: float = 20.0) -> dict:
    corners = [[n - half_n, e - half_e], [n - half_n, e + half_e], [n + half_n, e + half_e], [n + half_n, e - half_e]]
    return {"true_position_ned_m": [n, e, -40.0], "footprint_ne_m": corners, "true_latitude_deg": -35.0,
            "true_longitude_deg": 149.0, "true_altitude_m": 600.0,
            "estimate": {"lat": -35.0, "lon": 149.0, "alt_msl": 600.5}}


def test_a_lawnmower_grid():
    # three lines 25 m apart, photos 10 m apart along them, flown back and forth
    photos = [photo(n, 0.0) for n in range(0, 60, 10)] + [photo(n, 25.0) for n in range(50, -10, -10)] + \
             [photo(n, 50.0) for n in range(0, 60, 10)]
    s = survey(photos)
    assert s["count"] == 18 and s["lines"] == 3
    assert s["along_track_m"]["median"] == pytest.approx(10.0) and s["along_track_m"]["n"] == 15
    assert s["across_track_m"]["median"] == pytest.approx(25.0)
    assert s["frontal_overlap"]["median"] == pytest.approx(1 - 10 / 30)      # 30 m footprints along track
    assert s["side_overlap"]["median"] == pytest.approx(1 - 25 / 40)         # 40 m across
    assert s["geotag_error_m"]["max"] == pytest.approx(0.5)


def test_overlap_of_convex_footprints_and_lines():
    a = np.array([[0, 0], [0, 10], [10, 10], [10, 0]], float)
    assert overlap(a, a + [5, 0]) == pytest.approx(0.5)
    assert overlap(a, a + [5, 5]) == pytest.approx(0.25)
    assert overlap(a, a + [20, 0]) == 0.0
    pts = np.array([[0, 0], [10, 0], [20, 0], [20, 10], [20, 20], [20, 30]], float)
    assert lines_of(pts) == [[0, 1, 2], [2, 3, 4, 5]]
    assert survey([])["count"] == 0
