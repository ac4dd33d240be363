"""How much do Zenoh publishing and MCAP logging slow the Glider Simulator down?

Flies comet's real mission ``nsb3.mi`` (Glider Simulator, as fast as possible)
with no observer, a do-nothing observer (the runner then builds its
per-cycle state: the fair baseline), MCAP only, Zenoh only, both with a
listener that keeps up, and both with a listener that has stopped reading
(SIGSTOP a second after the run started). Configurations are interleaved and repeated; the figure is the
best (least disturbed) simulation wall time of each, from the runner's own
summary (first to last cycle; the sidecar's start-up and the end of the log
are reported separately as "close").

    python benchmarks/telemetry_overhead.py [--hours 48] [--repeat 3]

Prints cycles per wall second, the overhead against "off", and what each
telemetry sidecar reports (messages logged, samples put, drops).
"""

from __future__ import annotations

import argparse
import json
import os
import signal
import socket
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from simstack.glidersim.runner import fly  # noqa: E402
from simstack.observer import NullObserver  # noqa: E402
from simstack.telemetry.observer import TelemetryObserver, telemetry_observers  # noqa: E402
from simstack.telemetry.sidecar import SinkConfig  # noqa: E402

MISSION = REPO / "missions" / "comet" / "missions" / "nsb3.mi"


def nsb3_run() -> dict:
    """comet's nsb3 in 45 m of still water from its first waypoint, as ``simstack run`` flies it."""
    from simstack.telemetry.serve_worker import build_run

    mafiles = {p.name: p.read_text() for p in (MISSION.parent.parent / "mafiles").glob("*.ma")}
    return build_run({"mission": MISSION.read_text(), "mafiles": mafiles, "name": "nsb3",
                      "options": {"water_depth_m": 45.0}})


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def start_listener(port: int) -> subprocess.Popen:
    env = dict(os.environ, PYTHONPATH=str(REPO))
    p = subprocess.Popen([sys.executable, "-m", "simstack", "listen", "--listen", f"tcp/127.0.0.1:{port}", "--quiet",
                          "simstack/bench/state"], stderr=subprocess.PIPE, env=env)
    assert "subscribed" in p.stderr.readline().decode()
    return p


def one_run(kind: str, hours: float, tmp: Path, port: int | None) -> dict:
    obs: list = []
    mcap = tmp / f"{kind}-{time.monotonic_ns()}.mcap"
    if kind == "null-observer":
        obs = [NullObserver()]
    elif kind != "off":
        obs = telemetry_observers(
            glider="bench", mcap_path=mcap if "mcap" in kind else False, zenoh="zenoh" in kind,
            connect=[f"tcp/127.0.0.1:{port}"] if port else (),
        )
    run = nsb3_run()
    t0 = time.perf_counter()
    c0 = time.process_time()
    res = fly(**run, observers=obs, max_mission_s=hours * 3600.0, record=False)
    cpu = time.process_time() - c0  # this process: simulation thread + telemetry sender thread
    t_fly = time.perf_counter() - t0
    s = res.summary()
    report = dict(getattr(obs, "report", {}) or {})
    if mcap.exists():
        report["mcap_bytes"] = mcap.stat().st_size
        mcap.unlink()
    return {"kind": kind, "wall_s": s["wall_s"], "cycles": s["cycles"], "close_s": t_fly - s["wall_s"],
            "sim_cpu_s": cpu, "sidecar_cpu_s": report.get("cpu_run_s", 0.0), "report": report}


def sim_side_cost(n: int = 20000) -> float:
    """us per cycle of TelemetryObserver.on_cycle alone (no sidecar: what the simulation thread pays)."""
    from simstack.telemetry.synthetic import fly_synthetic, synthetic_state

    class NoSidecar(TelemetryObserver):
        def _spawn(self):
            pass

        def _wait(self, deadline):
            pass

    pre = [synthetic_state(k) for k in range(n)]
    best = float("inf")
    for _ in range(3):
        o = NoSidecar(SinkConfig(glider="b"), queue_batches=10**6)
        t = time.perf_counter()
        fly_synthetic([o], n, precomputed=pre)
        a = time.perf_counter() - t
        t = time.perf_counter()
        fly_synthetic([NullObserver()], n, precomputed=pre)
        b = time.perf_counter() - t
        best = min(best, (a - b) / n * 1e6)
    return best


def replay_accuracy(tmp: Path, rates=(100.0, 500.0, 2000.0)) -> list[dict]:
    """Replay a real run's log at R x real time to a listener in another process:
    arrival span of the samples vs the simulated span / R."""
    from simstack.telemetry.mcaplog import read_log
    from simstack.telemetry.replay import replay

    path = tmp / "replay-src.mcap"
    with telemetry_observers(glider="rpl", mcap_path=path, zenoh=False) as obs:
        fly(**nsb3_run(), observers=obs, max_mission_s=1800.0, record=False)
    log = read_log(path)
    span = (log.messages[-1].log_time_ns - log.messages[0].log_time_ns) * 1e-9
    out = []
    env = dict(os.environ, PYTHONPATH=str(REPO))
    for rate in rates:
        port = free_port()
        jl = tmp / f"replay-{rate:g}.jsonl"
        lis = subprocess.Popen([sys.executable, "-m", "simstack", "listen", "--listen", f"tcp/127.0.0.1:{port}",
                                "--quiet", "--jsonl", str(jl), "--count", str(len(log.messages)), "--timeout", "120"],
                               stderr=subprocess.PIPE, env=env)
        assert "subscribed" in lis.stderr.readline().decode()
        replay(path, rate, connect=[f"tcp/127.0.0.1:{port}"])
        lis.wait(timeout=150)
        t = [json.loads(line)["t_wall"] for line in open(jl)]
        want = span / rate
        got = t[-1] - t[0]
        out.append({"rate": rate, "messages": len(t), "of": len(log.messages), "sim_span_s": span,
                    "expected_wall_s": want, "arrival_span_s": got, "error_pct": 100 * (got - want) / want})
    return out


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--hours", type=float, default=48.0, help="mission hours per run (default 48)")
    ap.add_argument("--repeat", type=int, default=3)
    a = ap.parse_args()
    tmp = Path(tempfile.mkdtemp(prefix="simstack-bench-"))
    kinds = ["off", "null-observer", "mcap", "zenoh", "zenoh+mcap+listener", "zenoh+mcap+stalled-listener"]
    results: dict[str, list[dict]] = {k: [] for k in kinds}
    warm = fly(**nsb3_run(), max_mission_s=3600.0, record=False).summary()  # warm-up (imports, caches)
    assert warm["abort"] is None, warm["abort"]
    for rep in range(a.repeat):
        for kind in kinds:
            lis = None
            port = None
            if "zenoh" in kind:
                port = free_port()
                lis = start_listener(port) if "listener" in kind else None
            r = None
            try:
                if lis is not None and "stalled" in kind:
                    import threading

                    def stop_soon():
                        time.sleep(1.0)  # the sidecar's start-up and connection
                        os.kill(lis.pid, signal.SIGSTOP)

                    th = threading.Thread(target=stop_soon)
                    th.start()
                    # a longer run, so that most of it flies with the listener stopped
                    r = one_run(kind, a.hours * 2, tmp, port)
                    th.join()
                else:
                    r = one_run(kind, a.hours, tmp, port)
                results[kind].append(r)
            finally:
                if lis is not None:
                    try:
                        os.kill(lis.pid, signal.SIGCONT)
                        time.sleep(1.0)  # let it take what is still in its socket
                        lis.send_signal(signal.SIGINT)
                        err = lis.communicate(timeout=20)[1].decode()
                        got = [int(w) for line in err.splitlines() if "samples" in line for w in line.split()[2:3]]
                        if got and r is not None:
                            r["listener_received"] = got[-1]
                    except (ProcessLookupError, subprocess.TimeoutExpired, ValueError):
                        lis.kill()
                    lis.wait()
    print(f"Glider Simulator, comet nsb3.mi, {a.hours:g} mission hours per run, best of {a.repeat} "
          f"(machine: {os.cpu_count()} CPUs, load {os.getloadavg()[0]:.1f})")
    # the runner builds the state dict and the truth only when someone watches: the
    # fair baseline for what telemetry itself costs is a do-nothing observer
    base = min(r["wall_s"] / r["cycles"] for r in results["null-observer"])
    base_cpu = min(r["sim_cpu_s"] / r["cycles"] for r in results["null-observer"])
    off = min(r["wall_s"] / r["cycles"] for r in results["off"])  # the issue's "off": nobody watching
    print("wall: the runner's first-to-last-cycle time (includes CPU contention with the sidecar and every other")
    print("process on this machine); sim CPU: this process's CPU per cycle (simulation + sender thread: what a")
    print("run pays when a core is free for the sidecar); sidecar CPU: the sidecar process's CPU per cycle")
    print("after its start-up (imports: ~0.5 s once per run).")
    print("'wall +%' against 'null-observer' (the runner builds its per-cycle state for any observer),")
    print("'vs off' against 'off' (the runner's fast path with nobody watching: the issue's baseline);")
    print("'close s': after the last cycle, until the log is complete and the sidecar gone.")
    print(f"{'configuration':30s} {'cycles/s':>9s} {'wall us':>8s} {'wall +%':>8s} {'vs off':>7s} {'simCPU us':>9s}"
          f" {'CPU +%':>7s} {'sidecar us':>10s} {'close s':>7s}  sidecar report")
    for kind in kinds:
        best = min(results[kind], key=lambda r: r["wall_s"] / r["cycles"])
        per = best["wall_s"] / best["cycles"]
        cpu = min(r["sim_cpu_s"] / r["cycles"] for r in results[kind])
        side = min((r["sidecar_cpu_s"] / r["cycles"] for r in results[kind]), default=0.0)
        rep = best["report"]
        info = "" if not rep else (
            f"cycles {rep.get('cycles')}, mcap msgs {rep.get('mcap_messages')}, puts {rep.get('zenoh_puts')}, "
            f"dropped cycles {rep.get('dropped_cycles')}, hand-off waits {rep.get('handoff_waits')}"
            f" ({rep.get('handoff_wait_s')} s)"
            + (f", listener got {best['listener_received']} states" if "listener_received" in best else ""))
        print(f"{kind:30s} {1 / per:9.0f} {per * 1e6:8.1f} {100 * (per / base - 1):7.1f}% {100 * (per / off - 1):6.1f}%"
              f" {cpu * 1e6:9.1f} {100 * (cpu / base_cpu - 1):6.1f}% {side * 1e6:10.1f} {best['close_s']:7.2f}  {info}")
    print("every run, wall us per cycle (close s):")
    for kind in kinds:
        print(f"  {kind:30s} " + "  ".join(f"{r['wall_s'] / r['cycles'] * 1e6:6.1f} ({r['close_s']:.2f})" for r in results[kind]))
    print(f"simulation-thread cost of TelemetryObserver.on_cycle alone: {sim_side_cost():.2f} us/cycle")
    print("replay pacing (nsb3, 30 min of mission, listener in another process):")
    for r in replay_accuracy(tmp):
        print(f"  rate {r['rate']:6g}: {r['messages']}/{r['of']} messages, simulated {r['sim_span_s']:.1f} s -> "
              f"expected {r['expected_wall_s']:.3f} s, arrivals spanned {r['arrival_span_s']:.3f} s "
              f"({r['error_pct']:+.2f} %)")
    print(json.dumps({k: [{kk: vv for kk, vv in r.items() if kk != 'report'} for r in v] for k, v in results.items()}))
    return 0


if __name__ == "__main__":
    sys.exit(main())
