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


def test_user_facing_text_names_the_source_documents_not_seed_numbers():
    """'seed 004' means nothing to a user (and reads like --seed): the README, every
    --help and `skyloop vehicles` name the documents, which the README's References list."""
    import re
    from skyloop.cli import COMMANDS
    seed = re.compile(r"\bseeds?\s*0\d\d|\bseed\s*\d{3}'s|\bthe seeds?'", re.I)
    texts = [(ROOT / "README.md").read_text()]
    for name in COMMANDS:
        texts.append(subprocess.run([sys.executable, "-m", "skyloop", name, "--help"], capture_output=True,
                                    text=True, cwd=ROOT, timeout=120).stdout)
    for args in (["vehicles"], ["vehicles", "--json"]):
        texts.append(subprocess.run([sys.executable, "-m", "skyloop", *args], capture_output=True, text=True,
                                    cwd=ROOT, timeout=120).stdout)
    for path in (ROOT / "vehicles" / "data").glob("*.toml"):
        texts.append(path.read_text())
    found = [m.group(0) for t in texts for m in seed.finditer(t)]
    assert found == []
    readme = texts[0]
    refs = readme[readme.index("## References"):]
    for title in ("ASEN 3128", "The Equations of Motion", "Y-6 UAV", "Hexacopter in the Inertial Frame",
                  "State Variable Model Design"):
        assert title.lower() in refs.lower(), title
