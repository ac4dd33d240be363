"""Issue 16, the service: impostors, checks at submit, cancel at any moment, busy answers, logs kept.

Real ``simstack serve`` processes and real Zenoh sessions on loopback. Each
test is a finding of the issue-16 attack run on main: an impostor on the
router took 4 replies in 5 and every mission text; 7 of 14 bad submissions
were accepted; ``speed: 1e-4`` could not be cancelled; 140 submissions were
accepted in 0.69 s; a later run overwrote an earlier run's MCAP; run ids
restarted at r1.
"""

from __future__ import annotations

import json
import os
import shutil
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest
import zenoh

from simstack.cli import main
from simstack.telemetry import serve
from test_telemetry_support import REPO, env, free_port, wait_for

MISSION = REPO / "missions" / "comet" / "missions" / "nsb3.mi"
MAFILES = {p.name: p.read_text() for p in (REPO / "missions" / "comet" / "mafiles").glob("*.ma")}
NSB3 = MISSION.read_text()


def _start(tmp: Path, *extra: str, logs: str = "logs") -> tuple[subprocess.Popen, str]:
    ep = f"tcp/127.0.0.1:{free_port()}"
    proc = subprocess.Popen([sys.executable, "-m", "simstack", "serve", "--listen", ep, "--logs", str(tmp / logs),
                             *extra], stderr=subprocess.PIPE, env=env(), cwd=tmp)
    line = proc.stderr.readline().decode()
    assert "listening on" in line, line + proc.stderr.read().decode()[-2000:]
    # the service's stderr (its log, and its workers' and their Zenoh's warnings) is read all the time:
    # a full pipe would block the service's next log line -- and a kill that comes after it
    proc.log = []  # type: ignore[attr-defined]
    proc.drain = threading.Thread(target=lambda: proc.log.extend(ln.decode(errors="replace") for ln in proc.stderr),
                                  daemon=True)  # type: ignore[attr-defined]
    proc.drain.start()  # type: ignore[attr-defined]
    return proc, ep


def _log(proc: subprocess.Popen) -> str:
    """The service's log once it has exited."""
    proc.drain.join(60)  # type: ignore[attr-defined]
    return "".join(proc.log)  # type: ignore[attr-defined]


def _stop(proc: subprocess.Popen, within_s: float = 300.0) -> float:
    t0 = time.monotonic()
    proc.send_signal(signal.SIGTERM)
    try:
        assert proc.wait(timeout=within_s) == 0
    finally:
        if proc.poll() is None:
            proc.kill()
    return time.monotonic() - t0


def _client(ep: str, usrpwd: tuple[str, str] | None = None) -> zenoh.Session:
    c = zenoh.Config()
    c.insert_json5("mode", '"client"')
    c.insert_json5("connect/endpoints", json.dumps([ep]))
    c.insert_json5("scouting/multicast/enabled", "false")
    if usrpwd:
        c.insert_json5("transport/auth/usrpwd", json.dumps({"user": usrpwd[0], "password": usrpwd[1]}))
    return zenoh.open(c)


def _secure(tmp: Path) -> Path:
    cfg = tmp / "serve-secure.json5"
    shutil.copy(REPO / "docs" / "serve-secure.json5", cfg)
    (tmp / "users.txt").write_text("simstack-service:change-me\npilot:pilot-pw\n")
    return cfg


def _impostor(ep: str, seen: list, usrpwd=None) -> tuple[zenoh.Session, object]:
    s = _client(ep, usrpwd)

    def answer(q):
        seen.append(q.payload.to_bytes() if q.payload is not None else b"")
        q.reply(q.key_expr, json.dumps({"ok": True, "run": "r999999", "state": "queued"}).encode())

    return s, s.declare_queryable(serve.SUBMIT_KEY, answer)


def _submit_raw(session: zenoh.Session, body: dict) -> list[dict]:
    out = []
    for rep in session.get(serve.SUBMIT_KEY, payload=json.dumps(body).encode(), timeout=20):
        res = rep.ok if rep.ok is not None else rep.err
        out.append(json.loads(res.payload.to_bytes()))
    return out


def test_an_impostor_on_the_router_can_no_longer_answer_or_read_missions(tmp_path):
    """With docs/serve-secure.json5 (user/password login + access control), an impostor that logs in with a
    pilot's own credentials declares the service's submit queryable: it receives no mission and no client
    gets its reply -- 5 of 5 replies are the service's. Without the file an impostor saw every mission."""
    proc, ep = _start(tmp_path, "--config", str(_secure(tmp_path)), "--workers", "1")
    seen: list = []
    imp, q = _impostor(ep, seen, ("pilot", "pilot-pw"))
    try:
        time.sleep(0.5)
        pilot = _client(ep, ("pilot", "pilot-pw"))
        body = {"mission": NSB3, "mafiles": MAFILES, "name": "nsb3", "options": {"max_hours": 0.02, "mcap": False}}
        runs = []
        for _ in range(5):  # every reply on the wire, not only the first
            replies = _submit_raw(pilot, body)
            assert len(replies) == 1 and replies[0]["ok"] and replies[0]["run"] != "r999999", replies
            runs.append(replies[0]["run"])
        assert seen == [] and len(set(runs)) == 5
        pilot.close()
        with pytest.raises(zenoh.ZError):  # and without the password there is no session at all
            _client(ep, ("pilot", "wrong"))
        st = serve.status(connect=[ep], config=_creds(tmp_path))  # a pilot's client config file works too
        assert st["ok"] and {r["run"] for r in st["runs"]} == set(runs), st
    finally:
        q.undeclare()
        imp.close()
        _stop(proc)


def _creds(tmp: Path) -> Path:
    """A client configuration file with the pilot's credentials (as a pilot would keep it)."""
    c = tmp / "pilot.json5"
    c.write_text('{ transport: { auth: { usrpwd: { user: "pilot", password: "pilot-pw" } } } }')
    return c


def test_the_client_ignores_a_reply_from_anyone_but_its_router(tmp_path):
    """Even on an open router (no --config), serve.request() takes only the router's reply."""
    proc, ep = _start(tmp_path, "--workers", "1")
    seen: list = []
    imp, q = _impostor(ep, seen)
    try:
        time.sleep(0.5)
        for _ in range(5):
            r = serve.submit(NSB3, MAFILES, "nsb3", options={"max_hours": 0.02, "mcap": False}, connect=[ep])
            assert r["ok"] and r["run"] != "r999999", r
    finally:
        q.undeclare()
        imp.close()
        _stop(proc)


def _cli_error(capsys, argv) -> str:
    assert main(argv) == 2
    return capsys.readouterr().err.strip().split(": error: ", 1)[1]


@pytest.mark.parametrize("opts,flags", [
    ({"cycle_s": 1e308}, ["--cycle", "1e308"]),
    ({"cycle_s": 1e-9}, ["--cycle", "1e-9"]),
    ({"speed": 1e-4}, ["--speed", "1e-4"]),
    ({"field": "uniform:1e308,0"}, ["--field", "uniform:1e308,0"]),
    ({"cycle_overrun_ms": 1e308}, ["--cycle-overrun-ms", "1e308"]),
    ({"water_depth_m": 1e308}, ["--water-depth", "1e308"]),
])
def test_submissions_are_refused_exactly_when_the_cli_refuses_worded_as_it(capsys, opts, flags):
    err = _cli_error(capsys, ["run", str(MISSION), "--no-zenoh", "--no-mcap", *flags])
    body = json.dumps({"mission": NSB3, "mafiles": MAFILES, "name": "nsb3", "options": opts}).encode()
    with pytest.raises(serve.SubmissionError) as e:
        serve.validate_submission(body, 2_000_000, 240.0)
    msg = str(e.value)
    assert "Error:" not in msg and "Traceback" not in msg
    # the same words after the option's name (the service says options.cycle_s (--cycle), the CLI --cycle)
    assert err.split(": ", 1)[-1].split(": ", 1)[-1] in msg, (err, msg)


@pytest.mark.parametrize("edit,cli_words", [
    (lambda t: "sensor: u_no_such_sensor(nodim) 1\n" + t, "nsb3.mi:1: sensor: expected a sensor the glider knows"),
    (lambda t: "# truncated before the first behavior\n", "nsb3.mi:1: expected at least one 'behavior: NAME' or 'sensor:' line"),
    (lambda t: "sensor: u_cycle_time(sec) 1e9\n" + t, "nsb3.mi:1: sensor u_cycle_time: expected u_cycle_time"),
])
def test_mission_texts_the_cli_refuses_are_refused_at_submit(tmp_path, capsys, edit, cli_words):
    tree = tmp_path / "comet"
    shutil.copytree(REPO / "missions" / "comet", tree)
    mi = tree / "missions" / "nsb3.mi"
    mi.write_text(edit(NSB3))
    assert cli_words in _cli_error(capsys, ["run", str(mi), "--no-zenoh", "--no-mcap"])
    body = json.dumps({"mission": edit(NSB3), "mafiles": MAFILES, "name": "nsb3"}).encode()
    with pytest.raises(serve.SubmissionError, match="mission refused") as e:
        serve.validate_submission(body, 2_000_000, 240.0)
    assert cli_words in str(e.value), str(e.value)


def test_a_slow_run_is_cancelled_at_once_and_shutdown_is_fast(tmp_path):
    """speed 0.01 (the floor): one 4 s cycle takes 400 s of wall time. On main a worker sat in one
    time.sleep, cancel could not reach it, and shutdown waited 30 s per worker. Waited on events, with
    ceilings far below 400 s: the worker itself ends each run "cancelled" with its summary (a worker
    stuck in its sleep could only be killed, and a killed run has no summary)."""
    proc, ep = _start(tmp_path, "--workers", "2", "--grace", "3")
    try:
        slow = {"max_hours": 1, "speed": 0.01, "mcap": False}
        a = serve.submit(NSB3, MAFILES, "slow", options=slow, connect=[ep])
        b = serve.submit(NSB3, MAFILES, "slow", options=slow, connect=[ep])
        assert a["ok"] and b["ok"], (a, b)
        wait_for(lambda: (serve.status(a["run"], connect=[ep])["runs"][0]["progress"] or {}).get("cycles"), 120, 0.2)
        assert serve.cancel(a["run"], connect=[ep])["ok"]
        ra = wait_for(lambda: (lambda r: r if r["state"] != "running" else None)(
            serve.status(a["run"], connect=[ep])["runs"][0]), 120, 0.2)
        assert ra["state"] == "cancelled" and ra["error"] is None, ra
        assert ra["summary"]["end_reason"] == "cancelled" and ra["summary"]["mission_hours"] < 0.01, ra["summary"]
        wait_for(lambda: (serve.status(b["run"], connect=[ep])["runs"][0]["progress"] or {}).get("cycles"), 120, 0.2)
    finally:
        _stop(proc)
    log = _log(proc)
    # shutdown cancelled b, and b's worker ended it itself: not killed
    assert f"end {b['run']}: {b['glider']} cancelled\n" in log and "kill " not in log, log


def _pids_of_children(pid: int) -> list[int]:
    """The processes whose parent is ``pid`` (Linux /proc)."""
    out = []
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
        except (OSError, IndexError):
            continue
        if int(fields[1]) == pid:
            out.append(int(stat.parent.name))
    return out


def test_a_worker_that_does_not_answer_the_cancel_is_killed_after_the_grace(tmp_path):
    """A hung worker (SIGSTOP: it cannot read the cancel) is killed once the grace period is up; the
    run is cancelled (that is what was asked) and says it was killed."""
    proc, ep = _start(tmp_path, "--workers", "1", "--grace", "1")
    try:
        r = serve.submit(NSB3, MAFILES, "hung", options={"max_hours": 1, "speed": 0.01, "mcap": False}, connect=[ep])
        assert r["ok"], r
        wait_for(lambda: (serve.status(r["run"], connect=[ep])["runs"][0]["progress"] or {}).get("cycles"), 120, 0.2)
        (worker,) = _pids_of_children(proc.pid)
        os.kill(worker, signal.SIGSTOP)
        assert serve.cancel(r["run"], connect=[ep])["ok"]
        s = wait_for(lambda: (lambda x: x if x["state"] != "running" else None)(
            serve.status(r["run"], connect=[ep])["runs"][0]), 120, 0.2)
        assert s["state"] == "cancelled" and "killed" in s["error"] and s["summary"] is None, s
    finally:
        _stop(proc)
    assert f"kill {r['run']}: {r['glider']}: it did not answer the cancel" in _log(proc)


def test_a_worker_that_answered_the_cancel_may_take_longer_than_the_grace_to_close(tmp_path):
    """A loaded machine, made certain: the run's log writer (its sidecar) is stopped for three grace
    periods while the worker closes the log. The worker answered the cancel, so it is not killed:
    the run ends cancelled, with its summary and a complete MCAP log (on main: killed -9, "failed")."""
    from simstack.telemetry.mcaplog import read_log

    proc, ep = _start(tmp_path, "--workers", "1", "--grace", "1")
    try:
        r = serve.submit(NSB3, MAFILES, "slowclose", options={"max_hours": 1, "speed": 50}, connect=[ep])
        assert r["ok"], r
        wait_for(lambda: (serve.status(r["run"], connect=[ep])["runs"][0]["progress"] or {}).get("cycles"), 120, 0.2)
        (worker,) = _pids_of_children(proc.pid)
        sidecars = wait_for(lambda: _pids_of_children(worker), 120)
        for pid in sidecars:
            os.kill(pid, signal.SIGSTOP)
        try:
            assert serve.cancel(r["run"], connect=[ep])["ok"]
            # three grace periods of wall time at least: on main the worker is killed by now. (A sleep, but
            # one that cannot fail the fixed code however loaded the machine: nothing may happen in it.)
            time.sleep(3.0)
        finally:
            for pid in sidecars:
                os.kill(pid, signal.SIGCONT)
        s = wait_for(lambda: (lambda x: x if x["state"] != "running" else None)(
            serve.status(r["run"], connect=[ep])["runs"][0]), 120, 0.2)
        assert s["state"] == "cancelled" and s["error"] is None, s
        assert s["summary"]["end_reason"] == "cancelled"
        assert read_log(s["mcap"]).complete
    finally:
        _stop(proc)
    assert "kill " not in _log(proc)


def test_a_full_queue_and_a_flood_get_a_clear_busy_answer(tmp_path):
    proc, ep = _start(tmp_path, "--workers", "1", "--max-queued", "2", "--rate", "5")
    try:
        slow = {"max_hours": 1, "speed": 0.01, "mcap": False}
        replies = [serve.submit(NSB3, MAFILES, "q", options=slow, connect=[ep]) for _ in range(8)]
        ok = [r for r in replies if r["ok"]]
        busy = [r for r in replies if not r["ok"]]
        assert 1 <= len(ok) <= 5 and busy, replies
        assert all(r["error"].startswith("busy: ") for r in busy), busy
        assert any("queued" in r["error"] for r in busy) or any("a minute" in r["error"] for r in busy)
    finally:
        _stop(proc)


def test_run_ids_are_unique_across_restarts_and_no_log_is_overwritten(tmp_path):
    opts = {"max_hours": 0.02}
    proc, ep = _start(tmp_path, "--workers", "1")
    try:
        first = serve.submit(NSB3, MAFILES, "nsb3", options=opts, connect=[ep])
        assert first["ok"] and first["run"] == "r1"
        wait_for(lambda: serve.status(first["run"], connect=[ep])["runs"][0]["state"] == "done", 120)
    finally:
        _stop(proc)
    log1 = Path(first["mcap"])
    before = log1.read_bytes()
    assert len(before) > 0
    proc, ep = _start(tmp_path, "--workers", "1")
    try:
        again = serve.submit(NSB3, MAFILES, "nsb3", options=opts, connect=[ep])
        named = serve.submit(NSB3, MAFILES, "nsb3", glider="nsb3-r1", options=opts, connect=[ep])
        assert again["ok"] and named["ok"], (again, named)
        assert again["run"] not in ("r1",) and named["run"] not in ("r1", again["run"])
        assert named["mcap"] != first["mcap"]
        for r in (again, named):
            wait_for(lambda r=r: serve.status(r["run"], connect=[ep])["runs"][0]["state"] in ("done", "failed"), 120)
            assert serve.status(r["run"], connect=[ep])["runs"][0]["state"] == "done"
    finally:
        _stop(proc)
    assert log1.read_bytes() == before


def test_the_service_keeps_no_mission_text_once_a_run_has_started(tmp_path):
    svc = serve.Service([f"tcp/127.0.0.1:{free_port()}"], logs_dir=tmp_path / "logs", workers=1)
    big = NSB3 + "# " + "x" * 900_000 + "\n"
    body = json.dumps({"mission": big, "mafiles": MAFILES, "name": "big", "options": {"max_hours": 0.01, "mcap": False}})
    svc.open()
    try:
        r = svc._on_submit(body.encode())
        run = svc.runs[r["run"]]
        assert "mission" not in run.spec and "mafiles" not in run.spec
        wait_for(lambda: run.state in ("done", "failed"), 120)
    finally:
        svc.stop()
        svc.close()
