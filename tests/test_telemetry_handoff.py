"""The hand-off from the simulation to the telemetry sidecar: the log is complete while the
sidecar makes progress, and a dead or stopped sidecar never holds the run for long.

Real sidecar processes, real MCAP files read back with the mcap library's own reader."""

from __future__ import annotations

import json
import os
import signal

import pytest
from mcap.reader import make_reader

from simstack.telemetry.mcaplog import read_log
from simstack.telemetry.observer import TelemetryObserver
from simstack.telemetry.sidecar import SinkConfig
from simstack.telemetry.synthetic import fly_synthetic, synthetic_state
from test_telemetry_support import wait_for


def _state_cycles(path) -> list[int]:
    with open(path, "rb") as f:
        return [json.loads(m.data)["cycle"] for _, c, m in make_reader(f).iter_messages(log_time_order=False)
                if c.topic.endswith("/state")]


def test_a_sidecar_slower_than_the_simulation_still_logs_every_cycle(tmp_path):
    """The sidecar sleeps before every batch (its test hook: a sidecar starved of CPU), the
    hand-off queue holds two batches: the simulation outruns it many times over. Without
    the wait, most batches would be dropped; with it, the log has every cycle 0..N-1. The stall
    time is a ceiling far above any batch's (a loaded machine can starve the sidecar for seconds,
    and the claim here is the wait, not the stall rule)."""
    n = 20000
    mcap = tmp_path / "slow.mcap"
    cfg = SinkConfig(glider="slow1", zenoh=False, mcap_path=str(mcap), slow_batch_s=0.02)
    obs = TelemetryObserver(cfg, queue_batches=2, stall_s=120.0)
    fly_synthetic([obs], n)
    assert _state_cycles(mcap) == list(range(n))  # the mcap library's seeking reader: a complete file
    log = read_log(mcap)
    tel = log.metadata["telemetry"]
    assert json.loads(tel["dropped_cycles"]) == 0 and obs.report["dropped_cycles"] == 0
    # the queue did fill (n / 256 batches against 2 queued + the pipe): the run waited for the log
    assert 0 < json.loads(tel["handoff_waits"]) <= obs.report["handoff_waits"]  # (the log's: up to its end frame)
    assert obs.report["sidecar_stalls"] == 0


def test_a_stopped_sidecar_holds_the_run_once_then_costs_only_cycles(tmp_path):
    """SIGSTOP the sidecar (log on): the simulation waits ``stall_s`` for it, once, then drops
    whole counted batches without waiting; after SIGCONT the log resumes and is finished (the end
    waits for a live sidecar however long it was stopped: no stall rule once the run is over)."""
    mcap = tmp_path / "stopped.mcap"
    n = 40000
    states = [synthetic_state(k) for k in range(n)]
    cfg = SinkConfig(glider="stop2", zenoh=False, mcap_path=str(mcap))
    o = TelemetryObserver(cfg, queue_batches=4, stall_s=0.5)
    o.on_start({})
    for t, st in states[:1000]:
        o.on_cycle(t, st)
    wait_for(lambda: mcap.exists() and mcap.stat().st_size > 0 and o._q.empty(), 120)  # it took what it was given
    stalls_before = o.sidecar_stalls  # (a loaded machine may starve the sidecar for stall_s before the stop)
    os.kill(o._proc.pid, signal.SIGSTOP)
    try:
        for t, st in states[1000:]:
            o.on_cycle(t, st)
    finally:
        os.kill(o._proc.pid, signal.SIGCONT)
    o.on_end({})
    rep = o.report
    # one stall while stopped, detected once: later batches did not wait for it
    assert rep["sidecar_stalls"] - stalls_before == 1
    dropped = rep["dropped_cycles"]
    assert dropped > 0
    cycles = _state_cycles(mcap)
    assert len(cycles) == n - dropped and cycles == sorted(cycles) and cycles[-1] == n - 1


def test_a_killed_sidecar_is_never_waited_for(tmp_path):
    """SIGKILL the sidecar mid-run (log on): the pipe breaks, the run flies on to its end."""
    mcap = tmp_path / "killed.mcap"
    n = 30000
    states = [synthetic_state(k) for k in range(n)]
    cfg = SinkConfig(glider="kill2", zenoh=False, mcap_path=str(mcap))
    o = TelemetryObserver(cfg, queue_batches=4, stall_s=60.0)  # a wait would show as a hang
    o.on_start({})
    for t, st in states[:1000]:
        o.on_cycle(t, st)
    wait_for(lambda: mcap.exists() and mcap.stat().st_size > 0, 120)
    os.kill(o._proc.pid, signal.SIGKILL)
    o._proc.wait()
    for t, st in states[1000:]:
        o.on_cycle(t, st)
    o.on_end({})
    assert o.report["returncode"] == -signal.SIGKILL
    assert o.report["dropped_cycles"] > 0 and o.report["sidecar_stalls"] == 0
    assert not read_log(mcap).complete


def test_bad_stall_time_is_refused():
    with pytest.raises(ValueError, match="stall_s -1"):
        TelemetryObserver(SinkConfig(glider="g", zenoh=False), stall_s=-1)
