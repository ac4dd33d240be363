"""``simstack serve`` keeps bounded state: finished runs as small records, capped in number; no texts, no pipes.

Memory figures (RSS under 1,000 sessions and 600 submissions) are in
benchmarks/serve_memory.py; these tests check the state that figure rests on.
"""

from __future__ import annotations

import pytest

from simstack.telemetry import serve
from test_telemetry_support import REPO, free_port, wait_for

MAFILES = {p.name: p.read_text() for p in (REPO / "missions" / "comet" / "mafiles").glob("*.ma")}
NSB3 = (REPO / "missions" / "comet" / "missions" / "nsb3.mi").read_text()
MARK = "marker-of-a-submitted-text-" * 2000  # ~54 kB a submission carries and the service must not keep


def _state(ep: str, rid: str) -> str:
    return serve.status(rid, connect=[ep])["runs"][0]["state"]


def test_finished_runs_keep_a_small_record_capped_oldest_dropped(tmp_path):
    ep = f"tcp/127.0.0.1:{free_port()}"
    svc = serve.Service([ep], logs_dir=tmp_path / "logs", workers=1, max_queued=40, max_runs_kept=8,
                        client_rate_per_min=1e6, total_rate_per_min=1e6)
    svc.open()
    try:
        marked = NSB3 + f"# {MARK}\n"
        slow = serve.submit(marked, MAFILES, "slow", options={"max_hours": 1, "speed": 0.01, "mcap": False},
                            connect=[ep])
        assert slow["ok"], slow
        wait_for(lambda: _state(ep, slow["run"]) == "running", 60)
        queued = []
        for _ in range(10):  # they wait behind the slow run; cancelled while queued, they never fly
            r = serve.submit(marked, {**MAFILES, "extra.ma": MARK}, "q", options={"mcap": False}, connect=[ep])
            assert r["ok"] and r["state"] == "queued", r
            assert serve.cancel(r["run"], connect=[ep])["state"] == "cancelled"
            queued.append(r["run"])
        assert serve.cancel(slow["run"], connect=[ep])["ok"]
        # cancelled, or killed after the grace period on a loaded machine: finished either way
        wait_for(lambda: _state(ep, slow["run"]) not in ("queued", "running"), 120)
        flown = serve.submit(marked, MAFILES, "flown", options={"max_hours": 0.02, "mcap": False}, connect=[ep])
        assert flown["ok"], flown
        wait_for(lambda: _state(ep, flown["run"]) not in ("queued", "running"), 120)

        # a finished run is still answerable: its state and summary
        rec = serve.status(flown["run"], connect=[ep])["runs"][0]
        assert rec["state"] == "done" and rec["name"] == "flown", rec
        assert rec["summary"]["mission"] == "flown" and abs(rec["summary"]["mission_hours"] - 0.02) < 0.01, rec

        # ... but the service holds no text, options or worker process of any finished run
        with svc._lock:
            runs = list(svc.runs.values())
        assert len(runs) == 8  # 12 submitted: the cap, the oldest finished dropped
        assert [r.run for r in runs] == queued[-7:] + [flown["run"]]
        for r in runs:
            assert r.state in ("done", "cancelled"), r.state
            assert set(r.spec) == {"name"}, (r.run, sorted(r.spec))
            assert r.proc is None, r.run  # its pipes closed, not kept open per run
            kept = repr(vars(r))
            assert MARK[:60] not in kept and len(kept) < 10_000, (r.run, len(kept))

        # the oldest run was dropped and is reported as such
        gone = serve.status(slow["run"], connect=[ep])
        assert not gone["ok"] and f"no run {slow['run']!r}" in gone["error"] and "last 8 finished" in gone["error"]
    finally:
        svc.stop()
        svc.close()


def test_rate_limit_forgets_a_client_once_its_bucket_has_refilled():
    rl = serve._RateLimit(client_per_min=6, total_per_min=1e9)  # a client's bucket refills in 60 s
    for i in range(1000):  # a thousand short sessions, each with its own id, one submission each
        rl.take(f"session-{i}", now=0.0)
    assert rl.clients() == 1000  # all still draining at t = 0: each is state that matters
    for i in range(1000):  # a minute later, a thousand more: every earlier bucket has refilled and goes
        rl.take(f"later-{i}", now=61.0)
    assert rl.clients() == 1000  # the later ones only (the earlier ones kept would make 2000)

    for _ in range(6):
        rl.take("greedy", now=100.0)
    with pytest.raises(serve.SubmissionError, match="busy"):
        rl.take("greedy", now=100.0)
    for i in range(3000):  # enough sessions to sweep: a draining bucket is kept, the client still waits
        rl.take(f"other-{i}", now=100.5)
    assert rl.clients() <= 3001
    with pytest.raises(serve.SubmissionError, match="busy"):
        rl.take("greedy", now=100.6)


def test_freed_memory_is_given_back_once_after_a_burst_when_the_service_is_quiet(tmp_path):
    svc = serve.Service([f"tcp/127.0.0.1:{free_port()}"], logs_dir=tmp_path / "logs")
    t0 = svc._busy_at
    assert not svc._give_back_memory(now=t0 + 100)  # nothing has happened since the last trim
    svc._busy_at = t0 + 1  # a query
    assert not svc._give_back_memory(now=t0 + 1 + svc.TRIM_IDLE_S / 2)  # still busy: not yet
    assert svc._give_back_memory(now=t0 + 1 + svc.TRIM_IDLE_S)  # quiet: trimmed
    assert not svc._give_back_memory(now=t0 + 50)  # once per burst
    trimmed = svc._trimmed_at
    for k in range(1, 100):  # steady load from then on, never quiet: trimmed again after TRIM_EVERY_S
        svc._busy_at = trimmed + k
        if svc._give_back_memory(now=trimmed + k):
            break
    assert k == svc.TRIM_EVERY_S, k
