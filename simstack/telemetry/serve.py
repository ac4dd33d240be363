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
import signal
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

#: options a submission may carry, with their checks
_OPTIONS = {
    "speed": "None/'max' (as fast as possible) or a factor x real time > 0",
    "max_hours": "mission hours > 0 (capped by the service's --max-hours)",
    "origin": "[lat, lon] decimal degrees: start position and LMC origin",
    "water_depth_m": "water depth > 0 m",
    "field": "current field: none, uniform:U,V, paper_3d_jet, dimensional_jet",
    "field_t0_days": "field time at mission start >= 0 days",
    "vehicle": "comet or paper",
    "cycle_s": "u_cycle_time > 0 s",
    "cycle_overrun_ms": "how long each cycle runs past u_cycle_time, ms",
    "command_latency_s": "seconds from sensor reading to motors",
    "fix_every_s": "s of mission time between LocationFix points >= 0",
    "mcap": "true (default) or false: write the MCAP log",
}
_SUBMIT_FIELDS = ("mission", "mafiles", "name", "glider", "options")
#: wall s a worker gets to start reading its stdin (a fresh interpreter on a loaded machine can take
#: many seconds), and a worker that answered a cancel gets to close its logs (its telemetry gives
#: the log writer TelemetryObserver.close_timeout_s, 60 s, before killing it) -- ceilings, not waits
_WORKER_CEILING_S = 120.0
_RUN_ID = re.compile(r"^r[0-9]{1,9}$")


class SubmissionError(ValueError):
    """A submission the service refuses; the message goes back to the sender."""


def validate_options(opts: Any, max_hours: float) -> dict[str, Any]:
    """Checked copy of a submission's options (raises SubmissionError naming the option)."""
    if opts is None:
        opts = {}
    if not isinstance(opts, dict):
        raise SubmissionError(f"options: expected an object, got {type(opts).__name__}")
    unknown = sorted(set(opts) - set(_OPTIONS))
    if unknown:
        raise SubmissionError(f"options: unknown {', '.join(unknown)} (known: {', '.join(_OPTIONS)})")
    out = dict(opts)
    if out.get("speed") in ("max", None):
        out["speed"] = None
    from simstack import limits
    from simstack.errors import UserError

    try:  # the limits simstack run checks, worded as it words them (with the option's name)
        limits.check_run({k: out.get(k) for k in limits.RUN_OPTIONS}, label=limits.service_label)
    except UserError as e:
        raise SubmissionError(str(e)) from None
    out["max_hours"] = min(float(out.get("max_hours") or max_hours), max_hours)
    if "origin" in out:
        o = out["origin"]
        if not (isinstance(o, (list, tuple)) and len(o) == 2 and all(isinstance(x, (int, float)) and not isinstance(x, bool) for x in o)
                and -90 < o[0] < 90 and -180 <= o[1] <= 180):
            raise SubmissionError(f"options.origin: expected {_OPTIONS['origin']}, got {o!r}")
    if out.get("vehicle", "comet") not in ("comet", "paper"):
        raise SubmissionError(f"options.vehicle: expected comet or paper, got {out['vehicle']!r}")
    f = out.get("field", "none")
    if not isinstance(f, str) or not re.match(r"^(none|paper_3d_jet|dimensional_jet|uniform:[-+0-9.eE]+,[-+0-9.eE]+)$", f):
        raise SubmissionError(f"options.field: expected {_OPTIONS['field']}, got {f!r}")
    if not isinstance(out.get("mcap", True), bool):
        raise SubmissionError(f"options.mcap: expected true or false, got {out['mcap']!r}")
    return out


def validate_submission(payload: bytes | None, max_bytes: int, max_hours: float) -> dict[str, Any]:
    """Parse and check a submission; the mission is parsed from its text (no file access)."""
    if payload is None or not len(payload):
        raise SubmissionError("empty submission: expected a JSON object with 'mission' (the .mi text)")
    if len(payload) > max_bytes:
        raise SubmissionError(f"submission of {len(payload)} bytes is larger than the service's limit of {max_bytes} bytes")
    try:
        sub = json.loads(payload)
    except (ValueError, UnicodeDecodeError) as e:
        raise SubmissionError(f"submission is not JSON: {e}") from None
    if not isinstance(sub, dict):
        raise SubmissionError(f"submission: expected a JSON object, got {type(sub).__name__}")
    unknown = sorted(set(sub) - set(_SUBMIT_FIELDS))
    if unknown:
        raise SubmissionError(f"submission: unknown field {', '.join(unknown)} (known: {', '.join(_SUBMIT_FIELDS)})")
    text = sub.get("mission")
    if not isinstance(text, str) or not text.strip():
        raise SubmissionError("submission.mission: expected the .mi text as a non-empty string")
    ma = sub.get("mafiles") or {}
    if not isinstance(ma, dict) or not all(isinstance(k, str) and isinstance(v, str) for k, v in ma.items()):
        raise SubmissionError("submission.mafiles: expected an object mapping .ma file names to their text")
    for k in ma:
        if "/" in k.replace("\\", "/").removeprefix("mafiles/") or k.startswith(".") or ".." in k:
            raise SubmissionError(f"submission.mafiles: {k!r} is not a plain .ma file name")
    name = sub.get("name", "mission")
    if not isinstance(name, str) or not re.match(r"^[A-Za-z0-9_\-]{1,64}$", name):
        raise SubmissionError(f"submission.name: expected 1-64 letters, digits, '_' or '-', got {name!r}")
    glider = sub.get("glider")
    if glider is not None:
        try:
            S.check_glider_name(glider)
        except ValueError as e:
            raise SubmissionError(f"submission.glider: {e}") from None
        if glider == "serve":
            raise SubmissionError("submission.glider: 'serve' is the service's own key chunk")
    opts = validate_options(sub.get("options"), max_hours)
    spec = {"mission": text, "mafiles": ma, "name": name, "glider": glider, "options": opts}
    from simstack.errors import UserError

    from .serve_worker import build_run

    try:  # everything simstack run checks before flying: mission at file:line, sensors, limits, field, origin
        build_run(spec)
    except (UserError, ValueError) as e:  # MissionFileError is a ValueError; each names what is wrong
        raise SubmissionError(f"mission refused: {e}") from None
    except Exception as e:  # never raw exception text to the network; the service log has it
        print(f"simstack serve: submission check failed: {type(e).__name__}: {e}", file=sys.stderr, flush=True)
        raise SubmissionError("mission refused: it could not be checked (the service log says why)") from None
    return spec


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


class _RateLimit:
    """Token buckets: per client (best effort: keyed by the id a client declares) and for the service as a whole.

    The whole-service bucket is the hard guarantee -- a client that lies about
    its id still cannot submit faster than ``total_per_min``. A client's
    bucket is per-session state: once it has refilled to its burst it says
    nothing a missing bucket would not, so it is dropped (every fresh session
    has a new id; without this the table grows with every session ever seen).
    """

    #: client buckets kept before the full ones are first swept out (then: twice what a sweep left)
    SWEEP_AT = 256
    #: hard cap: a flood of distinct ids that are all still draining resets the client buckets
    MAX_CLIENTS = 10_000

    def __init__(self, client_per_min: float, total_per_min: float):
        self.client_rate, self.total_rate = client_per_min / 60.0, total_per_min / 60.0
        self.client_burst, self.total_burst = max(1.0, client_per_min), max(1.0, total_per_min)  # a minute's worth
        self._total = (self.total_burst, time.monotonic())
        self._buckets: dict[str, tuple[float, float]] = {}
        self._sweep_at = self.SWEEP_AT
        self._lock = threading.Lock()

    @staticmethod
    def _level(bucket: tuple[float, float], rate: float, burst: float, now: float) -> float:
        level, t = bucket
        return min(burst, level + max(0.0, now - t) * rate)

    def _sweep(self, now: float) -> None:
        self._buckets = {k: b for k, b in self._buckets.items()
                         if self._level(b, self.client_rate, self.client_burst, now) < self.client_burst}
        if len(self._buckets) > self.MAX_CLIENTS:
            self._buckets.clear()
        self._sweep_at = max(self.SWEEP_AT, 2 * len(self._buckets))  # many draining clients: sweep less often

    def clients(self) -> int:
        """Client buckets held now (the per-session state of the rate limit)."""
        return len(self._buckets)

    def take(self, client: str, now: float | None = None) -> None:
        """One submission from ``client``; SubmissionError 'busy' when a bucket is empty. ``now``: monotonic s."""
        now = time.monotonic() if now is None else now
        with self._lock:
            if len(self._buckets) >= self._sweep_at:
                self._sweep(now)
            total = self._level(self._total, self.total_rate, self.total_burst, now)
            if total < 1.0:
                self._total = (total, now)
                raise SubmissionError("busy: the service takes at most "
                                      f"{self.total_rate * 60:g} submissions a minute; try again shortly")
            level = self._level(self._buckets.get(client, (self.client_burst, now)), self.client_rate,
                                self.client_burst, now)
            if level < 1.0:
                self._total = (total, now)
                self._buckets[client] = (level, now)
                raise SubmissionError(f"busy: at most {self.client_rate * 60:g} submissions a minute "
                                      "from one client; try again shortly")
            self._total = (total - 1.0, now)
            self._buckets[client] = (level - 1.0, now)


def _local_endpoint(ep: str) -> str:
    """Where the workers (on this machine) reach the router listening on ``ep``."""
    m = re.match(r"^(tcp|udp)/(.+):(\d+)$", ep)
    if not m or m.group(3) == "0":
        raise ValueError(f"serve --listen {ep!r}: needs a fixed tcp/HOST:PORT (its workers connect to it)")
    host = m.group(2)
    if host in ("0.0.0.0", "[::]", "::"):
        host = "127.0.0.1"
    return f"{m.group(1)}/{host}:{m.group(3)}"


# ---------------------------------------------------------------------------- CLI

def run_cli(args) -> int:
    from ..errors import UserError

    executor = None
    if args.scheduler:  # the runs go to the Dask cluster that also flies ensembles
        from simstack.ensemble.executor import DaskExecutor

        executor = DaskExecutor(args.scheduler)
    try:
        svc = Service(args.listen or [DEFAULT_LISTEN], args.connect or (), workers=args.workers,
                      max_bytes=args.max_bytes, max_hours=args.max_hours, logs_dir=args.logs, config=args.config,
                      max_queued=args.max_queued, client_rate_per_min=args.rate,
                      total_rate_per_min=4 * args.rate, grace_s=args.grace, executor=executor,
                      max_runs_kept=args.keep_runs)
    except ValueError as e:
        raise UserError(str(e)) from None

    def _term(signum, frame):  # docker stop sends SIGTERM: cancel the runs, close cleanly
        svc.stop()

    signal.signal(signal.SIGTERM, _term)
    try:
        svc.serve_forever()
    except ValueError as e:  # the port is taken, a bad endpoint
        raise UserError(str(e)) from None
    except KeyboardInterrupt:
        svc.stop()
        svc.close()
    return 0


def register(sub) -> None:
    from simstack.limits import (GRACE_S, KEPT_RUNS, MAX_HOURS, QUEUED_RUNS, SUBMISSION_BYTES, SUBMISSIONS_PER_MIN,
                                 WORKERS, arg)

    p = sub.add_parser(
        "serve", help="a service on Zenoh that flies submitted missions (submit / status / cancel)",
        description=(f"Fly missions submitted over Zenoh. Queryables: {SUBMIT_KEY} (JSON: mission, mafiles, name, "
                     f"glider, options), {STATUS_KEY}, {CANCEL_KEY}. Each run publishes simstack/<glider>/... "
                     "and logs to <logs>/<glider>.mcap. Listens on loopback unless told otherwise."))
    p.add_argument("--listen", action="append", metavar="ENDPOINT",
                   help=f"Zenoh endpoint to listen on (repeatable; default {DEFAULT_LISTEN}; "
                        "tcp/0.0.0.0:7447 to accept other machines)")
    p.add_argument("--connect", action="append", metavar="ENDPOINT", help="Zenoh router/peer to connect to (repeatable)")
    p.add_argument("--workers", type=arg(WORKERS, integer=True), default=2, help="runs flying at once (default: %(default)s)")
    p.add_argument("--max-bytes", type=arg(SUBMISSION_BYTES, integer=True), default=1_000_000, help="largest submission accepted (default: %(default)s)")
    p.add_argument("--max-hours", type=arg(MAX_HOURS), default=240.0, help="longest mission flown, hours (default: %(default)s)")
    p.add_argument("--scheduler", metavar="ADDRESS",
                   help="fly the runs as tasks on this Dask scheduler (tcp://HOST:8786) instead of local processes")
    p.add_argument("--logs", default="logs/serve", help="directory for the runs' MCAP logs (default: %(default)s)")
    p.add_argument("--config", default=None, metavar="FILE",
                   help="JSON5 Zenoh configuration: access control, user/password authentication, TLS "
                        "(docs/security.md; default: none, loopback only)")
    p.add_argument("--max-queued", type=arg(QUEUED_RUNS, integer=True), default=16, help="runs waiting for a worker before submissions "
                   "are answered 'busy' (default: %(default)s)")
    p.add_argument("--rate", type=arg(SUBMISSIONS_PER_MIN), default=30.0, help="submissions a minute one client may make "
                   "(default: %(default)s; the service as a whole takes 4x that)")
    p.add_argument("--keep-runs", type=arg(KEPT_RUNS, integer=True), default=1000, help="finished runs whose record "
                   "(state, summary, error) status still answers; the oldest is dropped (default: %(default)s)")
    p.add_argument("--grace", type=arg(GRACE_S), default=5.0, help="seconds a cancelled run has to answer the cancel "
                   "before it is killed (a run that answered closes its logs however long a loaded machine takes, "
                   "up to 120 s); shutdown gives all runs one grace period together (default: %(default)s)")
    p.set_defaults(func=run_cli)
