"""``simstack replay FILE.mcap``: put a logged run back on Zenoh, paced as it flew.

The payloads are the logged bytes, unchanged, on the logged topics (which
are the live key expressions); each sample carries the attachment
:data:`simstack.telemetry.schema.REPLAY_ATTACHMENT` -- the only thing that
tells a replay from the live run. Message ``i`` leaves at
``t0 + (log_time_i - log_time_0) / rate`` (absolute schedule: sleeping errors
do not accumulate); ``rate`` None is as fast as possible. Unlike a live run a
replay has nothing to protect from a slow subscriber, so it publishes with
congestion control BLOCK (nothing dropped) unless ``drop`` is asked for.
A log cut short (a killed run, a full disk) replays up to its last complete chunk, and says so.
"""

from __future__ import annotations

import sys
import time
from pathlib import Path
from typing import Any, Callable, Sequence

from . import schema as S


def _rate_type():
    """``--rate``'s argparse type: 'max' (None) or a factor x real time within ``limits.SPEED`` (as ``run --speed``)."""
    from simstack.limits import SPEED, arg

    return arg(SPEED, words={"max": None})


def parse_rate(text: str) -> float | None:
    """``max`` -> None, else a factor x real time (ValueError naming ``--rate`` outside ``limits.SPEED``)."""
    from argparse import ArgumentTypeError

    try:
        return _rate_type()(text)
    except ArgumentTypeError as e:
        raise ValueError(f"--rate {text!r}: {e}") from None


def replay(
    path: str | Path,
    rate: float | None = 1.0,
    *,
    connect: Sequence[str] = (),
    listen: Sequence[str] | None = None,
    mode: str = "peer",
    wait_subscriber_s: float = 2.0,
    drop: bool = False,
    topics: Sequence[str] | None = None,
    on_message: Callable[[str, bytes, int], None] | None = None,
) -> dict[str, Any]:
    """Republish the log at ``rate`` x real time; return counts and the wall span.

    ``on_message(topic, payload, log_time_ns)``: also called for each message as it
    leaves (e.g. the Foxglove live view of ``--foxglove``)."""
    import zenoh

    from .mcaplog import read_log
    from .zsession import open_session

    log = read_log(path)
    msgs = [m for m in log.messages if topics is None or m.topic in topics]
    session = open_session(connect, listen, mode)
    cc = zenoh.CongestionControl.DROP if drop else zenoh.CongestionControl.BLOCK
    pubs: dict[str, Any] = {}
    tokens = []
    try:
        for topic in dict.fromkeys(m.topic for m in msgs):
            pubs[topic] = session.declare_publisher(
                topic, congestion_control=cc, reliability=zenoh.Reliability.RELIABLE,
                encoding=zenoh.Encoding.APPLICATION_JSON,
            )
        gliders = sorted({t.split("/")[1] for t in pubs if t.startswith(S.KEY_ROOT + "/") and t.count("/") >= 2})
        for g in gliders:
            tokens.append(session.liveliness().declare_token(S.alive_key(g)))
        if connect and wait_subscriber_s > 0 and pubs:
            first = next(iter(pubs.values()))
            t_end = time.monotonic() + wait_subscriber_s
            while time.monotonic() < t_end and not first.matching_status.matching:
                time.sleep(0.01)
            time.sleep(0.05)
        att = S.REPLAY_ATTACHMENT
        t0 = time.perf_counter()
        ns0 = msgs[0].log_time_ns if msgs else 0
        for m in msgs:
            if rate is not None:
                wait = t0 + (m.log_time_ns - ns0) * 1e-9 / rate - time.perf_counter()
                if wait > 0:
                    time.sleep(wait)
            pubs[m.topic].put(m.data, attachment=att)
            if on_message is not None:
                on_message(m.topic, m.data, m.log_time_ns)
        wall = time.perf_counter() - t0
        time.sleep(0.05)  # let the last batch leave before the session closes
    finally:
        for t in tokens:
            t.undeclare()
        for p in pubs.values():
            p.undeclare()
        session.close()
    span = (msgs[-1].log_time_ns - msgs[0].log_time_ns) * 1e-9 if msgs else 0.0
    return {"messages": len(msgs), "sim_span_s": span, "wall_s": wall, "complete_log": log.complete,
            "log_error": log.error}


def default_connect(connect: Sequence[str] | None, listen: Sequence[str] | None) -> list[str]:
    """Like ``simstack run``: connect to where ``simstack listen`` listens unless told otherwise."""
    from . import LOCAL_ENDPOINT

    if connect:
        return list(connect)
    return [] if listen else [LOCAL_ENDPOINT]


def run_cli(args) -> int:
    """Replay each named log in turn (a shell glob may name several), connecting like ``simstack run``."""
    from ..errors import UserError

    rate = args.rate  # the option's type parsed it (None: 'max')
    paths = [Path(f) for f in args.file]
    for path in paths:
        if not path.is_file():
            raise UserError(f"{path}: no such file")
    connect = default_connect(args.connect, args.listen)
    view = None
    if args.foxglove is not None:
        from .foxglove import FoxgloveView, parse_address

        try:
            host, port = parse_address(args.foxglove)
            view = FoxgloveView("replay", host, port, fix_every_s=0.0)
        except ValueError as e:
            raise UserError(str(e)) from None
        print(f"simstack replay: Foxglove live view on {view.url}", file=sys.stderr, flush=True)
    try:
        for path in paths:
            try:
                res = replay(
                    path, rate, connect=connect, listen=args.listen or None, mode=args.mode,
                    wait_subscriber_s=args.wait, drop=args.drop,
                    on_message=None if view is None else _to_foxglove(view),
                )
            except ValueError as e:  # not an MCAP file, bad endpoint
                raise UserError(f"{path}: {e}") from None
            note = ("" if res["complete_log"] else
                    f" (log cut short, {res['log_error']}: replayed up to its last complete chunk)")
            print(
                f"simstack replay: {path}: {res['messages']} messages, {res['sim_span_s']:.1f} s simulated in "
                f"{res['wall_s']:.2f} s wall{note}",
                file=sys.stderr, flush=True,
            )
    finally:
        if view is not None:
            time.sleep(0.2)  # the last messages leave before the server stops
            view.close()
    return 0


def _to_foxglove(view: Any) -> Callable[[str, bytes, int], None]:
    """Forward a log's track points (JSON foxglove.LocationFix) and states to the live view."""
    import json

    def put(topic: str, data: bytes, log_ns: int) -> None:
        if topic.endswith("/fix/true") or topic.endswith("/fix/dr"):
            try:
                d = json.loads(data)
                view.fix("true" if topic.endswith("/true") else "dr", float(d["latitude"]), float(d["longitude"]), log_ns)
            except (ValueError, KeyError, TypeError):
                pass
        elif topic.endswith("/state"):
            try:
                view.state.log(json.loads(data), log_time=log_ns)
            except ValueError:
                pass
    return put


def register(sub) -> None:
    from simstack.limits import SUBSCRIBER_WAIT_S, arg

    from .listen import add_zenoh_arguments

    p = sub.add_parser(
        "replay", help="republish runs' MCAP logs on Zenoh with their original pacing",
        description="Republish MCAP logs on Zenoh, one after the other, paced as they flew. Like simstack run it "
                    "connects to tcp/127.0.0.1:7447 (where simstack listen listens) unless --connect/--listen say "
                    "otherwise.")
    p.add_argument("file", metavar="FILE.mcap", nargs="+", help="one or more logs (e.g. logs/paper-*.mcap)")
    p.add_argument("--rate", type=_rate_type(), default="1", metavar="R", help="R x real time, or 'max' (default: %(default)s)")
    add_zenoh_arguments(p)
    p.add_argument("--wait", type=arg(SUBSCRIBER_WAIT_S), default=2.0, metavar="S",
                   help="with --connect: wait up to S s for a subscriber before starting (default: %(default)s)")
    p.add_argument("--drop", action="store_true", help="drop samples a slow subscriber cannot take (default: block)")
    p.add_argument("--foxglove", nargs="?", const="", default=None, metavar="[HOST:]PORT",
                   help="also serve the replay to the Foxglove app over WebSocket (default 127.0.0.1:8765)")
    p.set_defaults(func=run_cli)
