"""``simstack replay``: a listener gets the live run's bytes again, flagged, paced."""

from __future__ import annotations

import subprocess
import sys

import pytest

from simstack.telemetry import schema as S
from simstack.telemetry.mcaplog import read_log
from simstack.telemetry.observer import telemetry_observers
from simstack.telemetry.replay import parse_rate, replay
from simstack.telemetry.synthetic import fly_synthetic
from test_telemetry_support import Listener, env


def _live_run(tmp_path, glider, n, **kw):
    """A live run with a listener; returns (listener samples, mcap path)."""
    lis = Listener(tmp_path, f"simstack/{glider}/**", "--timeout", "300", "--count", "999999999", name=f"{glider}-live")
    mcap = tmp_path / f"{glider}.mcap"
    try:
        with telemetry_observers(glider=glider, mcap_path=mcap, connect=[lis.endpoint], **kw) as obs:
            fly_synthetic(obs, n, speed=8000.0)  # ~2000 cycles/s: a listener on a busy CI box keeps up
        expected = obs.report["zenoh_puts"]
        from test_telemetry_support import wait_for

        def lines():
            return sum(1 for _ in open(lis.jsonl)) if lis.jsonl.exists() else 0

        try:
            wait_for(lambda: lines() >= expected, timeout=120)
        except AssertionError:
            raise AssertionError(f"listener got {lines()} of {expected}: {obs.report}") from None
    finally:
        lis.kill()
    return lis.samples(), mcap


def test_replay_gives_the_listener_the_live_sequence_byte_for_byte(tmp_path):
    live, mcap = _live_run(tmp_path, "rp1", 1200)
    assert live and not any(s["replay"] for s in live)
    n_msgs = len(read_log(mcap).messages)
    assert len(live) == n_msgs
    lis = Listener(tmp_path, "simstack/rp1/**", "--count", str(n_msgs), "--timeout", "300", name="rp1-replay")
    try:
        res = subprocess.run(
            [sys.executable, "-m", "simstack", "replay", str(mcap), "--rate", "max", "--connect", lis.endpoint],
            capture_output=True, text=True, env=env(), timeout=300,
        )
        assert res.returncode == 0, res.stderr
        rc, err = lis.wait()
    finally:
        lis.kill()
    assert rc == 0, err
    again = lis.samples()
    assert [(s["key"], s["payload"]) for s in again] == [(s["key"], s["payload"]) for s in live]
    assert all(s["replay"] for s in again)  # the flag is the only difference


def test_replay_keeps_the_pacing_at_rate_R(tmp_path):
    """100 cycles of 4 s = 396 s simulated; at R = 200 they arrive, in order, over no less than 1.98 s
    (never early: each message waits for its time). How close to 1.98 s is a figure of the machine's
    load, not asserted here; the schedule itself is tested exactly on a simulated clock (next test)."""
    with telemetry_observers(glider="rp2", mcap_path=tmp_path / "rp2.mcap", zenoh=False) as obs:
        fly_synthetic(obs, 100)
    log = read_log(tmp_path / "rp2.mcap")
    sim_span = (log.messages[-1].log_time_ns - log.messages[0].log_time_ns) * 1e-9
    rate = 200.0
    lis = Listener(tmp_path, "simstack/rp2/**", "--count", str(len(log.messages)), "--timeout", "300", name="rp2")
    try:
        res = replay(tmp_path / "rp2.mcap", rate, connect=[lis.endpoint])
        rc, err = lis.wait()
    finally:
        lis.kill()
    assert rc == 0, err
    got = lis.samples()
    assert [(g["key"], g["payload"].encode()) for g in got] == [(m.topic, m.data) for m in log.messages]
    assert sim_span / rate <= res["wall_s"] < sim_span / rate + 120, res  # paced (a ceiling: not stuck)
    print(f"replay at {rate:g}x: {res['wall_s']:.3f} s of wall time for {sim_span / rate:.3f} s scheduled")


class _SimulatedClock:
    """``time`` for the replayer: every sleep oversleeps by ``late_s``, as a loaded machine's does."""

    def __init__(self, late_s: float):
        self.now, self.late_s = 1000.0, late_s

    def perf_counter(self) -> float:
        return self.now

    monotonic = time = perf_counter

    def sleep(self, s: float) -> None:
        self.now += max(0.0, s) + self.late_s


def test_replay_schedule_is_absolute_so_late_wakeups_do_not_add_up(tmp_path, monkeypatch):
    """On a clock where every sleep wakes 3 ms late, each message still leaves within 3 ms of
    t0 + (log_time - log_time_0) / R: lateness does not accumulate (a relative schedule would be
    ~0.3 s late by the 100th cycle). Exact, whatever the machine's load."""
    import simstack.telemetry.replay as replay_mod
    from test_telemetry_support import free_port

    with telemetry_observers(glider="rp3", mcap_path=tmp_path / "rp3.mcap", zenoh=False) as obs:
        fly_synthetic(obs, 100)
    log = read_log(tmp_path / "rp3.mcap")
    clock = _SimulatedClock(late_s=0.003)
    sent: list[tuple[int, float]] = []
    monkeypatch.setattr(replay_mod, "time", clock)
    rate = 200.0
    replay(tmp_path / "rp3.mcap", rate, listen=[f"tcp/127.0.0.1:{free_port()}"],
           on_message=lambda topic, data, ns: sent.append((ns, clock.now)))
    assert len(sent) == len(log.messages)
    (ns0, t0), late = sent[0], []
    for ns, t in sent:
        late.append((t - t0) - (ns - ns0) * 1e-9 / rate)
    assert min(late) >= -1e-9 and max(late) <= 0.003 + 1e-9, (min(late), max(late))


def test_rate_parsing():
    assert parse_rate("max") is None and parse_rate("2.5") == 2.5
    for bad in ("0", "-1", "fast", "nan", "inf"):
        with pytest.raises(ValueError, match="--rate"):
            parse_rate(bad)


def test_replay_cli_errors_are_one_line(tmp_path):
    bad = tmp_path / "not.mcap"
    bad.write_text("nope")
    for args, msg in (([str(tmp_path / "missing.mcap")], "no such file"), ([str(bad)], "not an MCAP file"),
                      ([str(bad), "--rate", "zero"], "--rate")):
        res = subprocess.run([sys.executable, "-m", "simstack", "replay", *args], capture_output=True, text=True, env=env())
        assert res.returncode == 2 and msg in res.stderr and "Traceback" not in res.stderr, res.stderr
