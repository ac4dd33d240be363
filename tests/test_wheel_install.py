"""The README's examples from a wheel, not from the checkout (issue 24).

Why: ``pip install .`` (not ``-e``) puts simstack in site-packages, where the
repository's ``missions/`` and ``tests/data/`` do not exist; the README's
commands name them. This test builds the wheel (``pip wheel --no-deps``, no
build isolation: no network), installs it with ``--no-index --no-deps`` into a
fresh venv that sees this venv's dependencies through a ``.pth`` line (not its
``.pth`` files: the editable install of the checkout stays out), checks that
``simstack`` is imported from that venv, and runs from an empty folder the
README's shell commands that name a shipped file (``missions/...``,
``tests/data/...``), in the README's order, and those of its command table.
Left out: ``--foxglove`` runs (a live server; ``tests/test_readme_examples.py``
runs them from the checkout), and the campaign and ensemble runs (minutes:
their specs, and the scenarios they name, are loaded from the wheel instead).
"""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import sys
from importlib.metadata import version
from pathlib import Path

import pytest

from simstack.textio import read_text
from test_readme_examples import readme_blocks, shell_commands

REPO = Path(__file__).resolve().parents[1]
SOURCES = ("pyproject.toml", "setup.py", "MANIFEST.in", "README.md", "simstack", "drivers", "missions",
           "tests/data/currents")

pytestmark = pytest.mark.slow


def readme_shipped_commands(text: str) -> list[str]:
    """The README's commands that name a shipped file: its ``sh`` blocks, then its command table."""
    cmds = [c for _, lang, body in readme_blocks(text) if lang == "sh" for c in shell_commands(body)]
    cmds += re.findall(r"^\| `(simstack [^`]+)` \|", text, flags=re.M)
    return [c for c in cmds if re.search(r"(^|\s)(missions|tests/data)/", c) and "--foxglove" not in c]


def _long(cmd: str) -> bool:
    return cmd.startswith(("simstack campaign ", "simstack ensemble "))


def _setuptools_builds_wheels() -> bool:
    major = int(version("setuptools").split(".")[0])
    return major >= 77  # PEP 639 ``license = "MIT"`` and a built-in bdist_wheel


@pytest.fixture(scope="module")
def installed(tmp_path_factory) -> Path:
    """A venv with only the wheel of this checkout installed in it; returns its ``bin``."""
    if not _setuptools_builds_wheels():
        pytest.skip(f"setuptools {version('setuptools')} cannot build this wheel offline: pip install -e '.[test]'")
    tmp = tmp_path_factory.mktemp("wheel")
    src = tmp / "src"
    for rel in SOURCES:  # a copy: the build writes build/ and *.egg-info beside its sources
        s, d = REPO / rel, src / rel
        if s.is_dir():
            shutil.copytree(s, d, ignore=shutil.ignore_patterns("__pycache__", "*.pyc"))
        else:
            d.parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(s, d)
    env = _env(None)
    subprocess.run([sys.executable, "-m", "pip", "wheel", "-q", "--no-deps", "--no-build-isolation", "-w",
                    str(tmp / "dist"), str(src)], check=True, env=env, capture_output=True)
    (wheel,) = (tmp / "dist").glob("simstack-*.whl")
    venv = tmp / "venv"
    subprocess.run([sys.executable, "-m", "venv", "--without-pip", str(venv)], check=True)
    site = Path(subprocess.run([venv / "bin" / "python", "-c", "import sysconfig; print(sysconfig.get_paths()"
                                "['purelib'])"], check=True, capture_output=True, text=True).stdout.strip())
    deps = [p for p in sys.path if Path(p).name in ("site-packages", "dist-packages")]  # this venv's, not the checkout
    (site / "test-deps.pth").write_text("".join(p + "\n" for p in deps), encoding="utf-8")
    subprocess.run([sys.executable, "-m", "pip", "--python", str(venv / "bin" / "python"), "install", "-q",
                    "--no-index", "--no-deps", str(wheel)], check=True, env=env, capture_output=True)
    return venv / "bin"


def _env(bin_dir: Path | None) -> dict[str, str]:
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "VIRTUAL_ENV")}
    if bin_dir is not None:
        env["PATH"] = str(bin_dir) + os.pathsep + env.get("PATH", "")
        env["NUMBA_CACHE_DIR"] = str(bin_dir.parent / "numba-cache")
    return env


def test_the_readme_names_shipped_files():
    cmds = readme_shipped_commands(read_text(REPO / "README.md"))
    assert any(c.startswith("simstack plan missions/") for c in cmds)
    assert any("tests/data/currents/" in c for c in cmds) and len(cmds) >= 6


def test_the_wheel_runs_the_readme_examples(installed: Path, tmp_path: Path):
    env = _env(installed)
    where = subprocess.run(["python", "-c", "import simstack, simstack.resources as r; print(simstack.__file__); "
                            "print(r.shipped('missions/comet'))"],
                           cwd=tmp_path, env=env, capture_output=True, text=True, check=True).stdout.split("\n")
    venv = str(installed.parent)
    assert where[0].startswith(venv), f"simstack imported from {where[0]}, not the installed wheel"
    assert where[1].startswith(venv) and Path(where[1], "missions", "nsb3.mi").is_file()
    cmds = readme_shipped_commands(read_text(REPO / "README.md"))
    specs = [c.split()[2] for c in cmds if _long(c)]
    load = ("from simstack.campaign.config import load_campaign; from simstack.ensemble.spec import load_spec; "
            "from simstack.resources import shipped; import sys; "
            "[(load_campaign if 'campaign' in s else load_spec)(shipped(s)) for s in sys.argv[1:]]")
    subprocess.run(["python", "-c", load, *specs], cwd=tmp_path, env=env, check=True, capture_output=True)
    for cmd in (c for c in cmds if not _long(c)):
        res = subprocess.run(["bash", "-c", cmd], cwd=tmp_path, env=env, capture_output=True, text=True,
                             timeout=300)
        assert res.returncode == 0 and "Traceback" not in res.stderr, \
            f"{cmd}: exit {res.returncode}\n{res.stdout[-1500:]}\n{res.stderr[-2000:]}"
    assert (tmp_path / "logs" / "hatteras" / "dr_list.csv").is_file()
    assert list((tmp_path / "logs" / "run" / "dbd").glob("*.dbd"))
