"""Each compiled kernel compiles once: a call from another kernel with a literal constant
argument (``f(e, 3)``, a module constant such as ``E_V``) makes numba compile a separate
specialization for that value -- the navigation filter's scalar fusion was compiled nine
times that way, a fifth of a cold start.  Pass ``np.int64(...)`` instead."""
import re
import sys

from autopilot import Mode
from sitl.simulation import Simulation

PACKAGES = ("autopilot", "vehicles", "sitl")


def _kernels():
    for name, module in list(sys.modules.items()):
        if name.split(".")[0] not in PACKAGES:
            continue
        for attr in vars(module).values():
            py_func = getattr(attr, "py_func", None)
            if py_func is not None and hasattr(attr, "signatures") and py_func.__module__ == name:
                yield f"{name}.{py_func.__qualname__}", attr.signatures


def test_no_kernel_is_specialised_on_a_literal_argument():
    sim = Simulation(vehicle="hexa-x", seed=1)
    assert sim.wait_ready(60.0)
    ap = sim.autopilot
    assert ap.set_mode(Mode.GUIDED).ok and ap.arm().ok and ap.takeoff(5.0).ok
    sim.run_for(8.0)
    literal = {name: [str(s) for s in sigs if re.search(r"Literal\[|omitted\(", str(s))]
               for name, sigs in _kernels()}
    assert not {k: v for k, v in literal.items() if v}
