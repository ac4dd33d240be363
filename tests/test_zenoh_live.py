"""A run publishes on Zenoh (real sessions, loopback, two processes) and logs the same bytes."""

from __future__ import annotations

import json
import os
import signal
import time

import pytest
import zenoh

from simstack.telemetry import schema as S
from simstack.telemetry.mcaplog import read_log
from simstack.telemetry.observer import telemetry_observers
from simstack.telemetry.synthetic import fly_synthetic, synthetic_state
from simstack.telemetry.zsession import open_session
from test_telemetry_support import Listener, free_port, wait_for


def test_listener_receives_every_cycle_in_order_with_the_logged_bytes(tmp_path):
    n = 1500
    lis = Listener(tmp_path, "simstack/live1/**", "--count", str(n + 2 * (n * 4 // 20) + 5), "--timeout", "300")
    try:
        mcap = tmp_path / "live1.mcap"
        with telemetry_observers(glider="live1", mcap_path=mcap, connect=[lis.endpoint]) as obs:
            # ~2000 cycles/s so that a listener on a busy CI machine keeps up (DROP drops
            # when it does not; full speed is measured in benchmarks/telemetry_overhead.py)
            fly_synthetic(obs, n, speed=8000.0)
        rc, err = lis.wait()
    finally:
        lis.kill()
    assert rc == 0, err
    got = lis.samples()
    states = [s for s in got if s["key"] == "simstack/live1/state"]
    cycles = [json.loads(s["payload"])["cycle"] for s in states]
    assert cycles == list(range(n))  # none lost, in order
    assert not any(s["replay"] for s in got)
    # values are the producer's, independently of the encoder
    for s in states[::97]:
        d = json.loads(s["payload"])
        t, st = synthetic_state(d["cycle"])
        assert d["t_s"] == pytest.approx(t, rel=1e-12)
        assert [d[k] for k in S.NUMERIC_FIELDS] == pytest.approx([st[k] for k in S.NUMERIC_FIELDS], rel=5e-12)
        assert [d[k] for k in S.STRING_FIELDS] == [st[k] for k in S.STRING_FIELDS]
    # the log holds the very same bytes, in the same order
    log = read_log(mcap)
    assert log.complete
    live = [(s["key"], s["payload"].encode()) for s in got]
    logged = [(m.topic, m.data) for m in log.messages]
    assert live == logged
    assert obs.report["dropped_cycles"] == 0 and obs.report["cycles"] == n


def test_liveliness_token_while_flying(tmp_path):
    port = free_port()
    seen: list[tuple[str, str]] = []
    with open_session(listen=[f"tcp/127.0.0.1:{port}"]) as session:
        sub = session.liveliness().declare_subscriber(
            "simstack/*/alive", lambda s: seen.append((str(s.key_expr), str(s.kind))), history=True
        )
        with telemetry_observers(glider="alive1", mcap_path=None, connect=[f"tcp/127.0.0.1:{port}"]) as obs:
            fly_synthetic(obs, 200, speed=800.0)  # ~1 s of wall time
        wait_for(lambda: len(seen) >= 2)  # the token's PUT and DELETE
        sub.undeclare()
    assert [k for k, _ in seen] == ["simstack/alive1/alive"] * 2
    assert "PUT" in seen[0][1] and "DELETE" in seen[1][1]


def test_a_stalled_listener_loses_samples_but_not_the_log(tmp_path):
    """Once connected the listener is SIGSTOPped: its socket fills, the publisher
    drops, the run and the log go on (the slowdown is measured in benchmarks/)."""
    lis = Listener(tmp_path, "simstack/**", "--timeout", "300")
    n = 20000
    try:
        mcap = tmp_path / "stall.mcap"
        # stall_s: a ceiling far above any batch, so a sidecar starved by a loaded machine is not taken
        # for a stalled one -- a sidecar blocked by the stopped listener would still drop (and fail this)
        # close_timeout_s likewise: a starved sidecar may need more than the default 60 s to finish 20000 cycles
        with telemetry_observers(glider="stall1", mcap_path=mcap, connect=[lis.endpoint], stall_s=120.0,
                                 close_timeout_s=300.0) as obs:
            o = obs[0]
            o.on_start({"mission": "stall"})
            states = [synthetic_state(k) for k in range(n)]
            for t, st in states[:50]:
                o.on_cycle(t, st)
            wait_for(lambda: lis.jsonl.exists() and lis.jsonl.stat().st_size > 0)  # connected and flowing
            os.kill(lis.proc.pid, signal.SIGSTOP)
            for t, st in states[50:]:
                o.on_cycle(t, st)
            o.on_end({"cycles": n})
        log = read_log(mcap)
        cycles = [json.loads(m.data)["cycle"] for m in log.messages if m.topic.endswith("/state")]
        assert cycles == list(range(n))
        assert obs.report["dropped_cycles"] == 0
    finally:
        os.kill(lis.proc.pid, signal.SIGCONT)
        lis.kill()
    got = lis.samples()
    assert 0 < len(got) < n  # it got the start, lost the rest


def test_loopback_default_does_not_listen_on_other_interfaces():
    from simstack.telemetry.zsession import make_config

    conf = json.loads(str(make_config()))
    assert conf["listen"]["endpoints"] == ["tcp/127.0.0.1:0"]
    assert conf["scouting"]["multicast"]["enabled"] is False


def test_bad_endpoint_is_a_clear_error():
    with pytest.raises(ValueError, match="connect endpoint 'localhost:7447'"):
        telemetry_observers(glider="g", connect=["localhost:7447"])


def test_listen_record_writes_an_mcap_like_the_runs_own(tmp_path):
    lis = Listener(tmp_path, "simstack/rec1/**", "--timeout", "300", "--count", "999999", "--record", str(tmp_path / "rec.mcap"))
    try:
        with telemetry_observers(glider="rec1", mcap_path=tmp_path / "own.mcap", connect=[lis.endpoint]) as obs:
            fly_synthetic(obs, 300, speed=8000.0)
        n = obs.report["zenoh_puts"]
        wait_for(lambda: lis.jsonl.exists() and sum(1 for _ in open(lis.jsonl)) >= n, timeout=120)
    finally:
        lis.proc.send_signal(signal.SIGINT)  # ends like Ctrl-C: the recording is closed properly
        lis.wait()
    rec, own = read_log(tmp_path / "rec.mcap"), read_log(tmp_path / "own.mcap")
    assert rec.complete
    assert [(m.topic, m.data) for m in rec.messages] == [(m.topic, m.data) for m in own.messages]
    # the recording's log times come from the payloads' own clocks
    for a, b in zip(rec.messages, own.messages):
        assert abs(a.log_time_ns - b.log_time_ns) < 2e6, (a.topic, a.log_time_ns, b.log_time_ns)


def test_a_stopped_sidecar_costs_cycles_not_the_run(tmp_path):
    """The telemetry process itself is SIGSTOPped mid-run: the simulation's queue fills, the
    run waits ``stall_s`` for it once, then whole batches are dropped and counted without
    waiting; the log shows the gap in ``cycle``."""
    mcap = tmp_path / "stopped.mcap"
    n = 40000
    states = [synthetic_state(k) for k in range(n)]
    with telemetry_observers(glider="stop1", mcap_path=mcap, zenoh=False, queue_batches=4, stall_s=1.0) as obs:
        o = obs[0]
        o.on_start({})
        for t, st in states[:1000]:
            o.on_cycle(t, st)
        wait_for(lambda: mcap.exists() and mcap.stat().st_size > 0 and o._q.empty(), 120)  # it took what it was given
        os.kill(o._proc.pid, signal.SIGSTOP)
        try:
            t0 = time.monotonic()
            for t, st in states[1000:]:
                o.on_cycle(t, st)
            fed_s = time.monotonic() - t0
        finally:
            os.kill(o._proc.pid, signal.SIGCONT)
        o.on_end({})
    # it did not wait for the stopped process (a ceiling, no timing claim: waiting stall_s for each of
    # the ~150 batches would take 150 s)
    assert fed_s < 120
    dropped = obs.report["dropped_cycles"]
    assert dropped > 0
    cycles = [json.loads(m.data)["cycle"] for m in read_log(mcap).messages if m.topic.endswith("/state")]
    assert len(cycles) == n - dropped and cycles == sorted(cycles) and cycles[-1] == n - 1
    assert json.loads(read_log(mcap).metadata["telemetry"]["dropped_cycles"]) == dropped
