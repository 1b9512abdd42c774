"""Each compiled kernel compiles once: a call from another kernel with a literal constant
argument (``f(e, 3)``, a module constant such as ``E_V``) or with a defaulted argument left
out makes numba compile a separate specialization for that value -- the navigation filter's
scalar fusion was compiled nine times that way, a fifth of a cold start.  Pass
``np.int64(...)`` instead.

The scenario runs in a fresh interpreter: calls a test makes from Python (with a literal or
an omitted argument) would otherwise add specializations the simulator never asked for."""
import json
import subprocess
import sys

SCENARIO = r'''
import json, re, sys, tempfile, pathlib
from sitl.fly import fly
from sitl.missionfile import load_mission
from sitl.recording import Recorder
from sitl.simulation import SimConfig
from tests.paths import SQUARE
from tools.logs.reader import FlightLog

path = pathlib.Path(tempfile.mkdtemp()) / "k.mcap"
with Recorder.to_file(path, telemetry=True, background=False) as rec:
    fly(load_mission(SQUARE), SimConfig(vehicle="hexa-x", seed=1), timeout_s=45.0, recorder=rec)
log = FlightLog(path)
log.table("/truth"); log.table("/estimate")
found = {}
for name, module in list(sys.modules.items()):
    if name.split(".")[0] not in ("autopilot", "vehicles", "sitl", "tools"):
        continue
    for attr in vars(module).values():
        py_func = getattr(attr, "py_func", None)
        if py_func is not None and hasattr(attr, "signatures") and py_func.__module__ == name:
            bad = [str(s) for s in attr.signatures if re.search(r"Literal\[|omitted\(", str(s))]
            found[f"{name}.{py_func.__qualname__}"] = bad
print(json.dumps(found))
'''


def test_no_kernel_is_specialised_on_a_literal_argument():
    out = subprocess.run([sys.executable, "-c", SCENARIO], capture_output=True, text=True, timeout=600)
    assert out.returncode == 0, out.stderr[-3000:]
    found = json.loads(out.stdout.strip().splitlines()[-1])
    assert len(found) > 50, "the scenario should have compiled the simulator's kernels"
    assert not {k: v for k, v in found.items() if v}
