"""The navigation filter's seed sweep, small enough for CI (the full grid is
``python -m tools.flights.estimator_sweep``): the three multirotors on the 10 m/s-leg
mission and the square in a 10 m/s wind with moderate turbulence, a wind direction per
seed -- every flight completes with the landing error, the estimate's attitude error
(rms and max) and its horizontal position error inside the issue's criteria."""
from tools.flights import estimator_sweep as sweep
from tests.paths import MISSIONS


def test_small_sweep_every_flight_within_the_filter_criteria():
    cases = (sweep.cases(["quad-x", "hexa-x", "y6"], [MISSIONS / "fast_legs.waypoints"], [10.0], ["moderate"], 1, 3)
             + sweep.cases(["quad-x"], [MISSIONS / "square.waypoints"], [10.0], ["moderate"], 2, 5))
    rows = sweep.run(cases, workers=1)
    assert len(rows) == 5
    assert [r["failed"] for r in rows] == [[]] * 5, [(r["command"], r["failed"]) for r in rows]
    s = sweep.summarise(rows)
    assert s["failed"] == 0 and s["attitude_rms_deg"]["max"] < 1.5 and s["horizontal_max_m"]["max"] < 2.5
