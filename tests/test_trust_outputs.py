"""Issue 23, campaign and ensemble folders: damaged resume state and output that cannot be written.

Findings of the issue-23 run (tracebacks on main): a truncated campaign ``state.json`` on ``--resume``;
campaign output on a full or read-only file system; ensemble output on a full disk. A full disk is a
file size limit here (RLIMIT_FSIZE in the child: a write past it fails with EFBIG, as one past the free
space fails with ENOSPC), which needs no root and no special file system. Real runs throughout: the
smallest campaign (tests/data/campaign/tiny.toml, one 1.2 h straight goto) and a 3-member Simple
Simulator ensemble on a real LocalCluster.
"""

from __future__ import annotations

import json
import os
import resource
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from simstack.cli import main

REPO = Path(__file__).resolve().parents[1]
CAMPAIGN = REPO / "tests" / "data" / "campaign"
ENSEMBLE = REPO / "tests" / "data" / "ensemble"
SIMSTACK = [sys.executable, "-m", "simstack"]
ENV = {**os.environ, "PYTHONPATH": str(REPO)}


def _limited(limit_bytes: int):
    def pre() -> None:  # Python ignores SIGXFSZ: a write past the limit fails with EFBIG
        resource.setrlimit(resource.RLIMIT_FSIZE, (limit_bytes, limit_bytes))
    return pre


def _simstack(args: list[str], cwd: Path, limit: int | None = None) -> subprocess.CompletedProcess:
    """``simstack ARGS`` in ``cwd``; with ``limit`` no file can grow past that many bytes. The limited child
    runs uncompiled (SIMSTACK_NO_NUMBA=1): numba's own machine-code cache, on a machine where it is cold,
    would hit the same limit in the compiler instead of in the output this test is about."""
    env = {**ENV, "SIMSTACK_NO_NUMBA": "1"} if limit else ENV
    return subprocess.run(SIMSTACK + args, cwd=cwd, env=env, capture_output=True, text=True, timeout=600,
                          preexec_fn=_limited(limit) if limit else None)


def _one_line(err: str) -> str:
    assert "Traceback" not in err, err[-3000:]
    lines = [ln for ln in err.strip().splitlines() if not ln.startswith("simstack: observer ")]
    assert len(lines) == 1, err[-3000:]
    return lines[0]


# ---------------------------------------------------------------------------
# campaign
# ---------------------------------------------------------------------------

def _campaign_files(d: Path) -> Path:
    d.mkdir(parents=True, exist_ok=True)
    for f in ("tiny.toml", "table11_small.toml"):
        shutil.copy(CAMPAIGN / f, d / f)
    return d / "tiny.toml"


@pytest.fixture(scope="module")
def tiny(tmp_path_factory) -> Path:
    """A finished tiny campaign (in-process, the real loop and Glider Simulator)."""
    d = tmp_path_factory.mktemp("tiny")
    out = d / "out"
    assert main(["campaign", str(_campaign_files(d / "src")), "--out", str(out), "--json"]) == 0
    return out


@pytest.fixture(scope="module")
def other_state(tmp_path_factory) -> str:
    """The state.json of another campaign (the same strategy, 0.04 instead of 0.05 days)."""
    d = tmp_path_factory.mktemp("other")
    src = _campaign_files(d / "src")
    src.write_text(src.read_text().replace("max_days = 0.05", "max_days = 0.04"))
    assert main(["campaign", str(src), "--out", str(d / "out")]) == 0
    return (d / "out" / "straight-goto" / "state.json").read_text()


def _damage_state(text: str, how: str, other: str) -> str:
    st = json.loads(text)
    if how == "truncated":
        return text[:200]
    if how == "empty":
        return ""
    if how == "a list":
        return json.dumps([st])
    if how == "wrong type":
        st["t_s"] = "4320"
    elif how == "missing key":
        del st["fix_x_m"]
    elif how == "legs not a list":
        st["legs"] = {"1": st["legs"][0]}
    elif how == "another campaign":
        return other
    return json.dumps(st)


@pytest.mark.parametrize("how, expect", [
    ("truncated", "not valid JSON (truncated or damaged"),
    ("empty", "empty"),
    ("a list", "holds a JSON list, not an object"),
    ("wrong type", "'t_s' is '4320', not a number"),
    ("missing key", "has no 'fix_x_m'"),
    ("legs not a list", "'legs' is {"),
    ("another campaign", "was written by another campaign"),
])
def test_a_damaged_campaign_state_is_refused_with_one_line(tiny, other_state, tmp_path, capsys, how, expect):
    """Refused, not flown again: the legs in a campaign folder are hours of flight a pilot has seen."""
    out = tmp_path / "c"
    shutil.copytree(tiny, out)
    state = out / "straight-goto" / "state.json"
    state.write_text(_damage_state(state.read_text(), how, other_state))
    (out / "report.md").unlink()
    capsys.readouterr()
    rc = main(["campaign", "--resume", str(out)])
    line = _one_line(capsys.readouterr().err)
    assert rc == 2, line
    assert f"{state}: " in line and expect in line, line
    assert f"delete {state}" in line and "without --resume" in line, line  # how to go on
    assert not (out / "report.md").exists()  # nothing went on from the damaged state


def test_a_damaged_campaign_record_or_missing_leg_is_refused(tiny, tmp_path, capsys):
    out = tmp_path / "c"
    shutil.copytree(tiny, out)
    (out / "campaign.json").write_text((tiny / "campaign.json").read_text()[:40])
    assert main(["campaign", "--resume", str(out)]) == 2
    line = _one_line(capsys.readouterr().err)
    assert f"{out / 'campaign.json'}: not valid JSON" in line and "without --resume" in line, line
    shutil.copy(tiny / "campaign.json", out / "campaign.json")
    (out / "straight-goto" / "leg01" / "flight.npz").unlink()
    assert main(["campaign", "--resume", str(out)]) == 2
    line = _one_line(capsys.readouterr().err)
    assert "leg 1 is complete in the state but" in line and "flight.npz is missing" in line, line


def test_a_deleted_state_flies_the_strategy_again_as_the_message_says(tiny, tmp_path, capsys):
    out = tmp_path / "c"
    shutil.copytree(tiny, out)
    (out / "straight-goto" / "state.json").unlink()
    capsys.readouterr()
    assert main(["campaign", "--resume", str(out), "--json"]) == 0
    again = json.loads(capsys.readouterr().out)["strategies"][0]
    ref = json.loads((tiny / "straight-goto" / "state.json").read_text())
    assert again["arrival_error_m"] == ref["arrival_error_m"] and again["surfacings"] == ref["surfacings"]


def test_campaign_folder_under_a_file_is_refused_before_flying(tmp_path, capsys):
    src = _campaign_files(tmp_path / "src")
    (tmp_path / "afile").write_text("x")
    out = tmp_path / "afile" / "out"
    assert main(["campaign", str(src), "--out", str(out)]) == 2
    line = _one_line(capsys.readouterr().err)
    assert f"campaign folder {out}: cannot create the folder" in line, line


@pytest.mark.skipif(os.geteuid() == 0, reason="root writes into a read-only (0o555) folder")
def test_campaign_folder_in_a_read_only_folder_is_refused_before_flying(tmp_path, capsys):
    src = _campaign_files(tmp_path / "src")
    ro = tmp_path / "ro"
    ro.mkdir()
    ro.chmod(0o555)
    try:
        assert main(["campaign", str(src), "--out", str(ro / "out")]) == 2
        line = _one_line(capsys.readouterr().err)
        assert f"campaign folder {ro / 'out'}: cannot create the folder (Permission denied)" in line, line
    finally:
        ro.chmod(0o755)


def test_campaign_on_a_full_disk_is_refused_before_flying(tmp_path):
    """2 kB of room: the folder probe (4 kB) fails; nothing is planned, flown or left behind."""
    src = _campaign_files(tmp_path)
    r = _simstack(["campaign", src.name, "--out", "out"], tmp_path, limit=2_000)
    line = _one_line(r.stderr)
    assert r.returncode == 2, r.stderr
    assert "campaign folder out: cannot write in the folder (File too large)" in line, line
    assert not (tmp_path / "out").exists()


def test_campaign_resume_on_a_full_disk_is_refused_before_flying(tmp_path, tiny):
    out = tmp_path / "out"
    shutil.copytree(tiny, out)
    (out / "report.md").unlink()
    r = _simstack(["campaign", "--resume", "out"], tmp_path, limit=2_000)
    line = _one_line(r.stderr)
    assert r.returncode == 2, r.stderr
    assert "campaign folder out: cannot write in the folder (File too large)" in line, line
    assert not (out / "report.md").exists()


def test_campaign_disk_full_at_the_report_keeps_the_legs_and_resume_writes_it(tmp_path, tiny):
    """100 kB per file: every leg file fits, the figure (~200 kB) does not. Exit 1 naming tracks.png and what
    is complete; --resume (room again) writes the report without flying the leg again."""
    src = _campaign_files(tmp_path)
    r = _simstack(["campaign", src.name, "--out", "out"], tmp_path, limit=100_000)
    line = _one_line(r.stderr)
    assert r.returncode == 1, r.stderr
    assert "out/tracks.png: cannot write (File too large (EFBIG))" in line, line
    assert "kept in out: straight goto: 1 leg complete (done)" in line and "--resume out" in line, line
    assert not (tmp_path / "out" / "tracks.png").exists()  # no half a figure
    npz = tmp_path / "out" / "straight-goto" / "leg01" / "flight.npz"
    mtime = npz.stat().st_mtime_ns
    r = _simstack(["campaign", "--resume", "out", "--json"], tmp_path)
    assert r.returncode == 0, r.stderr
    row = json.loads(r.stdout)["strategies"][0]
    ref = json.loads((tiny / "straight-goto" / "state.json").read_text())
    assert row["arrival_error_m"] == ref["arrival_error_m"]
    assert npz.stat().st_mtime_ns == mtime and (tmp_path / "out" / "tracks.png").stat().st_size > 100_000


def test_campaign_disk_full_during_a_leg_fails_it_and_resume_flies_it_again(tmp_path, tiny):
    """20 kB per file: the leg's Dinkum .dbd stops mid-flight. The leg is not complete (its logs are lost):
    exit 1 naming the dbd folder, 0 legs kept, no state.json half-written; --resume flies it whole."""
    src = _campaign_files(tmp_path)
    r = _simstack(["campaign", src.name, "--out", "out"], tmp_path, limit=20_000)
    line = _one_line(r.stderr)
    assert r.returncode == 1, r.stderr
    assert "out/straight-goto/leg01/dbd: cannot write" in line and "File too large" in line, line
    assert "kept in out: straight goto: 0 legs complete" in line, line
    sdir = tmp_path / "out" / "straight-goto"
    assert not (sdir / "state.json").exists() and not list(sdir.glob(".*tmp"))
    r = _simstack(["campaign", "--resume", "out", "--json"], tmp_path)
    assert r.returncode == 0, r.stderr
    ref = json.loads((tiny / "straight-goto" / "state.json").read_text())
    assert json.loads(r.stdout)["strategies"][0]["arrival_error_m"] == ref["arrival_error_m"]


# ---------------------------------------------------------------------------
# the shared writer
# ---------------------------------------------------------------------------

_ATOMIC = """
import sys
from simstack.outfiles import OutputWriteError, atomic_write_text
try:
    atomic_write_text(sys.argv[1], "new " * 5000)
except OutputWriteError as e:
    print(e)
    sys.exit(1)
"""


def test_a_state_write_that_fails_leaves_the_old_state_whole(tmp_path):
    """20 kB of new state against a 10 kB limit: the old file stays as it was, no temporary file is left."""
    p = tmp_path / "state.json"
    p.write_text('{"old": true}\n')
    r = subprocess.run([sys.executable, "-c", _ATOMIC, str(p)], env=ENV, capture_output=True, text=True,
                       timeout=60, preexec_fn=_limited(10_000))
    assert r.returncode == 1, r.stderr
    assert r.stdout.strip() == f"{p}: cannot write (File too large (EFBIG))"
    assert p.read_text() == '{"old": true}\n' and sorted(x.name for x in tmp_path.iterdir()) == ["state.json"]


# ---------------------------------------------------------------------------
# ensemble
# ---------------------------------------------------------------------------

def _ensemble_spec(d: Path) -> Path:
    d.mkdir(parents=True, exist_ok=True)
    spec = d / "e.toml"
    spec.write_text((ENSEMBLE / "short_simple.toml").read_text().replace(
        'scenario = "short_scenario.toml"', f'scenario = "{(ENSEMBLE / "short_scenario.toml").as_posix()}"'))
    return spec


def _ensemble(out: str, *extra: str) -> list[str]:
    return ["ensemble", "e.toml", "--out", out, "--members", "3", "--workers", "1", "--no-figures", *extra]


def test_ensemble_on_a_full_disk_is_refused_before_flying(tmp_path):
    _ensemble_spec(tmp_path)
    r = _simstack(_ensemble("out"), tmp_path, limit=2_000)
    line = _one_line(r.stderr)
    assert r.returncode == 2, r.stderr
    assert "--out out: cannot write in the folder (File too large)" in line, line
    assert not (tmp_path / "out").exists()


def test_ensemble_disk_full_at_the_dataset_keeps_the_members_and_resume_mends_damage(tmp_path):
    """20 kB per file: plan and members fit, the Dataset (~35 kB) does not: exit 1 naming it, 3 of 3 members
    kept. Then two member files and plan.json are damaged by hand; --resume flies those two members (and
    plans) again, says so, reuses the third, and writes the Dataset."""
    import xarray as xr

    _ensemble_spec(tmp_path)
    r = _simstack(_ensemble("out"), tmp_path, limit=20_000)
    line = _one_line("\n".join(ln for ln in r.stderr.splitlines() if not ln.startswith("ensemble")))
    assert r.returncode == 1, r.stderr
    assert "out/ensemble.nc: cannot write (File too large (EFBIG))" in line, line
    assert "kept in out/members: 3 of 3 members complete" in line, line
    out = tmp_path / "out"
    assert sorted(p.name for p in out.iterdir()) == ["members", "plan.json", "spec.toml"]  # no half a Dataset
    m1, m2 = out / "members" / "m000001.json", out / "members" / "m000002.json"
    rec = json.loads(m1.read_text())
    rec["result"]["end_x_m"] = "39979.6"
    m1.write_text(json.dumps(rec))
    m2.write_text(m2.read_text()[:50])
    plan = json.loads((out / "plan.json").read_text())
    plan["shared"]["v_dr_mps"] = "fast"
    (out / "plan.json").write_text(json.dumps(plan))
    r = _simstack(_ensemble("out", "--resume", "--json"), tmp_path)
    assert r.returncode == 0 and "Traceback" not in r.stderr, r.stderr[-3000:]
    s = json.loads(r.stdout)
    assert (s["computed"], s["reused"], s["completed"]) == (2, 1, 3)
    assert "plan.json: damaged" in r.stderr and "planned again" in r.stderr
    assert ("2 damaged member files in out/members, flown again: m000001.json: result 'end_x_m' is '39979.6', "
            "not a number; m000002.json: not valid JSON") in r.stderr
    with xr.open_dataset(out / "ensemble.nc") as ds:
        assert list(ds["completed"].values) == [1, 1, 1]
        assert json.loads(m1.read_text())["result"]["end_x_m"] == float(ds["end_x_m"].values[1])


def test_ensemble_member_that_cannot_be_written_ends_the_run_with_what_is_kept(tmp_path):
    """A member's file cannot be written (here: a folder holds its name): exit 1 naming that file and the
    members complete on disk, the cluster shut down, no Dataset."""
    _ensemble_spec(tmp_path)
    blocked = tmp_path / "out" / "members" / "m000001.json"
    (blocked / "x").mkdir(parents=True)
    r = _simstack(_ensemble("out"), tmp_path)
    line = _one_line("\n".join(ln for ln in r.stderr.splitlines() if not ln.startswith("ensemble")))
    assert r.returncode == 1, r.stderr
    kept = sorted(p.name for p in (tmp_path / "out" / "members").glob("m*.json") if p.is_file())
    assert "m000001.json" not in kept
    assert f"out/members/m000001.json: cannot write (" in line, line
    assert f"kept in out/members: {len(kept)} of 3 members complete" in line, line
    assert not (tmp_path / "out" / "ensemble.nc").exists()
