"""``simstack serve``: fly missions submitted over Zenoh, several at once.

The service is a Zenoh *router* (it forwards between the runs and their
watchers, no separate zenohd needed), listening on loopback
(``tcp/127.0.0.1:7447``) unless ``--listen`` says otherwise. Queryables,
each answering one JSON object:

``simstack/serve/submit``  payload: ``{"mission": ".mi text", "mafiles": {"x.ma": "text"},
                           "name": "nsb3", "glider": "optional", "options": {...}}``
                           -> ``{"ok": true, "run": "r1", "glider": ..., "keys": {...}, "mcap": ...}``
``simstack/serve/status``  payload none or ``{"run": "r1"}`` -> ``{"ok": true, "runs": [...]}``
``simstack/serve/cancel``  payload ``{"run": "r1"}`` -> ``{"ok": true, "run": "r1", "state": ...}``

Bad input -- not JSON, too big, unknown field or option, a mission the
parser refuses -- gets an error reply (``reply_err`` with
``{"ok": false, "error": "..."}``) naming what is wrong; the service goes on.
Submissions are text only: no path from the network is ever opened. Each run
flies in its own process (:mod:`simstack.telemetry.serve_worker`) that
publishes on ``simstack/<glider>/...`` through this router and logs to
``<logs>/<glider>.mcap``.
"""

from __future__ import annotations

import json
import os
import re
import subprocess
import sys
import threading
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Sequence

from . import schema as S

from .serve_client import (  # noqa: F401  (the client is part of serve's face: serve.submit, serve.request)
    CANCEL_KEY,
    DEFAULT_LISTEN,
    STATUS_KEY,
    SUBMIT_KEY,
    cancel,
    request,
    status,
    submit,
    zenoh_config_file,
)
from .serve_checks import (  # noqa: F401  (serve.SubmissionError, serve.validate_submission: the service's face)
    SubmissionError,
    _RateLimit,
    validate_options,
    validate_submission,
)

#: wall s a worker gets to start reading its stdin (a fresh interpreter on a loaded machine can take
#: many seconds), and a worker that answered a cancel gets to close its logs (its telemetry gives
#: the log writer TelemetryObserver.close_timeout_s, 60 s, before killing it) -- ceilings, not waits
_WORKER_CEILING_S = 120.0
_RUN_ID = re.compile(r"^r[0-9]{1,9}$")




@dataclass
class Run:
    run: str
    glider: str
    spec: dict[str, Any]
    mcap: str | None
    state: str = "queued"  # queued, running, done, failed, cancelled
    submitted: float = field(default_factory=time.time)
    started: float | None = None
    ended: float | None = None
    progress: dict[str, Any] | None = None
    summary: dict[str, Any] | None = None
    error: str | None = None
    proc: subprocess.Popen | None = None
    cancel_requested: bool = False
    cancel_t: float | None = None  # monotonic s the cancel was sent
    hello_t: float | None = None  # monotonic s the worker said it reads its stdin
    answered: bool = False  # the worker heard the cancel (it is stopping and closing its logs)
    killed: bool = False  # the service killed the worker (it did not end after a cancel)
    watcher: threading.Thread | None = None  # reads the worker's lines, records (and logs) its end

    def retire(self) -> None:
        """A finished run keeps its record (state, times, progress, summary, error) and nothing else.

        The mission and .ma texts, the options and the worker's process (its
        pipes) are dropped: a service that has flown thousands of runs holds
        only their small records, at most ``max_runs_kept`` of them.
        """
        self.spec = {"name": self.spec["name"]}
        proc, self.proc = self.proc, None
        for pipe in (getattr(proc, "stdin", None), getattr(proc, "stdout", None)):
            try:
                if pipe is not None:
                    pipe.close()
            except (OSError, ValueError):
                pass

    def public(self) -> dict[str, Any]:
        return S.jsonable({
            "run": self.run, "glider": self.glider, "name": self.spec["name"], "state": self.state,
            "submitted": self.submitted, "started": self.started, "ended": self.ended,
            "progress": self.progress, "summary": self.summary, "error": self.error, "mcap": self.mcap,
            "keys": {"state": S.state_key(self.glider), "event": S.event_key(self.glider), "alive": S.alive_key(self.glider)},
        })


class Service:
    """The submit/status/cancel queryables and the worker processes behind them."""

    def __init__(self, listen: Sequence[str] = (DEFAULT_LISTEN,), connect: Sequence[str] = (), *,
                 workers: int = 2, max_bytes: int = 1_000_000, max_hours: float = 240.0,
                 logs_dir: str | os.PathLike = "logs/serve", max_runs_kept: int = 1000,
                 config: str | os.PathLike | None = None, max_queued: int = 16,
                 client_rate_per_min: float = 30.0, total_rate_per_min: float = 120.0, grace_s: float = 5.0,
                 executor: Any = None):
        from .zsession import check_endpoints

        self.listen = check_endpoints(listen, "listen")
        self.connect = check_endpoints(connect, "connect")
        if not self.listen:
            raise ValueError("serve needs at least one --listen endpoint (its workers connect to it)")
        self.worker_endpoint = _local_endpoint(self.listen[0])
        if workers < 1 or max_bytes < 1 or not max_hours > 0:
            raise ValueError("--workers, --max-bytes and --max-hours must be positive")
        self.workers = int(workers)
        self.max_bytes = int(max_bytes)
        self.max_hours = float(max_hours)
        self.logs_dir = Path(logs_dir)
        self.max_runs_kept = max_runs_kept
        self.config = Path(config) if config is not None else None
        if self.config is not None and not self.config.is_file():
            raise ValueError(f"--config {self.config}: no such file (a JSON5 Zenoh configuration, see docs/security.md)")
        if max_runs_kept < 1:
            raise ValueError(f"--keep-runs {max_runs_kept}: expected at least 1 (the finished runs status answers for)")
        if max_queued < 0 or not client_rate_per_min > 0 or not total_rate_per_min > 0 or not grace_s > 0:
            raise ValueError("--max-queued must be >= 0; the rates and the grace period must be positive")
        self.max_queued = int(max_queued)
        self.grace_s = float(grace_s)
        self._rate = _RateLimit(client_rate_per_min, total_rate_per_min)
        self.runs: dict[str, Run] = {}
        self._lock = threading.RLock()
        self._stop = threading.Event()
        self.session = None
        self._queryables: list[Any] = []
        self.executor = executor  # None: a local process per run; else e.g. simstack.ensemble.executor.DaskExecutor
        self._busy_at = self._trimmed_at = time.monotonic()  # last query or run end; last heap trim

    # -- zenoh -----------------------------------------------------------------
    def open(self) -> None:
        import zenoh

        # a --config file (JSON5: access_control, transport/auth/usrpwd, TLS; docs/security.md) is the base;
        # mode, endpoints and scouting are simstack's
        conf = zenoh_config_file(self.config) if self.config is not None else zenoh.Config()
        conf.insert_json5("mode", '"router"')
        conf.insert_json5("listen/endpoints", json.dumps(self.listen))
        conf.insert_json5("connect/endpoints", json.dumps(self.connect))
        conf.insert_json5("scouting/multicast/enabled", "false")
        from .zsession import open_config, tune_transport

        # the router's queue towards each subscriber drops on its own (DROP travels
        # with the sample): it needs the same room as the publishers' queues
        tune_transport(conf)
        # no shared memory: with it (zenoh's default) the router fills a 16 MiB pool of its own and maps a
        # segment of every local client that sends more than 3 kB (a submission is ~11 kB) -- RSS a
        # long-lived service never gets back; over TCP on loopback a submission costs microseconds more
        conf.insert_json5("transport/shared_memory/enabled", "false")

        self._usrpwd = None  # with user/password authentication the workers log in as the service itself
        try:
            user, pw = json.loads(conf.get_json("transport/auth/usrpwd/user")), json.loads(conf.get_json("transport/auth/usrpwd/password"))
            if user and pw:
                self._usrpwd = (user, pw)
        except Exception:
            pass
        from .serve_worker import preload

        preload()  # the submission check's flight software, loaded before the first client waits for it
        self.session = open_config(conf, what=f"router, listen {self.listen}")
        if self._usrpwd is not None:  # refused, the workers would fly every run with no telemetry
            from .zsession import AuthenticationError, check_login

            try:
                check_login(self.worker_endpoint, self._usrpwd, f"--config {self.config}")
            except AuthenticationError:
                self.session.close()
                users = conf.get_json("transport/auth/usrpwd/dictionary_file")
                raise ValueError(f"--config {self.config}: authentication failed for the service's own user "
                                 f"{self._usrpwd[0]!r} (its workers log in with it): the users file {users} must hold "
                                 f"the line {self._usrpwd[0]}:<the password in {self.config.name}>") from None
        for key, fn in ((SUBMIT_KEY, self._on_submit), (STATUS_KEY, self._on_status), (CANCEL_KEY, self._on_cancel)):
            self._queryables.append(self.session.declare_queryable(key, self._wrap(fn)))

    def _wrap(self, fn):
        def handler(query) -> None:
            self._busy_at = time.monotonic()
            try:
                payload = query.payload.to_bytes() if query.payload is not None else None
                if fn == self._on_submit:  # rate limit before any parsing: a flood costs nothing
                    si = query.source_info
                    self._rate.take(str(si.source_id.zid) if si is not None and si.source_id is not None else "anonymous")
                reply = fn(payload)
                query.reply(query.key_expr, json.dumps(S.jsonable(reply)).encode())
            except SubmissionError as e:
                _log_line(f"refused {query.key_expr}: {e}")
                query.reply_err(json.dumps({"ok": False, "error": str(e)}).encode())
            except Exception as e:  # never let a query take the service down
                _log_line(f"error {query.key_expr}: {type(e).__name__}: {e}")
                query.reply_err(json.dumps({"ok": False, "error": f"internal error: {type(e).__name__}: {e}"}).encode())
        return handler

    # -- queries ---------------------------------------------------------------
    def _on_submit(self, payload: bytes | None) -> dict[str, Any]:
        with self._lock:
            queued = sum(r.state == "queued" for r in self.runs.values())
        if queued >= self.max_queued:
            raise SubmissionError(f"busy: {queued} runs already queued (the service's limit is {self.max_queued}); "
                                  "try again when one has started")
        sub = validate_submission(payload, self.max_bytes, self.max_hours)
        from simstack.logtargets import LogTargetError, claim_unique

        with self._lock:
            rid = self._new_run_id()
            glider = sub["glider"] or f"{sub['name']}-{rid}"
            active = {r.glider for r in self.runs.values() if r.state in ("queued", "running")}
            if glider in active:
                raise SubmissionError(f"submission.glider: {glider!r} is already flying here")
            mcap = None
            if sub["options"].get("mcap", True):
                try:  # never overwrite: an earlier run's nsb3-r1.mcap stays, this one is nsb3-r1-2.mcap
                    mcap = str(claim_unique(self.logs_dir, glider, ".mcap", "MCAP log"))
                except LogTargetError as e:
                    print(f"simstack serve: {e}", file=sys.stderr, flush=True)
                    raise SubmissionError("the service cannot write its MCAP log now; try again later") from None
            run = Run(rid, glider, sub, mcap)
            self.runs[rid] = run
            self._trim()
        _log_line(f"submit {rid}: {glider} ({len(sub['mafiles'])} mafiles)" + (f" -> {mcap}" if mcap else ""))
        self._schedule()
        return {"ok": True, **run.public()}

    def _on_status(self, payload: bytes | None) -> dict[str, Any]:
        rid = self._run_id(payload, required=False)
        with self._lock:
            if rid is not None:
                if rid not in self.runs:
                    raise SubmissionError(f"status: no run {rid!r} (the service remembers its last "
                                          f"{self.max_runs_kept} finished runs)")
                runs = [self.runs[rid].public()]
            else:
                runs = [r.public() for r in self.runs.values()]
            active = sum(r.state == "running" for r in self.runs.values())
        return {"ok": True, "runs": runs, "workers": self.workers, "running": active}

    def _on_cancel(self, payload: bytes | None) -> dict[str, Any]:
        rid = self._run_id(payload, required=True)
        with self._lock:
            run = self.runs.get(rid)
            if run is None:
                raise SubmissionError(f"cancel: no run {rid!r}")
            if run.state == "queued":
                run.state, run.ended = "cancelled", time.time()
                run.retire()
            elif run.state == "running" and run.proc is not None and not run.cancel_requested:
                self._ask_to_cancel(run)
                threading.Thread(target=self._reap, args=(run, run.proc), daemon=True).start()
            return {"ok": True, **run.public()}

    def _ask_to_cancel(self, run: Run, at: float | None = None) -> None:
        """Tell a worker to stop (``at``: the monotonic s the grace period counts from)."""
        run.cancel_requested = True
        run.cancel_t = time.monotonic() if at is None else at
        try:
            run.proc.stdin.write(b"cancel\n")
            run.proc.stdin.flush()
        except (OSError, ValueError):
            pass

    def _reap(self, run: Run, proc: Any) -> None:
        """Kill a cancelled worker that is hung, never one that is slow.

        Hung: it has not answered the cancel ``grace_s`` after it could first
        read it (its ``hello``: a worker still starting on a loaded machine has
        not read the cancel yet), or it answered and has not ended
        ``_WORKER_CEILING_S`` later. A worker that answered is closing its logs:
        killing it then would cut its MCAP short for nothing. ``proc``: the
        worker's process, taken under the lock (a run that ends is retired: its
        ``proc`` becomes None)."""
        asked = run.cancel_t or time.monotonic()

        def ended() -> bool:
            return proc.poll() is not None

        ok = _until(lambda: ended() or run.hello_t is not None, asked + _WORKER_CEILING_S)
        ok = ok and _until(lambda: ended() or run.answered, max(asked, run.hello_t or asked) + self.grace_s)
        ok = ok and _until(ended, time.monotonic() + _WORKER_CEILING_S)
        if not ok and not ended():
            with self._lock:
                run.killed = True
            proc.kill()  # first: the log line after it may block on a full stderr
            _log_line(f"kill {run.run}: {run.glider}: " + ("it did not answer the cancel within the grace period "
                      f"({self.grace_s:g} s)" if not run.answered else
                      f"it answered the cancel but had not ended {_WORKER_CEILING_S:g} s later"))

    def _new_run_id(self) -> str:
        """``r<N>``, unique across restarts: claimed with O_EXCL as ``<logs>/.runs/r<N>``."""
        d = self.logs_dir / ".runs"
        d.mkdir(parents=True, exist_ok=True)
        if not hasattr(self, "_n"):
            self._n = max((int(p.name[1:]) for p in d.iterdir() if _RUN_ID.match(p.name)), default=0)
        while True:
            self._n += 1
            try:
                os.close(os.open(d / f"r{self._n}", os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o644))
                return f"r{self._n}"
            except FileExistsError:
                continue

    @staticmethod
    def _run_id(payload: bytes | None, required: bool) -> str | None:
        if not payload:
            if required:
                raise SubmissionError('expected {"run": "r<N>"}')
            return None
        if len(payload) > 10_000:
            raise SubmissionError("request too large")
        try:
            d = json.loads(payload)
        except (ValueError, UnicodeDecodeError) as e:
            raise SubmissionError(f"request is not JSON: {e}") from None
        rid = d.get("run") if isinstance(d, dict) else None
        if not isinstance(rid, str) or not _RUN_ID.match(rid):
            raise SubmissionError(f'expected {{"run": "r<N>"}}, got {payload[:200]!r}')
        return rid

    # -- workers ---------------------------------------------------------------
    def _trim(self) -> None:
        done = [r for r in self.runs.values() if r.state in ("done", "failed", "cancelled")]
        for r in done[: max(0, len(self.runs) - self.max_runs_kept)]:
            del self.runs[r.run]

    def _schedule(self) -> None:
        with self._lock:
            running = sum(r.state == "running" for r in self.runs.values())
            for run in self.runs.values():
                if running >= self.workers or self._stop.is_set():
                    break
                if run.state == "queued":
                    self._start(run)
                    running += 1

    def _start(self, run: Run) -> None:
        env = dict(os.environ)
        pkg_root = str(Path(__file__).resolve().parents[2])
        env["PYTHONPATH"] = pkg_root + (os.pathsep + env["PYTHONPATH"] if env.get("PYTHONPATH") else "")
        job = {**run.spec, "glider": run.glider, "mcap_path": run.mcap, "connect": [self.worker_endpoint],
               "usrpwd": self._usrpwd}  # on stdin, never on a command line
        if self.executor is not None:  # a task on the Dask cluster, with Popen's stdin/stdout/wait
            run.proc = self.executor.start(job)
            run.state, run.started = "running", time.time()
            run.spec = {k: v for k, v in run.spec.items() if k not in ("mission", "mafiles")}
            run.watcher = threading.Thread(target=self._watch, args=(run,), daemon=True)
            run.watcher.start()
            return
        run.proc = subprocess.Popen([sys.executable, "-m", "simstack.telemetry.serve_worker"],
                                    stdin=subprocess.PIPE, stdout=subprocess.PIPE, env=env)
        run.proc.stdin.write((json.dumps(job) + "\n").encode())
        run.proc.stdin.flush()
        run.state, run.started = "running", time.time()
        # the worker has the texts now: the service keeps no mission text (memory returns after runs)
        run.spec = {k: v for k, v in run.spec.items() if k not in ("mission", "mafiles")}
        run.watcher = threading.Thread(target=self._watch, args=(run,), daemon=True)
        run.watcher.start()

    def _watch(self, run: Run) -> None:
        result = None
        for line in run.proc.stdout:
            try:
                msg = json.loads(line)
            except ValueError:
                continue
            if not isinstance(msg, dict):
                continue
            with self._lock:
                if "progress" in msg:
                    run.progress = msg["progress"]
                elif "hello" in msg:
                    run.hello_t = time.monotonic()
                elif "cancelling" in msg:
                    run.answered = True
                elif "result" in msg:
                    result = msg["result"]
        rc = run.proc.wait()
        with self._lock:
            if result is None and run.killed:  # cancelled, it hung: the service killed it
                run.state, run.error = "cancelled", "killed: the worker did not end after the cancel (its log may be incomplete)"
            elif result is None:
                run.state, run.error = "failed", f"worker exited with code {rc} and no result"
            else:  # the worker's own word: a cancel that came as the mission ended leaves it done
                run.state = result.get("state", "failed")
                run.summary = result.get("summary")
                run.error = result.get("error")
            run.ended, self._busy_at = time.time(), time.monotonic()
            _log_line(f"end {run.run}: {run.glider} {run.state}" + (f": {run.error}" if run.error else ""))
            run.retire()
        self._schedule()

    # -- life ------------------------------------------------------------------
    def serve_forever(self) -> None:
        self.open()
        print(f"simstack serve: listening on {', '.join(self.listen)}; queryables {SUBMIT_KEY}, {STATUS_KEY}, "
              f"{CANCEL_KEY}; {self.workers} workers", file=sys.stderr, flush=True)
        try:
            while not self._stop.wait(0.5):
                self._give_back_memory()
        finally:
            self.close()

    #: quiet seconds after a burst before freed memory is returned to the OS; and at most this long under load
    TRIM_IDLE_S, TRIM_EVERY_S = 2.0, 30.0

    def _give_back_memory(self, now: float | None = None) -> bool:
        """After a burst (queries, run ends), return the C heap's free pages to the OS: RSS falls back.

        Python frees a submission's objects at once, but glibc keeps the pages
        in the arena of the Zenoh thread that parsed it; ``malloc_trim`` (see
        :mod:`simstack.heap`) hands them back. Done once the service has been
        quiet for TRIM_IDLE_S, or every TRIM_EVERY_S under steady load; True
        when it trimmed. ``now``: monotonic s.
        """
        from simstack import heap

        now = time.monotonic() if now is None else now
        busy, trimmed = self._busy_at, self._trimmed_at
        if busy <= trimmed or (now - busy < self.TRIM_IDLE_S and now - trimmed < self.TRIM_EVERY_S):
            return False
        self._trimmed_at = now
        heap.trim()
        return True

    def stop(self) -> None:
        self._stop.set()

    def close(self) -> None:
        now = time.monotonic()  # one grace period for all workers, not one each: the same start, reaped at once
        with self._lock:
            runs = [(r, r.proc, r.watcher) for r in self.runs.values() if r.state == "running" and r.proc is not None]
            for r, _, _ in runs:
                if not r.cancel_requested:
                    self._ask_to_cancel(r, at=now)
        reapers = [threading.Thread(target=self._reap, args=(r, proc), daemon=True) for r, proc, _ in runs]
        for t in reapers:
            t.start()
        for t in reapers:
            t.join()
        for _, proc, watcher in runs:  # every run's end recorded and logged before the service goes
            proc.wait()
            if watcher is not None:
                watcher.join(_WORKER_CEILING_S)
        for q in self._queryables:
            q.undeclare()
        if self.session is not None:
            self.session.close()
        if self.executor is not None:
            self.executor.close()


def _until(pred, deadline: float, step_s: float = 0.05) -> bool:
    """Poll ``pred`` until it is true (True) or ``deadline`` (monotonic s) passes (False)."""
    while not pred():
        if time.monotonic() >= deadline:
            return False
        time.sleep(step_s)
    return True


def _log_line(msg: str) -> None:
    """The service's log: one line per submit, end and error, on stderr (docker logs shows it)."""
    print(f"simstack serve: {time.strftime('%Y-%m-%dT%H:%M:%SZ', time.gmtime())} {msg}", file=sys.stderr, flush=True)


def _local_endpoint(ep: str) -> str:
    """Where the workers (on this machine) reach the router listening on ``ep``."""
    m = re.match(r"^(tcp|udp)/(.+):(\d+)$", ep)
    if not m or m.group(3) == "0":
        raise ValueError(f"serve --listen {ep!r}: needs a fixed tcp/HOST:PORT (its workers connect to it)")
    host = m.group(2)
    if host in ("0.0.0.0", "[::]", "::"):
        host = "127.0.0.1"
    return f"{m.group(1)}/{host}:{m.group(3)}"
