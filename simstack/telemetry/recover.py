"""``simstack recover FILE.mcap [-o OUT]``: a cut MCAP file rewritten as a complete one.

Why: simstack's own logs stay readable when a run is killed (each chunk is
written with a trailer, :mod:`simstack.telemetry.mcaplog`), but a file cut in
the middle of a write -- a kill in that instant, a copy that stopped, a log
from an older simstack -- has no footer, and the ``mcap`` library's standard
reader (``make_reader``) refuses it. ``recover`` reads the file in order with
the library's stream reader up to its last complete record and writes every
schema, channel, message, metadata record and attachment found into a new
file with a summary section: what is lost is at most the chunk that was cut.
The input is never changed; the output is never written over an existing file.
"""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Any

def recover(src: str | Path, dst: str | Path) -> dict[str, Any]:
    """Copy what ``src`` holds up to its last complete record into ``dst`` (a new, complete file).

    Returns counts, the log time span and why ``src`` was incomplete (None if it was complete)."""
    from mcap.records import Attachment, Channel, Message, Metadata, Schema

    from .mcaplog import LIBRARY, MAGIC, PROFILE, ChunkedWriter, LogContents, iter_records

    src, dst = Path(src), Path(dst)
    with open(src, "rb") as f:
        if f.read(len(MAGIC)) != MAGIC:
            raise ValueError(f"{src}: not an MCAP file")
    info = LogContents(path=src)
    counts = {"messages": 0, "channels": 0, "metadata": 0, "attachments": 0}
    t0 = t1 = None
    with open(dst, "wb") as out:
        w = ChunkedWriter(out, profile=PROFILE, library=LIBRARY)
        sids: dict[int, int] = {}
        cids: dict[int, int] = {}
        for rec in iter_records(src, info):
            if isinstance(rec, Message):
                cid = cids.get(rec.channel_id)
                if cid is None:  # a message whose channel the file never declared: nothing to file it under
                    continue
                w.add_message(cid, rec.log_time, rec.data, rec.publish_time, rec.sequence)
                counts["messages"] += 1
                t0 = rec.log_time if t0 is None else min(t0, rec.log_time)
                t1 = rec.log_time if t1 is None else max(t1, rec.log_time)
            elif isinstance(rec, Schema):
                sids[rec.id] = w.register_schema(rec.name, rec.encoding, rec.data)
            elif isinstance(rec, Channel) and rec.id not in cids:
                cids[rec.id] = w.register_channel(rec.topic, rec.message_encoding, sids.get(rec.schema_id, 0))
                counts["channels"] += 1
            elif isinstance(rec, Metadata):
                w.add_metadata(rec.name, rec.metadata)
                counts["metadata"] += 1
            elif isinstance(rec, Attachment):
                w.add_attachment(rec.create_time, rec.log_time, rec.name, rec.media_type, rec.data)
                counts["attachments"] += 1
        w.finish()
    return {**counts, "first_ns": t0, "last_ns": t1, "was_incomplete": None if info.complete else info.error}


def run_cli(args) -> int:
    from ..errors import UserError
    from ..logtargets import LogTargetError, claim_new_file
    from .mcaplog import MAGIC, utc_text

    src = Path(args.file)
    if not src.is_file():
        raise UserError(f"{src}: no such file")
    dst = Path(args.output) if args.output else src.with_name(src.stem + "-recovered.mcap")
    with open(src, "rb") as f:
        if f.read(len(MAGIC)) != MAGIC:
            raise UserError(f"{src}: not an MCAP file (it does not start with the MCAP magic)")
    try:
        claim_new_file(dst, "recover output")
    except LogTargetError as e:
        raise UserError(str(e)) from None
    try:
        res = recover(src, dst)
    except OSError as e:  # a full disk while writing the copy: the copy is worthless, the input untouched
        dst.unlink(missing_ok=True)
        print(f"simstack recover: {dst}: {e.strerror or e}; nothing written, {src} unchanged", file=sys.stderr)
        return 1
    span = f", {utc_text(res['first_ns'])} to {utc_text(res['last_ns'])}" if res["messages"] else ""
    why = (f"{src} was incomplete ({res['was_incomplete']})" if res["was_incomplete"]
           else f"{src} was already complete")
    print(f"simstack recover: {dst}: {res['messages']} messages on {res['channels']} channels{span}, "
          f"{res['metadata']} metadata, {res['attachments']} attachments; {why}", file=sys.stderr)
    return 0


def register(sub) -> None:
    p = sub.add_parser(
        "recover", help="rewrite a cut MCAP log (killed run, full disk) as a complete file",
        description="Read an MCAP file up to its last complete record (the mcap library's stream reader) and write "
                    "everything found into a new file with a summary section, which mcap's standard reader and "
                    "Foxglove open. At most the chunk that was cut is lost. The input is not changed.")
    p.add_argument("file", metavar="FILE.mcap", help="the cut log")
    p.add_argument("-o", "--output", metavar="OUT.mcap", help="where to write (default: FILE-recovered.mcap; "
                                                               "never an existing file)")
    p.set_defaults(func=run_cli)
