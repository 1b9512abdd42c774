"""tools.bench.ekf measures the navigation filter's pieces (no timing asserted: speed is
measured by benchmarks, not tests) -- here only that each piece really runs the filter:
the fusions change the covariance they update, the replay reaches the end of its rows."""
import numpy as np

from tools.bench import ekf as bench


def test_the_filter_benchmark_measures_real_work():
    w0, g, rows = bench.hover_inputs("quad-x", seconds=0.5)
    assert len(rows) == 200 and w0[0]["gps_origin"] == 1
    for loop, args in ((bench._gps_loop, ()), (bench._height_loop, ()), (bench._mag_loop, ())):
        w = w0.copy()
        loop(w, *args, 3)
        assert not np.array_equal(w[0]["P"], w0[0]["P"]), loop.__name__     # it fused
    w = w0.copy()
    bench._predict_loop(w, g, 3)
    assert np.trace(w[0]["P"]) > np.trace(w0[0]["P"])                        # prediction adds uncertainty
    w = w0.copy()
    bench._replay(w, g, rows, len(rows))
    assert np.isfinite(w[0]["P"]).all() and not np.array_equal(w[0]["pos"], w0[0]["pos"])
    r = bench.main(["--calls", "50", "--json"])
    assert r == 0
