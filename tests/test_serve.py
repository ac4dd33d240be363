"""``simstack serve`` in a subprocess: submit a real mission, watch it stream, ask, cancel, refuse junk."""

from __future__ import annotations

import json
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest

from simstack.telemetry import serve
from simstack.telemetry.mcaplog import read_log
from test_telemetry_support import REPO, env, free_port, wait_for

MISSION = REPO / "missions" / "comet" / "missions" / "nsb3.mi"
MAFILES = REPO / "missions" / "comet" / "mafiles"


@pytest.fixture(scope="module")
def service(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("serve")
    ep = f"tcp/127.0.0.1:{free_port()}"
    proc = subprocess.Popen(
        [sys.executable, "-m", "simstack", "serve", "--listen", ep, "--logs", str(tmp / "logs"), "--workers", "2",
         "--max-bytes", "200000"],
        stderr=subprocess.PIPE, env=env(), cwd=tmp,
    )
    line = proc.stderr.readline().decode()
    assert "listening on" in line, line
    # read the service's stderr all the time: a full pipe would block its next log line
    drain = threading.Thread(target=lambda: [None for _ in proc.stderr], daemon=True)
    drain.start()
    yield ep, tmp
    proc.send_signal(signal.SIGTERM)
    try:
        assert proc.wait(timeout=300) == 0  # a ceiling: the service gives a closing run up to 120 s
    finally:
        if proc.poll() is None:
            proc.kill()


def _mission():
    return MISSION.read_text(), {p.name: p.read_text() for p in MAFILES.glob("*.ma")}


def test_submit_streams_logs_and_reports(service):
    ep, tmp = service
    mi, ma = _mission()
    lis = subprocess.Popen(
        [sys.executable, "-m", "simstack", "listen", "simstack/srv1/state", "--connect", ep, "--quiet",
         "--jsonl", str(tmp / "srv1.jsonl"), "--timeout", "120", "--count", "999999"],
        stderr=subprocess.PIPE, env=env(), cwd=tmp,
    )
    try:
        assert "subscribed" in lis.stderr.readline().decode()
        r = serve.submit(mi, ma, "nsb3", glider="srv1", connect=[ep],
                         options={"max_hours": 1.0, "speed": 4000, "water_depth_m": 45, "origin": [54.3161, 7.4098]})
        assert r["ok"] and r["glider"] == "srv1" and r["keys"]["state"] == "simstack/srv1/state", r
        done = wait_for(lambda: (lambda s: s if s["runs"][0]["state"] not in ("queued", "running") else None)(
            serve.status(r["run"], connect=[ep])), timeout=120, step=0.2)
        run = done["runs"][0]
        assert run["state"] == "done", run
        assert run["summary"]["mission"] == "nsb3" and abs(run["summary"]["mission_hours"] - 1.0) < 0.01
        log = read_log(run["mcap"])
        assert log.complete
        logged = [m.data for m in log.messages if m.topic == "simstack/srv1/state"]
        assert "nsb3.mi" in log.attachments and "mafiles/goto_l10.ma" in log.attachments
        wait_for(lambda: (tmp / "srv1.jsonl").exists() and sum(1 for _ in open(tmp / "srv1.jsonl")) >= len(logged), timeout=120)
    finally:
        lis.kill()
        lis.wait()
    got = [json.loads(line) for line in open(tmp / "srv1.jsonl")]
    # what went through the service's router is what was logged, every cycle, in order
    assert [g["payload"].encode() for g in got] == logged
    assert [json.loads(g["payload"])["cycle"] for g in got] == list(range(len(logged)))


def test_cancel_a_running_mission(service):
    ep, _ = service
    mi, ma = _mission()
    r = serve.submit(mi, ma, "nsb3", connect=[ep], options={"max_hours": 200, "speed": 500, "water_depth_m": 45})
    assert r["ok"], r
    wait_for(lambda: (serve.status(r["run"], connect=[ep])["runs"][0]["progress"] or {}).get("cycles", 0) > 5, timeout=120, step=0.2)
    c = serve.cancel(r["run"], connect=[ep])
    assert c["ok"] and c["run"] == r["run"]
    s = wait_for(lambda: (lambda s: s if s["runs"][0]["state"] != "running" else None)(
        serve.status(r["run"], connect=[ep])), timeout=120, step=0.2)["runs"][0]
    # a loaded machine may take longer than the service's grace period to close the log: the worker
    # answered the cancel, so it is not killed for it (on main: killed -9, "failed")
    assert s["state"] == "cancelled" and s["error"] is None and s["summary"]["end_reason"] == "cancelled", s
    assert s["summary"]["mission_hours"] < 200
    assert read_log(s["mcap"]).complete  # the log of a cancelled run is closed properly


@pytest.mark.parametrize("payload, words", [
    (b"{not json", "not JSON"),
    (b"[1, 2]", "expected a JSON object"),
    (json.dumps({"mission": "behavior: nonsense_behaviour\n"}).encode(), "mission refused"),
    (json.dumps({"mission": "x", "options": {"warp": 9}}).encode(), "unknown warp"),
    (json.dumps({"mission": "x", "options": {"speed": -3}}).encode(), "options.speed"),
    (json.dumps({"mission": "x", "mafiles": {"../../etc/passwd": "x"}}).encode(), "not a plain .ma file name"),
    (json.dumps({"mission": "x", "path": "/etc/passwd"}).encode(), "unknown field path"),
    (json.dumps({"mission": "x" * 300_000}).encode(), "larger than the service's limit of 200000 bytes"),
])
def test_bad_submissions_get_a_clear_error_and_the_service_goes_on(service, payload, words):
    ep, _ = service
    r = serve.request(serve.SUBMIT_KEY, payload, connect=[ep])
    assert r["ok"] is False and words in r["error"], r
    assert serve.status(connect=[ep])["ok"]  # still serving


def test_unknown_run_is_an_error(service):
    ep, _ = service
    assert "no run 'r999'" in serve.cancel("r999", connect=[ep])["error"]
    assert "no run 'r999'" in serve.status("r999", connect=[ep])["error"]
    assert 'expected {"run"' in serve.request(serve.CANCEL_KEY, b'{"run": "../x"}', connect=[ep])["error"]


def test_serve_refuses_a_listen_endpoint_without_a_port():
    res = subprocess.run([sys.executable, "-m", "simstack", "serve", "--listen", "tcp/127.0.0.1:0"],
                         capture_output=True, text=True, env=env(), timeout=300)
    assert res.returncode == 2 and "needs a fixed tcp/HOST:PORT" in res.stderr


def test_a_served_mission_is_read_as_the_cli_reads_it(tmp_path):
    """The service reads a mission with the glider's whole sensor vocabulary and honours the shoebox
    simulator's s_ settings, as `simstack run` does (before, c_science_on was refused at submit)."""
    from simstack.telemetry.serve_worker import build_run

    comet = Path(__file__).resolve().parents[1] / "missions" / "comet"
    mi = (comet / "missions" / "nsb3.mi").read_text()
    mi = "sensor: c_science_on(bool) 1\nsensor: s_ini_lat(deg) 54.2\nsensor: s_ini_lon(deg) 7.3\n" \
         "sensor: s_water_depth_avg(m) 44\n" + mi
    mafiles = {p.name: p.read_text() for p in (comet / "mafiles").glob("*.ma")}
    run = build_run({"mission": mi, "mafiles": mafiles, "name": "nsb3", "options": {}})
    frame = run["environment"].frame
    assert (frame.lat0_deg, frame.lon0_deg) == (54.2, 7.3)
    assert run["environment"].water_depth_at(0.0, 0.0) == 44.0
    run2 = build_run({"mission": mi, "mafiles": mafiles, "name": "nsb3",
                      "options": {"water_depth_m": 60.0, "origin": [54.0, 7.0]}})  # options override
    assert run2["environment"].water_depth_at(0.0, 0.0) == 60.0 and run2["environment"].frame.lat0_deg == 54.0


def test_a_query_nobody_answers_in_time_is_a_clear_error_not_a_traceback():
    """Zenoh's own reply to a query that timed out is the text "Timeout", not JSON: the client says
    there was no reply (on main: JSONDecodeError, seen when a loaded service took > 10 s to check a
    submission). A queryable that never answers stands in for the slow service."""
    import zenoh

    ep = f"tcp/127.0.0.1:{free_port()}"
    c = zenoh.Config()
    c.insert_json5("mode", '"router"')
    c.insert_json5("listen/endpoints", json.dumps([ep]))
    c.insert_json5("scouting/multicast/enabled", "false")
    router = zenoh.open(c)
    held = []
    q = router.declare_queryable(serve.STATUS_KEY, held.append)  # keeps the query, never replies
    try:
        r = serve.status(connect=[ep], timeout_s=0.5)
    finally:
        q.undeclare()
        router.close()
    assert r["ok"] is False and "no reply from simstack/serve/status" in r["error"], r


def test_a_client_config_file_keeps_our_endpoints_and_retries(tmp_path):
    """``request(config=FILE)`` lays its client settings over the file with ``zsession.over_file`` (the
    service does the same): the file's credentials stay, its connect retries and endpoints do not
    decide how a missing service is reported -- the same one-line error as without a file."""
    from simstack.telemetry.zsession import make_config, over_file

    f = tmp_path / "client.json5"
    f.write_text('{ connect: { endpoints: ["tcp/127.0.0.1:1"], exit_on_failure: true, timeout_ms: 30000 },\n'
                 '  transport: { auth: { usrpwd: { user: "pilot", password: "x" } } } }\n', encoding="utf-8")
    ep = f"tcp/127.0.0.1:{free_port()}"
    conf = over_file(make_config(connect=[ep], mode="client"), f)
    assert json.loads(conf.get_json("connect/endpoints")) == [ep]
    assert json.loads(conf.get_json("connect/exit_on_failure")) is False
    assert json.loads(conf.get_json("connect/timeout_ms")) == 0
    assert json.loads(conf.get_json("transport/auth/usrpwd/user")) == "pilot"
    errors = []
    for config in (None, f):
        with pytest.raises(ValueError) as e:
            serve.request(serve.STATUS_KEY, None, connect=[ep], timeout_s=2.0, config=config)
        errors.append(str(e.value))
    assert errors[0] == errors[1] and ep in errors[0] and "\n" not in errors[0]
