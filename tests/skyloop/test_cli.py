"""The command line at the top: `skyloop` and `python -m skyloop` are the same program, and
`--help` stays fast by loading no subcommand's module (no numpy, numba, scipy, pymavlink)."""
import subprocess
import sys

from tests.paths import ROOT

HEAVY = ("numpy", "numba", "scipy", "control", "pymavlink", "matplotlib", "sitl", "tools",
         "vehicles", "autopilot")


def test_help_loads_no_subcommand_module():
    code = ("import sys\nfrom skyloop.cli import main\n"
            "try:\n    main(['--help'])\nexcept SystemExit:\n    pass\n"
            f"print('LOADED', sorted({{m.split('.')[0] for m in sys.modules}} & set({HEAVY!r})))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT,
                         timeout=60, check=True).stdout
    assert "usage: skyloop" in out
    assert out.strip().splitlines()[-1] == "LOADED []"


def test_python_m_skyloop_is_the_command_line():
    out = subprocess.run([sys.executable, "-m", "skyloop", "--version"], capture_output=True,
                         text=True, cwd=ROOT, timeout=60)
    assert out.returncode == 0 and out.stdout.startswith("skyloop ")
    bad = subprocess.run([sys.executable, "-m", "skyloop", "nosuchcommand"], capture_output=True,
                         text=True, cwd=ROOT, timeout=60)
    assert bad.returncode == 2 and "invalid choice" in bad.stderr
