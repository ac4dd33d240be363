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
    """100 cycles of 4 s = 396 s simulated; at R = 200 they must arrive over 1.98 s (+-5 %)."""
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
    assert len(got) == len(log.messages)
    wall_span = got[-1]["t_wall"] - got[0]["t_wall"]
    assert abs(wall_span - sim_span / rate) <= 0.05 * sim_span / rate, (wall_span, sim_span / rate, res)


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
