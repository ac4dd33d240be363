"""End to end with the real Glider Simulator: what listeners and logs get is what the runner flew."""

from __future__ import annotations

import json
import math
import os
import signal
import subprocess
import sys

from mcap.reader import make_reader

from simstack.glidersim.runner import fly
from simstack.telemetry import schema as S
from simstack.telemetry.mcaplog import read_log
from simstack.telemetry.observer import telemetry_observers
from test_telemetry_support import REPO, Listener, env, wait_for

MISSION = REPO / "missions" / "comet" / "missions" / "nsb3.mi"


def nsb3_run() -> dict:
    """comet's nsb3 in 45 m of still water, starting at its first waypoint (as simstack run does)."""
    from simstack.telemetry.serve_worker import build_run

    mafiles = {p.name: p.read_text() for p in (MISSION.parent.parent / "mafiles").glob("*.ma")}
    return build_run({"mission": MISSION.read_text(), "mafiles": mafiles, "name": "nsb3",
                      "options": {"water_depth_m": 45.0}})


def test_listener_and_log_carry_the_runners_own_record(tmp_path):
    lis = Listener(tmp_path, "simstack/nsb3t/state", "--timeout", "300", "--count", "999999")
    mcap = tmp_path / "nsb3t.mcap"
    try:
        with telemetry_observers(glider="nsb3t", mcap_path=mcap, connect=[lis.endpoint]) as obs:
            res = fly(**nsb3_run(), observers=obs, max_mission_s=2 * 3600.0, speed=4000.0, record=True)
        n = len(res.arrays["t_s"])
        assert n > 1000 and res.summary()["abort"] is None
        wait_for(lambda: lis.jsonl.exists() and sum(1 for _ in open(lis.jsonl)) >= n, timeout=120)
    finally:
        lis.kill()
    raw = [s["payload"].encode() for s in lis.samples()]
    got = [json.loads(p) for p in raw]
    assert [d["cycle"] for d in got] == list(range(n))
    a = res.arrays
    for d in got:
        k = d["cycle"]
        assert abs(d["t_s"] - a["t_s"][k]) <= 1e-12 * max(1.0, a["t_s"][k])
        for f in S.STATE_FIELDS:
            if f.name not in a:
                assert d[f.name] is None, f.name
                continue
            want = a[f.name][k]
            if f.json_type == "string":
                assert d[f.name] == str(want), f.name
            elif isinstance(want, float) and math.isnan(want):
                assert d[f.name] is None, f.name
            else:  # 12 significant digits (13 for the clock)
                assert abs(d[f.name] - float(want)) <= 5e-12 * abs(float(want)), (f.name, k)
    logged = [m.data for m in read_log(mcap).messages if m.topic.endswith("/state")]
    assert raw == logged
    assert obs.report["dropped_cycles"] == 0


def test_simstack_run_killed_midway_leaves_a_readable_log(tmp_path):
    mcap = tmp_path / "killed.mcap"
    proc = subprocess.Popen(
        [sys.executable, "-m", "simstack", "run", str(MISSION), "--water-depth", "45", "--max-hours", "2000",
         "--speed", "20000", "--mcap", str(mcap), "--no-zenoh"],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, env=env(), cwd=tmp_path, start_new_session=True,
    )
    try:
        wait_for(lambda: mcap.exists() and mcap.stat().st_size > 200_000, timeout=120)
    finally:
        os.killpg(proc.pid, signal.SIGKILL)  # the run and its telemetry sidecar
        proc.wait()
    with open(mcap, "rb") as f:  # the standard reader: the file ends in a trailer (docs/telemetry.md)
        cycles = [json.loads(msg.data)["cycle"] for _, channel, msg in make_reader(f).iter_messages()
                  if channel.topic.endswith("/state")]
    assert len(cycles) > 500 and cycles == list(range(len(cycles)))
    assert not read_log(mcap).complete


def test_run_options_reach_the_telemetry(tmp_path):
    res = subprocess.run(
        [sys.executable, "-m", "simstack", "run", str(MISSION), "--water-depth", "45", "--max-hours", "0.5",
         "--glider", "opt1", "--mcap", str(tmp_path / "o.mcap"), "--no-zenoh", "--fix-every", "0", "--json"],
        capture_output=True, text=True, env=env(), cwd=tmp_path, timeout=60,
    )
    assert res.returncode == 0, res.stderr
    log = read_log(tmp_path / "o.mcap")
    assert log.topics() == sorted(S.glider_keys("opt1"))
    n_state = sum(m.topic.endswith("/state") for m in log.messages)
    assert sum(m.topic.endswith("/fix/true") for m in log.messages) == n_state  # --fix-every 0: every cycle
    assert "nsb3.mi" in log.attachments
    bad = subprocess.run([sys.executable, "-m", "simstack", "run", str(MISSION), "--glider", "a/b", "--no-zenoh"],
                         capture_output=True, text=True, env=env(), cwd=tmp_path, timeout=60)
    assert bad.returncode == 2 and "glider name 'a/b'" in bad.stderr and "Traceback" not in bad.stderr


def test_the_runners_row_view_logs_the_same_bytes_as_a_plain_dict(tmp_path):
    """The runner hands observers a CycleState (a mapping over its record row); telemetry
    packs it from the row. The log must not tell it from the equal dict, None included."""
    from simstack.glidersim.runner import RECORD_FIELDS, CycleState

    states = []
    for k in range(40):
        row = tuple(1000.0 * k + i + 0.25 for i in range(len(RECORD_FIELDS)))
        if k == 7:
            i = RECORD_FIELDS.index("m_depth")
            row = row[:i] + (None,) + row[i + 1:]  # a missing measurement: null in the payload
        states.append(CycleState(row, "goto_list" if k < 20 else "surface"))
    v = states[3]
    assert dict(v) == {**dict(zip(RECORD_FIELDS, v.row)), "x_behavior": "goto_list"}
    assert v["m_depth"] == v.get("m_depth") == v.row[RECORD_FIELDS.index("m_depth")]
    assert "x_behavior" in v and "nonsense" not in v and v.get("nonsense") is None and len(v) == len(RECORD_FIELDS) + 1
    payloads = []
    for name, as_dict in (("view", False), ("dict", True)):
        with telemetry_observers(glider="rowv", mcap_path=tmp_path / f"{name}.mcap", zenoh=False) as obs:
            o = obs[0]
            o.on_start({"mission": "rowview"})
            for st in states:
                o.on_cycle(st["t_s"], dict(st) if as_dict else st)
            o.on_end({})
        payloads.append([m.data for m in read_log(tmp_path / f"{name}.mcap").messages if m.topic.endswith("/state")])
    assert payloads[0] == payloads[1] and len(payloads[0]) == len(states)
    d7 = json.loads(payloads[0][7])
    assert d7["m_depth"] is None and d7["x_behavior"] == "goto_list" and json.loads(payloads[0][30])["x_behavior"] == "surface"


def test_events_sit_between_the_cycles_they_came_between(tmp_path):
    """Events ride in the cycle batches now; in the log each must follow the state of the
    cycle before it, exactly as the runner called the observers (a recorder beside it)."""
    from simstack.observer import NullObserver

    calls: list[tuple] = []

    class Recorder(NullObserver):
        cycle = 0

        def on_cycle(self, t_s, state):
            calls.append(("state", self.cycle))
            self.cycle += 1

        def on_event(self, t_s, kind, detail):
            calls.append(("event", kind, t_s))

    mcap = tmp_path / "ev.mcap"
    with telemetry_observers(glider="ev1", mcap_path=mcap, zenoh=False) as obs:
        fly(**nsb3_run(), observers=[*obs, Recorder()], max_mission_s=3 * 3600.0, record=False)
    logged = []
    for m in read_log(mcap).messages:
        d = json.loads(m.data)
        if m.topic.endswith("/state"):
            logged.append(("state", d["cycle"]))
        elif m.topic.endswith("/event"):
            logged.append(("event", d["kind"], d["t_s"]))
    assert sum(c[0] == "event" for c in calls) > 20  # inflections, behaviours, ...
    assert logged == calls
