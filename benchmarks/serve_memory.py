"""Does ``simstack serve`` keep its memory bounded? RSS of a real service process under short sessions and submissions.

Starts ``simstack serve`` on a free loopback port (its own process, as a
user would), then

(a) ``--sessions`` short client sessions (default 1000), each opening a
    session, sending one status query with a ~11 kB payload (larger than the
    status request limit: the service reads it and answers with an error, as
    it would a stray client) and closing;
(b) ``--submissions`` submissions (default 600) of comet's nsb3 with its
    .ma files (~11 kB), each from a fresh session; every ``--fly-every``-th
    flies ``--max-hours``, the others are cancelled once accepted (most
    while queued), so the run table fills with finished runs of both kinds
    in minutes; a "busy" reply is retried;

then idles. It prints the service's RSS (the service process alone; its
worker processes separately) at the start, after each phase and after 10 s
and 30 s idle, and the figures against the targets of issue 23: RSS <= 150
MB after the phases and back within 20 MB of its start after idle. Exit 1
when a target is not met.

Run: ``python benchmarks/serve_memory.py`` (3-6 minutes on 2 busy cores;
``--secure`` for docs/serve-secure.json5 with a logged-in pilot,
``--fly-every 1`` to fly every submission, ``--pad-kb 920`` for big
submissions, ``--submissions 100`` for a quicker look).
"""

from __future__ import annotations

import argparse
import json
import os
import signal
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from simstack.telemetry import serve  # noqa: E402

TARGET_MB = 150.0
RETURN_MB = 20.0


def _rss_proc_mb(pid: int) -> float:
    """VmRSS of one process from /proc, MB (0 when it has gone)."""
    try:
        for line in Path(f"/proc/{pid}/status").read_text().split("\n"):
            if line.startswith("VmRSS:"):
                return int(line.split()[1]) / 1024.0
    except OSError:
        pass
    return 0.0


def rss_mb(pid: int) -> tuple[float, float, int]:
    """(service RSS MB, sum of its children's RSS MB, number of children)."""
    try:
        import psutil
    except ImportError:
        psutil = None
    if psutil is not None:
        try:
            p = psutil.Process(pid)
            kids = p.children(recursive=True)
            own = p.memory_info().rss / 2**20
            total = 0.0
            for k in kids:
                try:
                    total += k.memory_info().rss / 2**20
                except psutil.NoSuchProcess:
                    pass
            return own, total, len(kids)
        except psutil.NoSuchProcess:
            return 0.0, 0.0, 0
    kids = []
    for d in Path("/proc").iterdir():
        if d.name.isdigit():
            try:
                if int((d / "stat").read_text().rsplit(")", 1)[1].split()[1]) == pid:
                    kids.append(int(d.name))
            except (OSError, IndexError, ValueError):
                pass
    return _rss_proc_mb(pid), sum(_rss_proc_mb(k) for k in kids), len(kids)


class Service:
    """A ``simstack serve`` process on a free port; its log drained (and counted) by a thread."""

    def __init__(self, tmp: Path, workers: int, config: str | None):
        import socket

        with socket.socket() as s:
            s.bind(("127.0.0.1", 0))
            port = s.getsockname()[1]
        self.ep = f"tcp/127.0.0.1:{port}"
        cmd = [sys.executable, "-m", "simstack", "serve", "--listen", self.ep, "--logs", str(tmp / "logs"),
               "--workers", str(workers), "--max-queued", "8", "--rate", "1000000", "--grace", "5"]
        if config:
            cmd += ["--config", config]
        env = dict(os.environ, PYTHONPATH=str(REPO) + os.pathsep + os.environ.get("PYTHONPATH", ""))
        self.proc = subprocess.Popen(cmd, stderr=subprocess.PIPE, env=env, cwd=tmp)
        first = self.proc.stderr.readline().decode()
        if "listening on" not in first:
            self.proc.kill()
            raise SystemExit(f"simstack serve did not start: {first.strip()} {self.proc.stderr.read().decode()[-2000:]}")
        self.lines = 0
        threading.Thread(target=self._drain, daemon=True).start()

    def _drain(self) -> None:
        for _ in self.proc.stderr:
            self.lines += 1

    def rss(self) -> tuple[float, float, int]:
        return rss_mb(self.proc.pid)

    def stop(self) -> None:
        self.proc.send_signal(signal.SIGTERM)
        try:
            self.proc.wait(timeout=60)
        except subprocess.TimeoutExpired:
            self.proc.kill()


def _report(label: str, svc: Service, t0: float, rows: list) -> float:
    own, kids, n = svc.rss()
    rows.append((label, own))
    print(f"{time.monotonic() - t0:7.1f} s  {label:<34} service RSS {own:7.1f} MB   workers: {n} holding {kids:6.1f} MB",
          flush=True)
    return own


def phase_sessions(svc: Service, n: int, kw: dict) -> dict:
    """n fresh client sessions, one status query each with a ~11 kB payload."""
    payload = (b'{"run": "r1", "pad": "' + b"x" * 11_000 + b'"}')
    out: dict[str, int] = {}
    for _ in range(n):
        r = serve.request(serve.STATUS_KEY, payload, connect=[svc.ep], timeout_s=60, **kw)
        k = "ok" if r.get("ok") else (r.get("error") or "?")[:40]
        out[k] = out.get(k, 0) + 1
    return out


def phase_submissions(svc: Service, n: int, max_hours: float, fly_every: int, kw: dict, pad_kb: int = 0) -> dict:
    """n submissions of nsb3 (fresh session each), retried while the service says busy; every ``fly_every``-th
    flies, the others are cancelled as soon as they are accepted (most while queued, some just started); then
    wait until no run is queued or running."""
    mi = (REPO / "missions" / "comet" / "missions" / "nsb3.mi").read_text() + ("# " + "x" * pad_kb * 1000 + "\n" if pad_kb else "")
    ma = {p.name: p.read_text() for p in sorted((REPO / "missions" / "comet" / "mafiles").glob("*.ma"))}
    opts = {"max_hours": max_hours, "speed": None, "water_depth_m": 45, "origin": [54.3161, 7.4098]}
    counts: dict[str, int] = {"accepted": 0, "busy retries": 0}
    for i in range(n):
        while True:
            r = serve.submit(mi, ma, "nsb3", options=opts, connect=[svc.ep], timeout_s=60, **kw)
            if r.get("ok"):
                counts["accepted"] += 1
                if not fly_every or i % fly_every:
                    serve.cancel(r["run"], connect=[svc.ep], timeout_s=60, **kw)
                break
            if not str(r.get("error", "")).startswith("busy"):
                raise SystemExit(f"submission refused: {r.get('error')}")
            counts["busy retries"] += 1
            time.sleep(0.25)
    deadline = time.monotonic() + 600
    while True:
        s = serve.status(connect=[svc.ep], timeout_s=60, **kw)
        states: dict[str, int] = {}
        for run in s.get("runs", []):
            states[run["state"]] = states.get(run["state"], 0) + 1
        if not (states.get("queued") or states.get("running")) or time.monotonic() > deadline:
            break
        time.sleep(1.0)
    counts["runs the service remembers"] = len(s.get("runs", []))
    counts.update({f"state {k}": v for k, v in sorted(states.items())})
    counts["status reply kB"] = len(json.dumps(s)) // 1000
    failed = [run.get("error") for run in s.get("runs", []) if run["state"] == "failed"]
    if failed:
        counts["a failed run's error"] = failed[0]
    return counts


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--sessions", type=int, default=1000)
    ap.add_argument("--submissions", type=int, default=600)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--max-hours", type=float, default=0.002, help="mission hours each run flies (default 0.002)")
    ap.add_argument("--fly-every", type=int, default=10,
                    help="fly every N-th submission, cancel the others once accepted (default 10; 1: fly all, 0: none)")
    ap.add_argument("--pad-kb", type=int, default=0,
                    help="kB of comment added to each mission text (e.g. 920: issue 16's 931 kB submissions)")
    ap.add_argument("--secure", action="store_true",
                    help="serve with docs/serve-secure.json5 (login + access control); the clients log in as a pilot")
    args = ap.parse_args()
    rows: list = []
    with tempfile.TemporaryDirectory() as tmp:
        config, kw = None, {}
        if args.secure:
            config = str(Path(tmp) / "serve-secure.json5")
            Path(config).write_text((REPO / "docs" / "serve-secure.json5").read_text())
            (Path(tmp) / "users.txt").write_text("simstack-service:change-me\npilot:pilot-pw\n")
            (Path(tmp) / "pilot.json5").write_text('{ transport: { auth: { usrpwd: { user: "pilot", password: "pilot-pw" } } } }')
            kw = {"config": str(Path(tmp) / "pilot.json5")}
        svc = Service(Path(tmp), args.workers, config)
        t0 = time.monotonic()
        try:
            time.sleep(1.0)
            start = _report("start", svc, t0, rows)
            print("   ", phase_sessions(svc, args.sessions, kw), flush=True)
            after_a = _report(f"after {args.sessions} sessions", svc, t0, rows)
            print("   ", phase_submissions(svc, args.submissions, args.max_hours, args.fly_every, kw, args.pad_kb), flush=True)
            after_b = _report(f"after {args.submissions} submissions", svc, t0, rows)
            time.sleep(10)
            idle10 = _report("after 10 s idle", svc, t0, rows)
            time.sleep(20)
            idle30 = _report("after 30 s idle", svc, t0, rows)
        finally:
            svc.stop()
    peak_after = max(after_a, after_b)
    ok1, ok2 = peak_after <= TARGET_MB, idle30 - start <= RETURN_MB
    print(f"target: RSS <= {TARGET_MB:.0f} MB after the phases: {peak_after:.1f} MB  {'met' if ok1 else 'NOT met'}")
    print(f"target: within {RETURN_MB:.0f} MB of the start after idle: {idle30 - start:+.1f} MB "
          f"(10 s: {idle10 - start:+.1f} MB)  {'met' if ok2 else 'NOT met'}")
    return 0 if ok1 and ok2 else 1


if __name__ == "__main__":
    sys.exit(main())
