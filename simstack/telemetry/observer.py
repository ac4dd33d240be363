"""The simulation-side half of telemetry: copy numbers, hand them on, never wait.

:class:`TelemetryObserver` is a :class:`simstack.observer.RunObserver`. Per
cycle it packs ``t_s`` and the documented numeric state fields into float64 bytes
(one ``itemgetter`` and one ``struct.pack``, ~2 us) and notes the string fields
(``x_behavior``) only when they change. Full batches (or any pending cycles
after ``flush_s`` of wall time, so a real-time run streams live) go on a
bounded queue that a thread writes into the sidecar's pipe
(:mod:`simstack.telemetry.sidecar`).

When that queue is full the sidecar is behind. Without an MCAP log (Zenoh
only: a listener may lose samples) the batch is dropped and counted at once.
With a log, the log must be complete, so the simulation waits for room --
but only while the sidecar is alive and making progress: its pipe took a
frame within the last ``stall_s`` (default 3 wall s). A sidecar that died
(broken pipe, exited) is never waited for, and one that made no progress for
``stall_s`` (stopped, hung) holds the flight at most that long once: from
then on batches are dropped and counted at once until it takes a frame
again. Zenoh never pushes back here: the sidecar publishes from its own
thread with congestion control DROP and a queue that drops its oldest.

:func:`telemetry_observers` is the one-call API for scripts::

    with telemetry_observers(glider="g1", mcap_path="logs/g1.mcap") as obs:
        result = fly(mission, observers=obs)
    print(obs.report)   # what the sidecar wrote and published
"""

from __future__ import annotations

import json
import math
import operator
import os
import queue
import struct
import subprocess
import sys
import threading
import time
from dataclasses import asdict
from datetime import datetime, timezone
from pathlib import Path
from typing import Any, Mapping, Sequence

from ..observer import NullObserver
from . import schema as S
from .sidecar import SinkConfig, write_frame


def default_mcap_path(glider: str, logs_dir: str | os.PathLike = "logs") -> Path:
    """``logs/<glider>-<UTC wall time>.mcap`` (wall time: unique per run, sortable)."""
    stamp = datetime.now(timezone.utc).strftime("%Y%m%dT%H%M%S.%fZ")
    return Path(logs_dir) / f"{glider}-{stamp}.mcap"


def _to_float(v: Any) -> float:
    try:
        return float(v)
    except (TypeError, ValueError):
        return math.nan


class TelemetryObserver(NullObserver):
    """Publishes every cycle on Zenoh and logs it to MCAP through a sidecar process.

    ``batch_cycles``: cycles per hand-off; ``flush_s``: the longest a cycle
    waits in the batch (wall s); ``queue_batches``: batches buffered before
    the hand-off waits or drops (covers the sidecar's ~1 s start-up at full
    speed); ``stall_s``: with an MCAP log, how long (wall s) the sidecar may
    make no progress before the hand-off stops waiting for it and drops;
    ``close_timeout_s``: at the end of the run, the longest (wall s) the
    sidecar gets to finish the log before it is killed.
    """

    def __init__(
        self,
        config: SinkConfig,
        *,
        batch_cycles: int = 256,
        flush_s: float = 0.02,
        queue_batches: int = 512,
        close_timeout_s: float = 60.0,
        stall_s: float = 3.0,
        files: Mapping[str, str] | None = None,
    ):
        S.check_glider_name(config.glider)
        self.config = config
        self.files = dict(files or {})
        self.batch_cycles = int(batch_cycles)
        self.flush_s = float(flush_s)
        self.close_timeout_s = float(close_timeout_s)
        if not stall_s >= 0:
            raise ValueError(f"stall_s {stall_s!r}: must be >= 0 wall seconds")
        self.stall_s = float(stall_s)
        #: the log must be complete: a full queue waits for a sidecar that is making progress
        self._wait_for_room = bool(config.mcap_path)
        #: wall time (monotonic s) the sender last took an item or finished a write into the pipe
        self._progress_t = time.monotonic()
        self._full_since = -math.inf  # monotonic s: the queue was found full, no progress since
        self.handoff_waits = 0  # times the simulation waited for room (log on, sidecar behind)
        self.handoff_wait_s = 0.0  # wall s spent waiting
        self.sidecar_stalls = 0  # times the sidecar made no progress for stall_s while the queue was full
        self._q: queue.Queue = queue.Queue(maxsize=int(queue_batches))
        self._proc: subprocess.Popen | None = None
        self._thread: threading.Thread | None = None
        self._get = None
        self._sget = None
        self._row_cls: type | None = None  # the runner's row-backed state type, packed from its row
        self._rowget = None
        self._row_strings = False
        self._parts: list[bytes] = []  # one packed float64 row (t_s, *numeric) per cycle
        self._n = 0  # cycles in the batch
        self._first = 0  # cycle number of the batch's first row
        self._changes: list[tuple[int, tuple]] = []
        self._events: list[tuple[int, float, str, Any]] = []  # (row, t_s, kind, detail) in this batch
        self._last_s: tuple | None = None
        self._t_flush = 0.0
        self._cycle = 0
        self.dropped_cycles = 0
        self.dropped_events = 0
        self.report: dict[str, Any] = {}
        self._started = False
        self._ended = False
        self._pipe_dead = False

    # -- process plumbing ------------------------------------------------------
    def _spawn(self) -> None:
        env = dict(os.environ)
        # the sidecar must import this very simstack, wherever it was imported from
        pkg_root = str(Path(__file__).resolve().parents[2])
        env["PYTHONPATH"] = pkg_root + (os.pathsep + env["PYTHONPATH"] if env.get("PYTHONPATH") else "")
        self._proc = subprocess.Popen(
            [sys.executable, "-m", "simstack.telemetry.sidecar"],
            stdin=subprocess.PIPE, stdout=subprocess.PIPE, env=env, bufsize=0,
        )
        try:  # a bigger pipe lets the sender hand over a whole batch in one go (Linux)
            import fcntl

            fcntl.fcntl(self._proc.stdin.fileno(), 1031, 1 << 20)  # F_SETPIPE_SZ
        except Exception:
            pass
        write_frame(self._proc.stdin, ("cfg", asdict(self.config)))
        self._thread = threading.Thread(target=self._sender, name="simstack-telemetry-sender", daemon=True)
        self._thread.start()

    def _sender(self) -> None:
        out = self._proc.stdin
        while True:
            item = self._q.get()
            # progress = the pipe took the previous frame and this one starts now; a
            # write blocked for stall_s means the sidecar read nothing for that long
            self._progress_t = time.monotonic()
            if item is None:
                break
            if self._pipe_dead:
                continue
            try:
                write_frame(out, item)
            except (BrokenPipeError, OSError, ValueError):
                self._pipe_dead = True
            self._progress_t = time.monotonic()
        try:
            out.close()
        except OSError:
            pass

    def _sidecar_alive(self) -> bool:
        """Running, pipe intact: it can still finish the log."""
        proc = self._proc
        return not self._pipe_dead and proc is not None and proc.poll() is None

    def _sidecar_progressing(self, since: float = -math.inf) -> bool:
        """Alive, pipe intact, and it took a frame within ``stall_s`` (counted from
        ``since`` at the latest, monotonic s): worth waiting for."""
        return self._sidecar_alive() and time.monotonic() - max(self._progress_t, since) < self.stall_s

    def _put(self, item: Any, deadline: float = math.inf) -> bool:
        """Queue ``item``; when full, wait for room while the sidecar makes progress
        (an MCAP log is on) and ``deadline`` (monotonic s) is ahead. True if queued.

        In flight (no deadline) a sidecar already stalled gets no wait at all. At
        the end (a deadline) the stall rule is off: the run is over, nothing is
        held by waiting, and a live sidecar -- stopped and resumed, or starved of
        CPU on a loaded machine for longer than ``stall_s`` -- gets until the
        deadline to finish the log (a stuck one is killed then, as before)."""
        try:
            self._q.put_nowait(item)
            return True
        except queue.Full:
            if not self._wait_for_room:
                return False
        t0 = time.monotonic()
        # the stall clock starts when the queue is first found full after the sidecar's
        # last progress (an idle sender's last write may be long ago), and once run out
        # it stays out until the sidecar takes a frame again
        if self._full_since < self._progress_t:
            self._full_since = t0
        at_end = deadline < math.inf
        since = self._full_since

        def worth_waiting() -> bool:
            return self._sidecar_alive() if at_end else self._sidecar_progressing(since)

        if not worth_waiting():
            return False  # dead or already stalled: no wait at all
        self.handoff_waits += 1
        try:
            while True:
                try:
                    # short slices: the stall test runs between them
                    self._q.put(item, timeout=max(0.0, min(0.05, deadline - time.monotonic())))
                    return True
                except queue.Full:
                    if time.monotonic() >= deadline:
                        return False
                    if not worth_waiting():
                        if self._sidecar_alive():
                            self.sidecar_stalls += 1
                        return False
        finally:
            self.handoff_wait_s += time.monotonic() - t0

    def _offer(self, item: Any, cycles: int = 0, events: int = 0) -> None:
        if not self._put(item):
            self.dropped_cycles += cycles
            self.dropped_events += events

    # -- RunObserver -----------------------------------------------------------
    def on_start(self, meta: Mapping[str, Any]) -> None:
        if self._started:
            return
        self._started = True
        self._spawn()
        m = dict(meta)
        if self.files:  # the mission texts, attached to the log
            m["files"] = {**self.files, **dict(m.get("files") or {})}
        self._q.put(("S", S.jsonable(m)))  # the queue is empty: this never waits
        self._t_flush = time.monotonic()

    def _layout(self, state: Mapping[str, Any]) -> None:
        numeric = [n for n in S.NUMERIC_FIELDS if n in state]
        strings = [n for n in S.STRING_FIELDS if n in state]
        self._numeric = numeric
        self._strings = strings
        g = operator.itemgetter(*numeric) if numeric else (lambda s: ())
        self._get = (lambda s, g=g: (g(s),)) if len(numeric) == 1 else g
        if strings:
            sg = operator.itemgetter(*strings)
            self._sget = (lambda s, sg=sg: (sg(s),)) if len(strings) == 1 else sg
        else:
            self._sget = lambda s: ()
        self._pack = struct.Struct("<%dd" % (1 + len(numeric))).pack
        # the runner's CycleState: pack straight from its record row (C-level tuple
        # indexing, no per-field mapping look-up); any other mapping by name
        self._row_cls = None
        fields, row = getattr(type(state), "fields", None), getattr(state, "row", None)
        if (isinstance(fields, tuple) and isinstance(row, tuple) and len(row) == len(fields)
                and all(n in fields for n in numeric) and set(strings) <= {"x_behavior"}):
            idx = [fields.index(n) for n in numeric]
            rg = operator.itemgetter(*idx) if idx else (lambda r: ())
            self._rowget = (lambda r, rg=rg: (rg(r),)) if len(idx) == 1 else rg
            self._row_strings = bool(strings)
            self._row_cls = type(state)
        try:  # the layout must not be lost: without it the sidecar cannot read a batch
            self._q.put(("L", tuple(numeric), tuple(strings)), timeout=1.0)
        except queue.Full:
            self._pipe_dead = True

    def on_cycle(self, t_s: float, state: Mapping[str, Any]) -> None:
        if not self._started:
            self.on_start({})
        if self._get is None:
            self._layout(state)
        if state.__class__ is self._row_cls:
            try:
                self._parts.append(self._pack(t_s, *self._rowget(state.row)))
            except (TypeError, struct.error):  # a None or a string in a number
                self._parts.append(self._pack(_to_float(t_s), *[_to_float(state.get(n)) for n in self._numeric]))
            s = (state.x_behavior,) if self._row_strings else ()
        else:
            try:
                self._parts.append(self._pack(t_s, *self._get(state)))
            except (KeyError, TypeError, struct.error):  # a field gone missing, a None or a string in a number
                self._parts.append(self._pack(_to_float(t_s), *[_to_float(state.get(n)) for n in self._numeric]))
            try:
                s = self._sget(state)
            except KeyError:
                s = tuple(state.get(n) for n in self._strings)
        if s != self._last_s:
            self._last_s = s
            self._changes.append((self._n, tuple("" if v is None else str(v) for v in s)))
        self._n += 1
        self._cycle += 1
        if self._n >= self.batch_cycles or time.monotonic() - self._t_flush >= self.flush_s:
            self._flush()

    def _flush(self, block_s: float = 0.0) -> None:
        self._t_flush = time.monotonic()
        if not self._n:
            return
        # the batch's events ride in its frame, each at the row it came before: a glider's
        # frequent events (an inflection every few minutes) do not cut the batches short
        item = ("C", self._first, b"".join(self._parts), self._changes, self._events)
        n, n_ev = self._n, len(self._events)
        self._first = self._cycle
        self._parts = []
        self._changes = []
        self._events = []
        self._n = 0
        if block_s > 0:  # the run is over: the last cycles may wait for room (same stall rule)
            if not self._put(item, deadline=time.monotonic() + block_s):
                self.dropped_cycles += n
                self.dropped_events += n_ev
        else:
            self._offer(item, n, n_ev)
        if self.dropped_cycles:  # the next batch must re-announce its strings
            self._last_s = None

    def on_event(self, t_s: float, kind: str, detail: Mapping[str, Any]) -> None:
        if not self._started:
            self.on_start({})
        ev = (float(t_s), str(kind), S.jsonable(dict(detail or {})))
        if not self._n:  # no cycle waiting: the event goes on its own, now
            self._offer(("E", *ev), events=1)
            return
        self._events.append((self._n, *ev))  # after the cycles so far, in order
        if time.monotonic() - self._t_flush >= self.flush_s:
            self._flush()  # a paced run: the event leaves now, not with the next cycle

    def on_end(self, summary: Mapping[str, Any]) -> None:
        if self._ended or not self._started:
            self._ended = True
            return
        self._ended = True
        deadline = time.monotonic() + self.close_timeout_s
        self._wait_for_room = True  # the end frame and the sender's stop must get through
        self._flush(block_s=self.close_timeout_s)
        stats = {"dropped_cycles": self.dropped_cycles, "dropped_events": self.dropped_events,
                 "handoff_waits": self.handoff_waits, "handoff_wait_s": round(self.handoff_wait_s, 3),
                 "sidecar_stalls": self.sidecar_stalls}
        for item in (("X", S.jsonable(dict(summary or {})), stats), None):
            if not self._put(item, deadline=deadline):
                self._pipe_dead = True
                if item is not None:  # the sender must still stop: a dead pipe discards what it gets
                    continue
                try:  # make room for the stop by discarding what a stalled sidecar will never get
                    while True:
                        gone = self._q.get_nowait()
                        if gone is not None and gone[0] == "C":
                            self.dropped_cycles += len(gone[2]) // (8 * (1 + len(self._numeric)))
                except queue.Empty:
                    pass
                try:
                    self._q.put_nowait(None)
                except queue.Full:
                    pass
        self._wait(deadline)

    def _wait(self, deadline: float) -> None:
        if self._thread is not None:
            self._thread.join(max(0.1, deadline - time.monotonic()))
        proc = self._proc
        if proc is None:
            return
        try:  # the sidecar writes one short JSON line: no pipe can fill up while we wait
            proc.wait(timeout=max(0.1, deadline - time.monotonic()))
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()
            self.report["error"] = "sidecar did not finish in time: killed"
        out = proc.stdout.read() if proc.stdout else b""
        if proc.stdout:
            proc.stdout.close()
        lines = [ln for ln in (out or b"").decode(errors="replace").splitlines() if ln.strip()]
        if lines:
            try:
                self.report.update(json.loads(lines[-1]))
            except ValueError:
                self.report["error"] = lines[-1]
        self.report["dropped_cycles"] = max(self.dropped_cycles, int(self.report.get("dropped_cycles", 0) or 0))
        self.report["dropped_events"] = self.dropped_events
        self.report["handoff_waits"] = self.handoff_waits
        self.report["handoff_wait_s"] = round(self.handoff_wait_s, 3)
        self.report["sidecar_stalls"] = self.sidecar_stalls
        self.report["returncode"] = proc.returncode

    def close(self) -> None:
        """End the telemetry if the run did not (an exception before ``on_end``)."""
        if self._started and not self._ended:
            self.on_end({"aborted": "telemetry closed before the run ended"})


class TelemetryObservers(list):
    """The observers :func:`telemetry_observers` made: a list for ``fly(observers=...)``
    and a context manager that closes them (waits for the MCAP file to be complete)."""

    def __init__(self, observers: Sequence[Any], mcap_path: Path | None):
        super().__init__(observers)
        self.mcap_path = mcap_path

    @property
    def report(self) -> dict[str, Any]:
        out: dict[str, Any] = {}
        for o in self:
            out.update(getattr(o, "report", {}) or {})
        return out

    def close(self) -> None:
        for o in self:
            c = getattr(o, "close", None)
            if callable(c):
                c()

    def __enter__(self) -> "TelemetryObservers":
        return self

    def __exit__(self, *exc: Any) -> None:
        self.close()


def telemetry_observers(
    glider: str = "glider",
    mcap_path: str | os.PathLike | None | bool = True,
    zenoh: bool = True,
    connect: Sequence[str] = (),
    listen: Sequence[str] | None = None,
    *,
    zenoh_mode: str = "peer",
    fix_every_s: float = 20.0,
    logs_dir: str | os.PathLike = "logs",
    match_wait_s: float = 1.0,
    files: Mapping[str, str] | None = None,
    mcap_claimed: bool = False,
    usrpwd: tuple[str, str] | None = None,
    **observer_options: Any,
) -> TelemetryObservers:
    """Observers that publish a run on Zenoh and/or log it to MCAP.

    ``mcap_path``: True = :func:`default_mcap_path` under ``logs_dir``, a path,
    or False/None = no log. ``zenoh`` False = no publishing. ``connect`` /
    ``listen``: Zenoh endpoints (``tcp/host:port``); ``listen`` None = loopback
    on a free port. ``fix_every_s``: mission seconds between LocationFix track
    points. ``match_wait_s``: with ``connect``, how long the sidecar waits for
    a subscriber before publishing (the run does not wait: cycles queue).
    ``files``: name -> text of the mission files, attached to the log.
    Raises ValueError for a bad glider name or endpoint.
    """
    from .zsession import check_endpoints

    S.check_glider_name(glider)
    connect = tuple(check_endpoints(connect, "connect"))
    listen = None if listen is None else tuple(check_endpoints(listen, "listen"))
    if mcap_path is True:
        path: Path | None = default_mcap_path(glider, logs_dir)
    elif mcap_path in (None, False):
        path = None
    else:
        path = Path(mcap_path)  # type: ignore[arg-type]
    if path is not None:  # created exclusively and probed now: never overwritten, never lost after the flight
        from simstack.logtargets import claim_new_file

        if not mcap_claimed:  # mcap_claimed: the caller created it (empty) with claim_new_file
            claim_new_file(path, "MCAP log")  # LogTargetError is a ValueError
        elif not (path.is_file() and path.stat().st_size == 0):
            raise ValueError(f"MCAP log {path}: expected the empty file claimed for this run")
    if path is None and not zenoh:
        return TelemetryObservers([], None)
    cfg = SinkConfig(
        glider=glider, zenoh=bool(zenoh), connect=connect, listen=listen, zenoh_mode=zenoh_mode, usrpwd=usrpwd,
        mcap_path=str(path) if path else None, fix_every_s=float(fix_every_s), match_wait_s=float(match_wait_s),
    )
    return TelemetryObservers([TelemetryObserver(cfg, files=files, **observer_options)], path)
