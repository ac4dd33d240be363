"""Issue 16, logs: every target checked before the flight, never overwritten, a loss fails the run.

Findings of the issue-16 run, each exit 0 on main: ``--mcap /dev/full``,
``--dbd``/``--dba`` into a folder that cannot be written, a log lost mid-run;
two runs into one ``--dbd`` folder raced on the Dinkum mission number.
"""

from __future__ import annotations

import json
import multiprocessing as mp
import os
import resource
import subprocess
import sys
from pathlib import Path

import pytest

from simstack.cli import main
from simstack.logtargets import claim_number

REPO = Path(__file__).resolve().parents[1]
NSB3 = REPO / "missions" / "comet" / "missions" / "nsb3.mi"
RUN = ["run", str(NSB3), "--no-zenoh", "--max-hours", "0.1"]
SIMSTACK = [sys.executable, "-c", "import sys; from simstack.cli import main; sys.exit(main())"]


def _err(capsys, argv, match, code=2):
    rc = main(argv)
    err = capsys.readouterr().err.strip()
    assert rc == code and len(err.splitlines()) == 1 and match in err, (rc, err)


def test_mcap_dev_full_is_refused_before_the_flight(capsys):
    _err(capsys, RUN + ["--mcap", "/dev/full"], "MCAP log /dev/full: is not a regular file")


def test_an_existing_mcap_is_never_overwritten(tmp_path, capsys):
    p = tmp_path / "nsb3-r1.mcap"
    p.write_bytes(b"an earlier run")
    _err(capsys, RUN + ["--mcap", str(p)], "exists; simstack never overwrites a log")
    assert p.read_bytes() == b"an earlier run"


@pytest.mark.parametrize("opt", ["--dbd", "--dba"])
def test_dinkum_folder_that_cannot_be_written_is_refused_before_the_flight(tmp_path, capsys, opt):
    (tmp_path / "afile").write_text("x")
    _err(capsys, RUN + ["--no-mcap", opt, str(tmp_path / "afile" / "logs")], f"{opt} ")


def _limited(limit_bytes: int):
    def pre() -> None:
        resource.setrlimit(resource.RLIMIT_FSIZE, (limit_bytes, limit_bytes))
    return pre


@pytest.mark.parametrize("logs,limit,hours", [(["--mcap", "{d}/run.mcap"], 40_000, "3"),
                                              (["--no-mcap", "--dbd", "{d}/dbd"], 100_000, "5")])
def test_a_log_failing_mid_run_fails_the_run_with_the_reason(tmp_path, logs, limit, hours):
    """A 40-100 kB file size limit (RLIMIT_FSIZE: writes beyond it fail with EFBIG, as on a full disk)
    lets the pre-flight probe through and breaks the log a few hours into nsb3."""
    argv = [*SIMSTACK, "run", str(NSB3), "--no-zenoh", "--max-hours", hours, "--json",
            *[a.format(d=tmp_path) for a in logs]]
    p = subprocess.run(argv, capture_output=True, text=True, preexec_fn=_limited(limit), timeout=300,
                       env={**os.environ, "PYTHONPATH": str(REPO)})
    assert p.returncode == 1, p.stderr[-2000:]
    assert "Traceback" not in p.stderr
    s = json.loads(p.stdout)
    assert s["log_failures"] and any("File too large" in f for f in s["log_failures"]), s["log_failures"]


def _claim(args) -> int:
    d, barrier = args
    return claim_number([Path(d) / "dbd", Path(d) / "dba"], "comet-2026-350", 0)


def test_dinkum_mission_numbers_are_claimed_atomically(tmp_path):
    """8 processes claim at once: 8 distinct numbers (a glob-then-write scheme hands out duplicates)."""
    ctx = mp.get_context("spawn")
    with ctx.Pool(8) as pool:
        got = pool.map(_claim, [(str(tmp_path), None)] * 8)
    assert sorted(got) == list(range(8))
    assert claim_number([tmp_path / "dbd"], "comet-2026-350", 0) == 8


def test_two_runs_into_one_dbd_folder_keep_every_file(tmp_path):
    """Two identical runs at once: two mission numbers, each with the same full set of segment files
    (on main 4 of 6 such trials left 8 of 16 files; the race is timing-dependent, the claim test above
    is the deterministic one)."""
    argv = [*SIMSTACK, "run", str(NSB3), "--no-zenoh", "--no-mcap",
            "--max-hours", "0.3", "--dbd", str(tmp_path / "dbd"), "--dba", str(tmp_path / "dba")]
    env = {**os.environ, "PYTHONPATH": str(REPO)}
    procs = [subprocess.Popen(argv, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE) for _ in range(2)]
    for p in procs:
        assert p.wait(timeout=300) == 0, p.stderr.read()
    files = list((tmp_path / "dbd").glob("*.dbd")) + list((tmp_path / "dba").glob("*.dba"))
    by_number: dict[str, set[str]] = {}
    for f in files:
        _, number, segment = f.stem.rsplit("-", 2)
        by_number.setdefault(number, set()).add(f"{segment}{f.suffix}")
    assert len(by_number) == 2, sorted(f.name for f in files)
    a, b = by_number.values()
    assert a == b and len(a) >= 2, by_number
