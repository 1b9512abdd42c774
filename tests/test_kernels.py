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

KERNELS = r'''
import sys

def kernels(packages=("autopilot", "vehicles", "sitl", "tools", "skyloop")):
    """(qualified name, numba dispatcher) of every kernel the loaded project modules define."""
    for name, module in list(sys.modules.items()):
        if name.split(".")[0] not in packages:
            continue
        for attr in vars(module).values():
            py_func = getattr(attr, "py_func", None)
            if py_func is not None and hasattr(attr, "signatures") and py_func.__module__ == name:
                yield f"{name}.{py_func.__qualname__}", attr
'''

SCENARIO = KERNELS + r'''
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
log.table("/truth"); log.table("/estimator")
found = {name: [str(s) for s in k.signatures if re.search(r"Literal\[|omitted\(", str(s))]
         for name, k in kernels()}
print(json.dumps(found))
'''


def test_no_kernel_is_specialised_on_a_literal_argument():
    out = subprocess.run([sys.executable, "-c", SCENARIO], capture_output=True, text=True, timeout=600)
    assert out.returncode == 0, out.stderr[-3000:]
    found = json.loads(out.stdout.strip().splitlines()[-1])
    assert len(found) > 50, "the scenario should have compiled the simulator's kernels"
    assert not {k: v for k, v in found.items() if v}


AFTER_WARM_UP = KERNELS + r'''
import json, pathlib, tempfile
from sitl.recording import Recorder
from sitl.server import ServerConfig, SitlServer

def signatures():
    return {name: len(k.signatures) for name, k in kernels()}

server = SitlServer(ServerConfig(default_outs=False, udp_in_port=0, tcp_port=0, speedup=0.0))
recorder = Recorder([], path=pathlib.Path(tempfile.mkdtemp()) / "run.mcap", kind="run")
recorder.attach(server.sim, command_line=["skyloop", "run"], metadata={"run": server.run_metadata()})
server.recorder = recorder                # as `skyloop run` records by default
server.warm_up()
before = signatures()
for _ in range(int(45.0 / 0.0025)):
    server.step()
after = signatures()
recorder.close({})
server.close()
print(json.dumps(sorted(k for k in after if after[k] > before.get(k, 0))))
'''


def test_nothing_compiles_after_the_boot_beacon_stops(tmp_path):
    """Every kernel the loop and its services call in the first 45 s -- past the filter's
    alignment, when the origin and home get geodetic positions -- is compiled during the
    warm-up, under the boot beacon: a kernel compiled later is seconds without an answer
    on a first run (the boot test saw 2-4 commands go unanswered)."""
    out = subprocess.run([sys.executable, "-c", AFTER_WARM_UP], capture_output=True, text=True, timeout=600,
                         cwd=tmp_path)            # the server keeps its parameters in the working directory
    assert out.returncode == 0, out.stderr[-3000:]
    assert json.loads(out.stdout.strip().splitlines()[-1]) == []
