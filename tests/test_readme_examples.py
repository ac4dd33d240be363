"""Every example in README.md runs as written, from a folder that is not the repository.

The examples are parsed from the README's fenced ``sh`` and ``python`` blocks
(never copied here), so an edit to the README is tested. They run in order in
one empty temporary folder (a later example uses the files an earlier one
wrote, as a reader following the README would), with the installed
``simstack`` command of this venv. What is not run, and why:

- the set-up steps (``python3 -m venv``, ``. .venv/bin/activate``, ``pip
  install``) -- the package is installed already -- and ``python -m pytest``
  (this suite);
- ``docker ...``: there is no Docker engine on the CI machine.

Three rewrites, to keep the suite fast and private: ``--rate R`` of
``simstack replay`` becomes ``--rate max`` (the pacing is tested in
``tests/test_replay.py``); ``--foxglove [HOST:PORT]`` serves on a free
loopback port (``tests/test_foxglove.py`` tests the view with a client); and
the Python example that talks to ``simstack serve`` on
``tcp/127.0.0.1:7447`` talks to one this test starts on a free loopback port
instead.
"""

from __future__ import annotations

import os
import re
import shlex
import socket
import subprocess
import sys
from pathlib import Path

import pytest

from simstack.textio import read_text, split_lines

README = Path(__file__).resolve().parents[1] / "README.md"
SKIP_PREFIXES = ("python3 -m venv", ". .venv/bin/activate", "pip install", "python -m pytest", "docker ")

pytestmark = pytest.mark.slow


def readme_blocks(text: str) -> list[tuple[int, str, str]]:
    """(line number, language, body) of each fenced block in ``text``."""
    out, lang, start, body = [], None, 0, []
    for i, line in enumerate(split_lines(text), 1):
        m = re.match(r"^```(\w*)\s*$", line)
        if m and lang is None:
            lang, start, body = m.group(1) or "text", i, []
        elif line.startswith("```") and lang is not None:
            out.append((start, lang, "\n".join(body)))
            lang = None
        elif lang is not None:
            body.append(line)
    return out


def shell_commands(body: str) -> list[str]:
    """The commands of an ``sh`` block: comments dropped, ``&&`` chains split, set-up steps left out."""
    cmds = []
    for line in split_lines(body):
        line = re.sub(r"\s+#\s.*$", "", line).strip()
        if not line or line.startswith("#"):
            continue
        for part in line.split("&&"):
            part = part.strip()
            if part and not part.startswith(SKIP_PREFIXES):
                cmds.append(part)
    return cmds


BLOCKS = [(n, lang, body) for n, lang, body in readme_blocks(read_text(README))
          if lang == "python" or (lang == "sh" and shell_commands(body))]


def test_readme_has_examples():
    langs = [lang for _, lang, _ in BLOCKS]
    assert langs.count("sh") >= 4 and langs.count("python") >= 2


@pytest.fixture(scope="module")
def folder(tmp_path_factory) -> Path:
    return tmp_path_factory.mktemp("readme")  # not the repository: the examples must work from anywhere


def _env() -> dict[str, str]:
    env = dict(os.environ)
    env["PATH"] = str(Path(sys.executable).parent) + os.pathsep + env.get("PATH", "")
    env.pop("PYTHONPATH", None)
    return env


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _check(res: subprocess.CompletedProcess, what: str) -> None:
    assert res.returncode == 0, f"{what}: exit {res.returncode}\n{res.stdout[-2000:]}\n{res.stderr[-3000:]}"
    assert "Traceback" not in res.stderr, f"{what}:\n{res.stderr[-3000:]}"


@pytest.mark.parametrize("line,lang,body", BLOCKS, ids=[f"README.md:{n}-{lang}" for n, lang, _ in BLOCKS])
def test_readme_example(folder: Path, line: int, lang: str, body: str):
    if lang == "sh":
        for cmd in shell_commands(body):
            run = re.sub(r"--rate\s+\S+", "--rate max", cmd) if cmd.startswith("simstack replay") else cmd
            run = re.sub(r"--foxglove(\s+[\w.:]*\d)?(?=\s|$)", f"--foxglove 127.0.0.1:{_free_port()}", run)
            assert shlex.split(run)[0] == "simstack", f"README.md:{line}: unexpected command {cmd!r}"
            res = subprocess.run(["bash", "-c", run], cwd=folder, env=_env(), capture_output=True, text=True,
                                 timeout=300)
            _check(res, f"README.md:{line}: {cmd}")
        return
    service = None
    code = body
    try:
        if "serve.submit" in body:
            port = _free_port()
            code = body.replace("tcp/127.0.0.1:7447", f"tcp/127.0.0.1:{port}")
            service = subprocess.Popen(
                [sys.executable, "-m", "simstack", "serve", "--listen", f"tcp/127.0.0.1:{port}",
                 "--logs", str(folder / "logs" / "serve")],
                cwd=folder, env=_env(), stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
            first = service.stderr.readline()  # "simstack serve: listening on ...": up before the example asks
            assert "listening on" in first, first + service.stderr.read()
        res = subprocess.run([sys.executable, "-c", code], cwd=folder, env=_env(), capture_output=True, text=True,
                             timeout=300)
        _check(res, f"README.md:{line}: python block")
        if service is not None:
            assert res.stdout.split("\n")[0].startswith("True r1")
    finally:
        if service is not None:
            service.terminate()
            _, err = service.communicate(timeout=300)  # a ceiling: the service gives a closing run up to 120 s
            # one log line per submit and per end
            assert re.search(r"submit r1: nsb3-r1 \(8 mafiles\)", err), err
            assert re.search(r"end r1: nsb3-r1 (cancelled|done)", err), err
