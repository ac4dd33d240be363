"""``simstack listen``: the stand-in for "other tools" on the Zenoh side.

Subscribes to a key expression (default every simstack glider), prints one
compact line per glider every ``--interval`` seconds and every event, and can
write what it received as JSON lines (``--jsonl``: key, replay flag, wall
arrival time, the payload text unchanged) or into an MCAP (``--record``).
``--count`` / ``--timeout`` let it end by itself.
"""

from __future__ import annotations

import json
import math
import sys
import time
from pathlib import Path
from typing import IO, Any

from . import schema as S


def _fmt_line(key: str, d: dict[str, Any]) -> str:
    def g(name: str, fmt: str = "{:.1f}", scale: float = 1.0) -> str:
        v = d.get(name)
        return "-" if v is None else fmt.format(v * scale)

    hours = (d.get("t_s") or 0.0) / 3600.0
    return (
        f"{d.get('glider', key)} t={hours:7.3f} h cyc={d.get('cycle')} depth={g('m_depth')} m "
        f"hdg={g('m_heading', '{:.0f}', 180 / math.pi)}/{g('c_heading', '{:.0f}', 180 / math.pi)} deg "
        f"dr=({g('m_x_lmc', '{:.0f}')},{g('m_y_lmc', '{:.0f}')}) true=({g('xs_x_lmc', '{:.0f}')},{g('xs_y_lmc', '{:.0f}')}) m "
        f"err={g('x_dr_error_m', '{:.0f}')} m beh={d.get('x_behavior')} wpt={d.get('x_wpt_index')}"
    )


def _log_ns(key: str, d: dict[str, Any]) -> int:
    """Recording's log time: the payload's own simulation clock (ns since 1970)."""
    ts = d.get("timestamp")
    if isinstance(ts, dict):
        return int(ts.get("sec", 0)) * 1_000_000_000 + int(ts.get("nsec", 0))
    t = d.get("m_present_time")
    if t is None:
        t = d.get("t_s") or 0.0
    return int(round(float(t) * 1e9))


def listen(
    keyexpr: str = f"{S.KEY_ROOT}/**",
    *,
    connect=(),
    listen_endpoints=None,
    mode: str = "peer",
    count: int | None = None,
    timeout_s: float | None = None,
    interval_s: float = 1.0,
    jsonl: IO[str] | None = None,
    record: str | None = None,
    quiet: bool = False,
    out: IO[str] = sys.stdout,
    progress: dict[str, Any] | None = None,
    config_file: str | None = None,
) -> dict[str, Any]:
    """Receive until ``count`` samples or ``timeout_s``; return counts per key.

    ``progress``: a dict kept up to date with ``received`` (readable after an interrupt).
    ``config_file``: a JSON5 Zenoh configuration, e.g. the credentials for a simstack serve --config."""
    import zenoh

    from .zsession import open_session

    record_error: list[str] = []
    log = _open_record(record, record_error)
    try:
        session = open_session(connect, listen_endpoints, mode, config_file=config_file)
    except BaseException:
        if log is not None:
            log.close()
        raise
    sub = session.declare_subscriber(keyexpr, zenoh.handlers.FifoChannel(1 << 17))
    print(f"simstack listen: subscribed to {keyexpr}", file=sys.stderr, flush=True)
    h = _Handler(jsonl, log, quiet, out, interval_s)
    received, per_key = 0, {}
    t_start = t_jflush = h.t_line = time.monotonic()
    ended_by = "count"
    # polling with a back-off: 0.5 ms after a sample, doubling to 10 ms while nothing
    # comes (the channel holds 131072 samples; a 2 kHz poll alone cost ~5 % of a core)
    idle_s = 0.0005
    keep = jsonl is not None or log is not None or not quiet  # anything to do with a payload?
    try:
        while count is None or received < count:
            sample = sub.try_recv()
            now = time.monotonic()
            if sample is None:
                if jsonl is not None and now - t_jflush > 0.2:
                    jsonl.flush()
                    t_jflush = now
                if timeout_s is not None and now - t_start >= timeout_s:
                    ended_by = "timeout"
                    break
                h.print_due(now)
                time.sleep(idle_s)
                idle_s = min(0.01, idle_s * 2.0)
                continue
            idle_s = 0.0005
            key = str(sample.key_expr)
            received += 1
            per_key[key] = per_key.get(key, 0) + 1
            if progress is not None:
                progress["received"] = received
            if not keep:  # counting only (--quiet, no --jsonl/--record): nothing more to read
                continue
            h.take(key, sample)
            h.print_due(now)
    finally:
        if jsonl is not None:
            jsonl.flush()
        if log is not None:
            log.close()
        sub.undeclare()
        session.close()
    result: dict[str, Any] = {"received": received, "per_key": per_key, "ended_by": ended_by}
    if log is not None:
        result["recorded"] = log.kept_messages
        result["record_error"] = record_error[0] if record_error else None
    return result


def _open_record(record: str | None, record_error: list[str]):
    """The ``--record`` MCAP, or None; a write error (a full disk) is said once and the listener goes on."""
    if not record:
        return None
    from .mcaplog import McapLog

    def stopped(message: str) -> None:
        record_error.append(message)
        print(f"simstack listen: {message}", file=sys.stderr, flush=True)

    return McapLog(record, on_error=stopped)


class _Handler:
    """What ``listen`` does with each sample: its JSON line, its MCAP record, its printed line."""

    def __init__(self, jsonl: IO[str] | None, log, quiet: bool, out: IO[str], interval_s: float) -> None:
        self.jsonl, self.log, self.quiet, self.out, self.interval_s = jsonl, log, quiet, out, interval_s
        self.t_line = 0.0  # when the latest states were last printed (monotonic s)
        self.cids: dict[str, int] = {}
        self.latest: dict[str, tuple[str, dict]] = {}  # the newest state per key, printed every interval

    def take(self, key: str, sample) -> None:
        payload = sample.payload.to_bytes()
        att = sample.attachment
        replay = att is not None and att.to_bytes() == S.REPLAY_ATTACHMENT
        if self.jsonl is not None:
            self.jsonl.write(json.dumps({"key": key, "replay": replay, "t_wall": time.time(),
                                         "payload": payload.decode(errors="replace")}, separators=(",", ":")) + "\n")
        d: dict[str, Any] = {}
        if self.log is not None or not self.quiet:
            try:
                d = json.loads(payload)
            except ValueError:
                d = {}
        if self.log is not None:
            self._record(key, d, payload)
        if not self.quiet:
            if key.endswith("/state"):
                self.latest[key] = (d.get("glider", key), d)
            elif key.endswith("/event"):
                print(f"{d.get('glider', key)} t={(d.get('t_s') or 0) / 3600:7.3f} h EVENT {d.get('kind')} "
                      f"{json.dumps(d.get('detail'))}" + (" (replay)" if replay else ""), file=self.out, flush=True)

    def _record(self, key: str, d: dict, payload: bytes) -> None:
        try:
            cid = self.cids.get(key)
            if cid is None:
                cid = self.cids[key] = self.log.channel(key)
            self.log.add(cid, _log_ns(key, d), payload)
            self.log.maybe_flush()
        except ValueError:  # not a simstack topic: nothing to record it as
            pass

    def print_due(self, now: float) -> None:
        """Every ``interval_s``: one line per glider, its newest state."""
        if self.quiet or now - self.t_line < self.interval_s:
            return
        self.t_line = now
        for key, (_glider, d) in sorted(self.latest.items()):
            print(_fmt_line(key, d), file=self.out, flush=True)
        self.latest.clear()


def _open_error(msg: str, listen_eps) -> str:
    """One line for a session that could not open: a busy port says who holds it and what to do."""
    if "Address already in use" in msg or "address in use" in msg.lower():
        port = next((str(e).rsplit(":", 1)[-1] for e in (listen_eps or ()) if ":" in str(e)), "7447")
        return f"another listener holds {port}; use --connect"
    return msg.split(" at /", 1)[0]  # Zenoh appends its Rust source path: not the pilot's business


def run_cli(args) -> int:
    from ..errors import UserError

    fh = None
    if args.record:  # claimed before subscribing: an earlier recording is never overwritten
        from simstack.logtargets import LogTargetError, claim_new_file

        try:
            claim_new_file(args.record, "--record")
        except LogTargetError as e:
            raise UserError(str(e)) from None
    try:
        if args.jsonl:
            try:
                fh = sys.stdout if args.jsonl == "-" else open(args.jsonl, "w", encoding="utf-8")
            except OSError as e:  # checked before subscribing: a folder that is not there, a file that is
                raise UserError(f"--jsonl {args.jsonl}: cannot create ({e.strerror})") from None
        listen_eps = args.listen
        if not args.connect and not listen_eps:
            from . import LOCAL_ENDPOINT

            listen_eps = [LOCAL_ENDPOINT]  # where simstack run connects by default
        progress: dict[str, Any] = {"received": 0}
        try:
            res = listen(
                progress=progress,
                keyexpr=args.keyexpr, connect=args.connect or (), listen_endpoints=listen_eps,
                mode=args.mode, count=args.count, timeout_s=args.timeout, interval_s=args.interval,
                jsonl=fh, record=args.record, quiet=args.quiet or args.jsonl == "-", config_file=args.config,
            )
        except ValueError as e:  # bad endpoint or key expression, or the port is taken
            raise UserError(_open_error(str(e), listen_eps)) from None
        except KeyboardInterrupt:
            print(f"simstack listen: {progress['received']} samples (interrupted)", file=sys.stderr, flush=True)
            raise
    finally:
        if fh is not None and fh is not sys.stdout:
            fh.close()
    rec = f", {res['recorded']} recorded in {args.record}" if args.record else ""
    print(f"simstack listen: {res['received']} samples ({res['ended_by']}){rec}", file=sys.stderr, flush=True)
    if res.get("record_error"):  # the recording stopped midway (said when it happened): not the job asked for
        return 1
    if args.count is not None and res["received"] < args.count:
        return 1
    return 0


def register(sub) -> None:
    from simstack.limits import LISTEN_S, SAMPLE_COUNT, STATUS_PERIOD_S, arg

    p = sub.add_parser(
        "listen", help="subscribe to simstack telemetry and print / record it",
        description="Subscribe to simstack telemetry. Without --connect/--listen it listens on "
                    "tcp/127.0.0.1:7447, where simstack run connects by default; to watch a "
                    "simstack serve on this machine use --connect tcp/127.0.0.1:7447.")
    p.add_argument("keyexpr", nargs="?", default=f"{S.KEY_ROOT}/**", help="Zenoh key expression (default: %(default)s)")
    add_zenoh_arguments(p)
    p.add_argument("--count", type=arg(SAMPLE_COUNT, integer=True), default=None, metavar="N", help="stop after N samples (exit 1 if fewer arrive)")
    p.add_argument("--timeout", type=arg(LISTEN_S), default=None, metavar="S", help="stop after S seconds")
    p.add_argument("--interval", type=arg(STATUS_PERIOD_S), default=1.0, metavar="S", help="status line period per glider (s)")
    p.add_argument("--jsonl", metavar="FILE", help="write every sample as a JSON line ('-' = stdout)")
    p.add_argument("--record", metavar="FILE.mcap", help="also record the samples into an MCAP file")
    p.add_argument("--quiet", action="store_true", help="no status lines")
    p.add_argument("--config", metavar="FILE", help="JSON5 Zenoh configuration, e.g. the credentials for a "
                   "simstack serve --config: { transport: { auth: { usrpwd: { user: ..., password: ... } } } } "
                   "(docs/security.md); with --connect it connects once, so a refused login is an error (exit 2)")
    p.set_defaults(func=run_cli)


def add_zenoh_arguments(p) -> None:
    """--connect / --listen / --mode, shared by listen, replay and serve."""
    p.add_argument("--connect", action="append", metavar="ENDPOINT", help="Zenoh endpoint to connect to, e.g. tcp/127.0.0.1:7447 (repeatable)")
    p.add_argument("--listen", action="append", metavar="ENDPOINT", help="Zenoh endpoint to listen on (default: loopback, free port; repeatable)")
    p.add_argument("--mode", choices=("peer", "client"), default="peer", help="Zenoh session mode (default: %(default)s)")
