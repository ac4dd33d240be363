"""The telemetry sidecar: a process that encodes, publishes and logs a run.

Why a separate process: the simulator flies a ~65 us cycle, and encoding a
40-field JSON state, a Zenoh put and an MCAP write cost ~40 us in CPython;
done in the simulation's process (even on a thread: the GIL) that would slow
the run by more than half. The simulation only copies each cycle's numbers
into a flat float64 buffer (~1-2 us) and hands full batches through a pipe;
this process, on another core, does the rest. It opens its own Zenoh session
(sessions must never cross a fork) and owns the MCAP file.

It is started with ``python -m simstack.telemetry.sidecar`` (not
``multiprocessing``, which would re-import the caller's ``__main__``) and
reads length-prefixed pickles from stdin, written by
:class:`simstack.telemetry.observer.TelemetryObserver` -- a private protocol
between two modules of this package, never exposed to the network. At EOF
(the simulation ended or died) it finishes the MCAP file and leaves; its last
stdout line is a JSON report (messages written, samples put, errors).
"""

from __future__ import annotations

import collections
import json
import math
import os
import pickle
import struct
import sys
import threading
import time
from dataclasses import asdict, dataclass, field
from typing import Any, BinaryIO, Mapping, Sequence

import numpy as np


from . import schema as S
from .sidecar_order import fix_rows, publishing_order, track_inserts

_LEN = struct.Struct("<I")


@dataclass
class SinkConfig:
    """What the sidecar does for one run (picklable, sent first)."""

    glider: str = "glider"
    zenoh: bool = True
    connect: tuple[str, ...] = ()
    listen: tuple[str, ...] | None = None  # None: loopback, free port
    zenoh_mode: str = "peer"
    #: (user, password) for a router with user/password authentication (simstack serve --config)
    usrpwd: tuple[str, str] | None = None
    mcap_path: str | None = None
    #: seconds of simulation time between LocationFix messages (0 = every cycle);
    #: the map needs the track, not every 4-s cycle, and each message costs ~10 us here
    fix_every_s: float = 20.0
    #: wait up to this long (wall s) for a matching subscriber after connecting,
    #: so a listener that is already up does not miss the first cycles
    match_wait_s: float = 1.0
    chunk_size: int = 256 * 1024
    flush_every_messages: int = 1000
    flush_interval_s: float = 1.0
    liveliness: bool = True
    #: payloads waiting for the publishing thread before new ones are dropped
    zenoh_queue: int = 50_000
    #: at the end, wall seconds the publisher may take to send its backlog (a
    #: stalled subscriber makes each put wait ~1 ms) before the rest is dropped
    drain_s: float = 2.0
    #: niceness added to this process (0 = none): telemetry is background work, so
    #: where cores are scarce the scheduler favours the simulation; the log stays
    #: complete (the hand-off waits for a sidecar that is behind but progressing)
    nice: int = 10
    #: test hook, 0 in real use: wall seconds this process sleeps before each cycle
    #: batch -- a sidecar slower than the simulation, like one starved of CPU, so
    #: tests can show that the MCAP log still gets every cycle (the hand-off waits)
    slow_batch_s: float = 0.0
    extra: dict[str, Any] = field(default_factory=dict)


def write_frame(out: BinaryIO, obj: Any) -> None:
    data = pickle.dumps(obj, protocol=pickle.HIGHEST_PROTOCOL)
    out.write(_LEN.pack(len(data)))
    out.write(data)


def read_frame(inp: BinaryIO) -> Any:
    head = inp.read(4)
    if len(head) < 4:
        raise EOFError
    (n,) = _LEN.unpack(head)
    data = inp.read(n)
    if len(data) < n:
        raise EOFError
    return pickle.loads(data)


class Sink:
    """Encodes cycles and events once, puts them on Zenoh and into the MCAP log."""

    def __init__(self, cfg: SinkConfig):
        self.cfg = cfg
        self.glider = S.check_glider_name(cfg.glider)
        self.keys = S.glider_keys(self.glider)
        self.report: dict[str, Any] = {
            "glider": self.glider, "cycles": 0, "events": 0, "fixes": 0, "zenoh_puts": 0,
            "zenoh_errors": 0, "zenoh_dropped": 0, "mcap_messages": 0, "mcap_path": cfg.mcap_path, "dropped_cycles": 0,
        }
        self.session = None
        self.zenoh_stuck = False
        self.pubs: list[Any] = []
        self.token = None
        self.log = None
        self._cids: list[int] = []
        self.encoder: S.StateEncoder | None = None
        self.numeric: tuple[str, ...] = ()
        self.strings: tuple[str, ...] = ()
        self.epoch0: float | None = None
        self._last_fix_t = -math.inf
        self._last_present = None
        self._pending_events: list[tuple] = []
        self._next_cycle = 0
        if cfg.mcap_path:
            from .mcaplog import McapLog

            try:
                self.log = McapLog(
                    cfg.mcap_path, chunk_size=cfg.chunk_size,
                    flush_every_messages=cfg.flush_every_messages, flush_interval_s=cfg.flush_interval_s,
                    on_error=self._log_failed,
                )
                self._cids = [self.log.channel(k) for k in self.keys]
            except OSError as e:  # no log, but the run is still published
                self.log = None
                self.report["mcap_error"] = f"{cfg.mcap_path}: {e.strerror or e}"
                print(f"simstack telemetry: cannot write the MCAP log {self.report['mcap_error']}", file=sys.stderr, flush=True)
        if cfg.zenoh:
            self._start_zenoh()

    def _log_failed(self, message: str) -> None:
        """The MCAP log stopped (a full disk ...): said once, here; the run goes on publishing."""
        self.report["mcap_error"] = message
        print(f"simstack telemetry: {message}", file=sys.stderr, flush=True)

    # -- zenoh ---------------------------------------------------------------
    # Publishing runs on its own thread with a bounded queue: opening a session
    # towards a peer that is up but not answering (a stopped listener) takes the
    # open timeout (10 s), and the MCAP log must not wait for that.
    def _start_zenoh(self) -> None:
        # full -> the oldest payload goes: a listener that wakes up wants the present
        self._zq: collections.deque = collections.deque(maxlen=max(1, int(self.cfg.zenoh_queue)))
        self._zappended = 0
        self._zdeadline = math.inf
        self._zcv = threading.Condition()
        self._zstop = False
        self._zthread = threading.Thread(target=self._zenoh_loop, name="simstack-zenoh", daemon=True)
        self._zthread.start()

    def _open_zenoh(self) -> None:
        import zenoh

        from .zsession import open_session

        self.session = open_session(self.cfg.connect, self.cfg.listen, self.cfg.zenoh_mode,
                                    usrpwd=tuple(self.cfg.usrpwd) if self.cfg.usrpwd else None)
        # DROP: a slow or stalled subscriber loses samples, this process never waits on it
        self.pubs = [
            self.session.declare_publisher(
                k, congestion_control=zenoh.CongestionControl.DROP, reliability=zenoh.Reliability.RELIABLE,
                encoding=zenoh.Encoding.APPLICATION_JSON,
            )
            for k in self.keys
        ]
        if self.cfg.liveliness:
            self.token = self.session.liveliness().declare_token(S.alive_key(self.glider))
        if self.cfg.connect and self.cfg.match_wait_s > 0:
            self.report["match_wait_s"] = self._wait_for_match(self.cfg.match_wait_s)

    def _wait_for_match(self, wait_s: float) -> float | None:
        """Wait up to ``wait_s`` (wall s) until a subscriber matches any of our keys.

        A listener that subscribed before the run (to ``simstack/**``, only the
        state, or only the events) must not miss the first cycles; meanwhile the
        payloads queue here (the simulation never waits). Returns the wait (s),
        None when nobody matched in time (the run publishes anyway)."""
        t0 = time.monotonic()
        t_end = t0 + wait_s
        while time.monotonic() < t_end:
            try:
                if any(p.matching_status.matching for p in self.pubs):
                    time.sleep(0.05)  # the listener's other declarations (event, fix) arrive in the same burst
                    return round(time.monotonic() - t0, 3)
            except Exception:  # matching status unavailable: publish without waiting
                return None
            time.sleep(0.01)
        return None

    def _zenoh_loop(self) -> None:
        try:
            self._open_zenoh()
        except Exception as e:
            self.report["zenoh_error"] = str(e)
            print(f"simstack telemetry: zenoh: {e}", file=sys.stderr, flush=True)
            self.pubs = []
        q, cv = self._zq, self._zcv
        pop = q.popleft
        while True:
            with cv:
                while not q and not self._zstop:
                    cv.wait(0.5)
                if not q and self._zstop:
                    break
            puts = [p.put for p in self.pubs]
            k = 0
            if not puts:
                q.clear()
            while q:  # deque append/popleft are atomic: the encoder thread appends meanwhile
                i, payload = pop()
                try:
                    puts[i](payload)
                    k += 1
                except Exception:
                    self.report["zenoh_errors"] += 1
                if not k & 255 and time.monotonic() > self._zdeadline:
                    q.clear()  # a stalled subscriber: give up on the backlog at the end
            self.report["zenoh_puts"] += k
            if self._zstop and time.monotonic() > self._zdeadline:
                q.clear()
                break

    def _put(self, i: int, payload: bytes) -> None:
        if not self.cfg.zenoh:
            return
        self._zq.append((i, payload))
        self._zappended += 1

    def _kick(self) -> None:
        """Wake the publishing thread once per batch, not per message."""
        if self.cfg.zenoh:
            with self._zcv:
                self._zcv.notify()

    def _log(self, i: int, log_ns: int, payload: bytes) -> None:
        if self.log is not None:
            self.log.add(self._cids[i], log_ns, payload)

    # -- messages from the simulation -----------------------------------------
    def start(self, meta: Mapping[str, Any]) -> None:
        """Run metadata -> MCAP metadata ``run`` and attachments for the mission files."""
        start = meta.get("start_epoch_s", meta.get("start_time"))
        if isinstance(start, (int, float)) and math.isfinite(start):
            self.epoch0 = float(start)
        if self.log is None:
            return
        files = meta.get("files") or {}
        plain = {k: v for k, v in meta.items() if k != "files"}
        plain["glider"] = self.glider
        self.log.add_metadata("run", plain)
        if isinstance(files, Mapping):
            for name, text in files.items():
                data = text.encode("utf-8", "replace") if isinstance(text, str) else bytes(text)  # a lone surrogate lost them all
                self.log.add_attachment(str(name), data, "text/plain")
        self.log.add_attachment(
            "run_config.json", json.dumps(S.jsonable(plain), indent=1, sort_keys=True).encode(), "application/json"
        )

    def layout(self, numeric: Sequence[str], strings: Sequence[str]) -> None:
        self.numeric, self.strings = tuple(numeric), tuple(strings)
        self.encoder = S.StateEncoder(self.glider, self.numeric, self.strings)
        idx = {n: i for i, n in enumerate(self.numeric)}
        self._col = {n: idx.get(n) for n in ("m_present_time", "m_lat", "m_lon", "m_depth", "xs_lat", "xs_lon", "xs_depth")}
        self._fix = {w: S.FixEncoder(self.glider, w) for w in ("true", "dr")}

    def cycles(self, first_cycle: int, raw: bytes, changes: Sequence[tuple[int, tuple]],
               events: Sequence[tuple[int, float, str, Mapping[str, Any]]] = ()) -> None:
        """A batch: rows of (t_s, *numeric) float64; ``changes`` = (row, string values) when they
        changed; ``events`` = (row, t_s, kind, detail), each raised before that row's cycle."""
        enc = self.encoder
        if enc is None:  # cannot happen with our observer; never crash the log over it
            self.report["unreadable_batches"] = self.report.get("unreadable_batches", 0) + 1
            return
        width = 1 + len(self.numeric)
        arr = np.frombuffer(raw, dtype=np.float64).reshape(-1, width)
        n = arr.shape[0]
        if n == 0:
            return
        if first_cycle > self._next_cycle:
            self.report["dropped_cycles"] += first_cycle - self._next_cycle
        self._next_cycle = first_cycle + n
        t = arr[:, 0]
        vals = arr[:, 1:]
        c = self._col
        pt = vals[:, c["m_present_time"]] if c["m_present_time"] is not None else None
        if self.epoch0 is None:
            if pt is not None and math.isfinite(pt[0]):
                self.epoch0 = float(pt[0] - t[0])
            else:
                self.epoch0 = 0.0
        log_ns = np.round((self.epoch0 + t) * 1e9).astype(np.int64).tolist()
        # every state payload of the batch at once (runs of equal values formatted once)
        payloads = enc.encode_batch(first_cycle, t, vals, changes)
        tl = t.tolist()
        cols = [(ch_i, which, c[la], c[lo], c[de]) for ch_i, which, (la, lo, de) in (
            (2, "true", ("xs_lat", "xs_lon", "xs_depth")), (3, "dr", ("m_lat", "m_lon", "m_depth")))
            if c[la] is not None and c[lo] is not None]
        fix_at: list[int] = []
        if cols:
            fix_at, self._last_fix_t = fix_rows(tl, self._last_fix_t, self.cfg.fix_every_s)
        # what goes after a row's state: its track points, then the events raised before the next cycle
        inserts = track_inserts(vals, fix_at, [(ch_i, self._fix[w], la, lo, de) for ch_i, w, la, lo, de in cols],
                                log_ns)
        self.report["fixes"] += sum(len(fx) for _, _, fx in inserts)
        for pos, t_ev, kind, detail in events:
            inserts.append((min(int(pos), n) - 1, 1, [(1, *self._event_message(t_ev, kind, detail))]))
        self.report["events"] += len(events)
        chans, times, datas = publishing_order(inserts, n, log_ns, payloads)
        if self.cfg.zenoh:
            self._zq.extend(zip(chans, datas))  # full: the oldest go
            self._zappended += len(datas)
        if self.log is not None:
            cids = self._cids
            self.log.add_many([cids[k] for k in chans], times, datas)
        if pt is not None:
            self._last_present = float(pt[-1])
        self._last_t = tl[-1]
        self.report["cycles"] += n
        self._kick()
        if self.log is not None:
            self.log.maybe_flush()

    def _event_message(self, t_s: float, kind: str, detail: Mapping[str, Any]) -> tuple[int, bytes]:
        """(log time ns, payload) of an event."""
        epoch0 = self.epoch0 if self.epoch0 is not None else 0.0
        present = epoch0 + t_s if self.epoch0 is not None else None
        return int(round((epoch0 + t_s) * 1e9)), S.encode_event(self.glider, t_s, present, kind, detail)

    def event(self, t_s: float, kind: str, detail: Mapping[str, Any]) -> None:
        ns, payload = self._event_message(t_s, kind, detail)
        self._put(1, payload)
        self._log(1, ns, payload)
        self._kick()
        self.report["events"] += 1

    def end(self, summary: Mapping[str, Any], stats: Mapping[str, Any]) -> None:
        self.report["dropped_cycles"] = max(self.report["dropped_cycles"], int(stats.get("dropped_cycles", 0)))
        self.report["dropped_events"] = int(stats.get("dropped_events", 0))
        for k in ("handoff_waits", "handoff_wait_s", "sidecar_stalls"):  # how often the log made the run wait
            if k in stats:
                self.report[k] = stats[k]
        if self.log is not None:
            self.report["mcap_messages"] = self.log.messages  # every message is in by now (metadata is not one)
            self.log.add_metadata("summary", dict(summary))
            self.log.add_metadata("telemetry", {k: v for k, v in self.report.items()})

    def close(self) -> None:
        if self.log is not None:
            self.log.close()  # a failed write is in report["mcap_error"] (_log_failed)
            self.report["mcap_messages"] = self.log.messages
            self.report["mcap_kept_messages"] = self.log.kept_messages
        if self.cfg.zenoh:
            with self._zcv:
                self._zdeadline = time.monotonic() + self.cfg.drain_s
                self._zstop = True
                self._zcv.notify()
            # the open alone can take its timeout (10 s) towards a peer that does not answer
            t = time.perf_counter()
            self._zthread.join(self.cfg.drain_s + 1.0)
            r = self.report
            r["zenoh_join_s"] = round(time.perf_counter() - t, 3)
            r["zenoh_dropped"] = self._zappended - r["zenoh_puts"] - r["zenoh_errors"]
            if self._zthread.is_alive():
                self.zenoh_stuck = True
                return
        if self.session is not None:
            time.sleep(0.05)  # let the last batch (1 ms batching) leave before the session closes
            # closing towards a stalled peer waits for its link (seconds): give it a
            # moment, then leave anyway -- the log is complete, the process exit
            # drops the link and with it the liveliness token
            closer = threading.Thread(target=self._close_zenoh, daemon=True)
            closer.start()
            closer.join(1.0)
            if closer.is_alive():
                self.zenoh_stuck = True

    def _close_zenoh(self) -> None:
        try:
            if self.token is not None:
                self.token.undeclare()
            for p in self.pubs:
                p.undeclare()
            self.session.close()
        except Exception:
            pass


def main(argv: Sequence[str] | None = None) -> int:
    """The sidecar process: a configuration frame, then batches until the end frame or EOF; the report
    as one JSON line on stdout."""
    inp = sys.stdin.buffer
    try:
        first = read_frame(inp)
    except EOFError:
        return 0
    if not (isinstance(first, tuple) and first[0] == "cfg"):
        print("simstack telemetry sidecar: expected a configuration frame first", file=sys.stderr)
        return 2
    cfg = SinkConfig(**first[1])
    if cfg.nice:
        # telemetry is background work: where cores are scarce the scheduler should
        # favour the simulation; this process catches up from its queue
        try:
            os.nice(int(cfg.nice))
        except OSError:
            pass
    try:
        sink = Sink(cfg)
    except Exception as e:  # bad endpoint, unwritable log path: say so, the run itself goes on
        print(f"simstack telemetry: cannot start: {e}", file=sys.stderr)
        json.dump({"error": str(e)}, sys.stdout)
        sys.stdout.write("\n")
        # drain the pipe so the simulation's sender never blocks on us
        try:
            while inp.read(1 << 16):
                pass
        except Exception:
            pass
        return 1
    t_begin = time.perf_counter()
    cpu_begin = time.process_time()  # after imports and start-up
    t_busy = 0.0
    try:
        t_busy = _serve_frames(sink, inp, max(0.0, float(cfg.slow_batch_s)))
    finally:
        _finish(sink, t_busy, t_begin, cpu_begin)
    return 0


def _serve_frames(sink: Sink, inp: BinaryIO, slow_s: float) -> float:
    """Hand each frame to the sink until the end frame or EOF; returns the seconds spent on them.

    One bad message must not cost the rest of the log: it is counted, and said once per kind of error.
    """
    t_busy = 0.0
    said: set[str] = set()
    while True:
        try:
            msg = read_frame(inp)
        except EOFError:
            sink.report["ended_by"] = "eof"
            return t_busy
        tag = msg[0]
        t_in = time.perf_counter()
        try:
            if tag == "C":
                if slow_s:
                    time.sleep(slow_s)
                sink.cycles(msg[1], msg[2], msg[3], msg[4] if len(msg) > 4 else ())
            elif tag == "L":
                sink.layout(msg[1], msg[2])
            elif tag == "E":
                sink.event(msg[1], msg[2], msg[3])
            elif tag == "S":
                sink.start(msg[1])
            elif tag == "X":
                sink.end(msg[1], msg[2])
                sink.report["ended_by"] = "end"
                return t_busy
        except Exception as e:
            sink.report["errors"] = sink.report.get("errors", 0) + 1
            sink.report["last_error"] = f"{tag}: {type(e).__name__}: {e}"
            if sink.report["last_error"] not in said:  # the same error every batch: one line, counted
                said.add(sink.report["last_error"])
                print(f"simstack telemetry: {sink.report['last_error']}", file=sys.stderr, flush=True)
        t_busy += time.perf_counter() - t_in


def _finish(sink: Sink, t_busy: float, t_begin: float, cpu_begin: float) -> None:
    """Close the sink and print its report (with the time and CPU it took) as one JSON line."""
    t_close = time.perf_counter()
    sink.close()
    sink.report["busy_s"] = round(t_busy, 4)
    sink.report["close_s"] = round(time.perf_counter() - t_close, 4)
    sink.report["alive_s"] = round(time.perf_counter() - t_begin, 4)
    sink.report["cpu_s"] = round(time.process_time(), 4)  # this process's CPU, all threads
    sink.report["cpu_run_s"] = round(time.process_time() - cpu_begin, 4)  # without imports / start-up
    try:
        sys.stdout.write(json.dumps(S.jsonable(sink.report)) + "\n")
        sys.stdout.flush()
    except (BrokenPipeError, OSError):  # the simulation is gone: nobody to tell
        sink.zenoh_stuck = True  # and exit without flushing stdout again
    if sink.zenoh_stuck:  # a thread still inside zenoh (open/close): do not wait for it at exit
        os._exit(0)


if __name__ == "__main__":
    sys.exit(main())
