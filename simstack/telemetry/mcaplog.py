"""The run's MCAP log: one file, the same bytes that went out on Zenoh.

Channels (topic = the Zenoh key expression, so a replay maps one onto the
other without a table): ``simstack/<glider>/state`` (schema simstack.State),
``.../event`` (simstack.Event), ``.../fix/true`` and ``.../fix/dr``
(foxglove.LocationFix, so Foxglove's map shows both tracks at once). All JSON
encoded with a ``jsonschema`` schema. Log and publish times are nanoseconds of
*simulation* time since 1970 UTC (the mission's start date plus ``t_s``).

A run killed midway (SIGKILL) or stopped by a full disk must leave a file the
``mcap`` library's standard reader reads: chunks are small and closed after
``flush_every_messages`` messages or ``flush_interval_s`` of wall time, and
every closed chunk goes to the OS in one write together with a *trailer* --
an empty a Footer without summary, the magic -- which the next
chunk overwrites. Between writes the file is therefore always a complete
MCAP file without summary section, which ``mcap.reader.make_reader(f)``
reads through (its seeking reader falls back to reading the data section in
order when the footer points to no summary); what is lost is the chunk in
progress. A write that fails (ENOSPC, EFBIG) puts the last trailer back, so
the file stays readable up to its last complete chunk, and raises.
A file cut inside a write (or written by an older simstack, without
trailers) has no footer: :func:`read_log` still reads it up to its last
complete chunk, and ``simstack recover`` rewrites it as a valid file.
"""

from __future__ import annotations

import json
import os
import struct
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Iterator, Mapping, Sequence

import zstandard
from mcap.exceptions import McapError
from mcap.records import (
    Attachment, Channel, Footer, Message, Metadata, Schema,
)

from . import schema as S



def schema_for_topic(topic: str) -> tuple[str, bytes]:
    """(schema name, jsonschema bytes) of a simstack topic, by its last chunks."""
    if topic.endswith("/state"):
        return "simstack.State", json.dumps(S.state_schema()).encode()
    if topic.endswith("/event"):
        return "simstack.Event", json.dumps(S.EVENT_SCHEMA).encode()
    if "/fix/" in topic:
        return "foxglove.LocationFix", json.dumps(S.LOCATION_FIX_SCHEMA).encode()
    raise ValueError(f"topic {topic!r}: not a simstack state/event/fix topic")


from .mcap_chunks import LIBRARY, MAGIC, PROFILE, ChunkedWriter  # noqa: E402,F401  (recover and the campaign report use them here)


def utc_text(ns: int) -> str:
    """A log time (ns since 1970 UTC) as text."""
    import datetime as _dt

    return _dt.datetime.fromtimestamp(ns / 1e9, _dt.timezone.utc).strftime("%Y-%m-%d %H:%M:%S UTC")


class McapLog:
    """Writes JSON messages on simstack topics into a zstd-chunked MCAP file.

    Topics are registered on first use (:meth:`add`); the writer is flushed
    (chunk closed, bytes handed to the OS) every ``flush_every_messages``
    messages or ``flush_interval_s`` wall seconds (:meth:`maybe_flush`).

    A write that fails (a full disk, a file size limit: any OSError) stops the
    log, it does not stop the caller: ``error`` then holds one line naming the
    file, the error and what the file keeps, ``on_error`` (if given) is called
    with it once, and every later call is a no-op. The file is left readable up
    to its last complete chunk (see the module's docstring).
    """

    def __init__(
        self,
        path: str | os.PathLike,
        *,
        chunk_size: int = 256 * 1024,
        flush_every_messages: int = 1000,
        flush_interval_s: float = 1.0,
        on_error: Callable[[str], None] | None = None,
    ):
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        # each closed chunk is in the OS's hands with a trailer after it: a SIGKILL cannot lose it
        self._file = open(self.path, "wb", buffering=0)  # a chunk and its trailer: one write
        try:
            self._writer = ChunkedWriter(self._file, chunk_size=chunk_size, profile=PROFILE, library=LIBRARY)
        except BaseException:
            self._file.close()
            raise
        self._schemas: dict[str, int] = {}
        self._channels: dict[str, int] = {}
        self._seq: dict[int, int] = {}
        self.flush_every_messages = int(flush_every_messages)
        self.flush_interval_s = float(flush_interval_s)
        self._since_flush = 0
        self._t_flush = time.monotonic()
        self.messages = 0
        self.closed = False
        self.error: str | None = None
        self.on_error = on_error

    @property
    def kept_messages(self) -> int:
        """Messages the file holds for sure: those of the chunks written."""
        return self._writer.committed_messages

    def _fail(self, e: OSError) -> None:
        """Stop the log after a failed write: one line, said once."""
        if self.error is not None:
            return
        w = self._writer
        kept = f"{w.committed_messages} messages" + (f" up to {utc_text(w.committed_end_time)}" if w.committed_messages else "")
        from simstack.outfiles import describe_os_error

        self.error = (f"MCAP log {self.path}: {describe_os_error(e)}; logging stopped, "
                      f"the file keeps {kept}")
        if self.on_error is not None:
            self.on_error(self.error)

    def channel(self, topic: str) -> int:
        """Channel id of ``topic``, registering schema and channel on first use."""
        cid = self._channels.get(topic)
        if cid is None:
            name, data = schema_for_topic(topic)
            sid = self._schemas.get(name)
            if sid is None:
                sid = self._schemas[name] = self._writer.register_schema(name, "jsonschema", data)
            cid = self._channels[topic] = self._writer.register_channel(topic, "json", sid)
            self._seq[cid] = 0
        return cid

    def add(self, channel_id: int, log_ns: int, data: bytes) -> None:
        """One message; ``log_ns`` = simulation time, ns since 1970 UTC."""
        if self.error is not None:
            return
        seq = self._seq[channel_id]
        self._seq[channel_id] = seq + 1
        try:
            self._writer.add_message(channel_id, log_ns, data, log_ns, seq)
        except OSError as e:
            return self._fail(e)
        self.messages += 1
        self._since_flush += 1
        if self._since_flush >= self.flush_every_messages:
            self.flush()

    def add_many(self, channel_ids: Sequence[int], log_ns: Sequence[int], datas: Sequence[bytes]) -> None:
        """Messages in this order (``log_ns``: simulation times, ns since 1970 UTC);
        the same file as :meth:`add` one by one, flushed at the same messages."""
        seq = self._seq
        n = len(datas)
        i = 0
        while i < n and self.error is None:
            j = min(n, i + max(1, self.flush_every_messages - self._since_flush))
            cids = channel_ids[i:j]
            seqs = []
            for c in cids:
                v = seq[c]
                seqs.append(v)
                seq[c] = v + 1
            try:
                self._writer.add_messages(list(cids), list(log_ns[i:j]), list(datas[i:j]), seqs)
            except OSError as e:
                return self._fail(e)
            self.messages += j - i
            self._since_flush += j - i
            if self._since_flush >= self.flush_every_messages:
                self.flush()
            i = j

    def maybe_flush(self) -> None:
        """Close the chunk in progress if it is older than ``flush_interval_s`` wall seconds."""
        if self._since_flush and time.monotonic() - self._t_flush >= self.flush_interval_s:
            self.flush()

    def flush(self) -> None:
        if self.error is not None:
            return
        try:
            self._writer.flush()
        except OSError as e:
            return self._fail(e)
        self._since_flush = 0
        self._t_flush = time.monotonic()

    def add_metadata(self, name: str, data: Mapping[str, Any]) -> None:
        """A metadata record (string -> string map); values that are not strings are JSON-encoded."""
        if self.error is None:
            self._writer.add_metadata(name, {str(k): v if isinstance(v, str) else json.dumps(S.jsonable(v))
                                             for k, v in data.items()})

    def add_attachment(self, name: str, data: bytes, media_type: str = "text/plain", log_ns: int = 0) -> None:
        """A file attached to the log (mission files, run configuration)."""
        if self.error is None:
            self._writer.add_attachment(create_time=log_ns, log_time=log_ns, name=name, media_type=media_type, data=data)

    def close(self) -> None:
        """Write the summary section and close the file (idempotent; after a failed write the
        file is closed as it is, readable up to its last complete chunk)."""
        if self.closed:
            return
        self.closed = True
        try:
            if self.error is None:
                self._writer.finish()
        except OSError as e:
            self._fail(e)
        finally:
            self._file.close()


@dataclass
class LogMessage:
    topic: str
    schema_name: str
    log_time_ns: int
    sequence: int
    data: bytes


@dataclass
class LogContents:
    """Everything read from a simstack MCAP file (see :func:`read_log`).

    ``complete``: the file has its summary section (the run closed its log);
    False for a run killed or stopped by a full disk, with the reason in ``error``.
    """

    path: Path
    messages: list[LogMessage] = field(default_factory=list)
    metadata: dict[str, dict[str, str]] = field(default_factory=dict)
    attachments: dict[str, bytes] = field(default_factory=dict)
    complete: bool = True
    error: str | None = None

    def topics(self) -> list[str]:
        return sorted({m.topic for m in self.messages})


#: why a file without summary section is not complete
NO_SUMMARY = "no summary section: the run that wrote it did not close it (killed, or its disk full)"


def iter_records(path: Path, contents: LogContents) -> Iterator[Any]:
    """The file's records in order (chunks opened into their messages); a cut or damaged
    tail ends the iteration quietly, recording ``complete=False`` and why in ``contents``."""
    from mcap.stream_reader import StreamReader

    summary = False
    with open(path, "rb") as f:
        try:
            for rec in StreamReader(f, record_size_limit=1 << 30).records:
                if isinstance(rec, Footer):
                    summary = rec.summary_start != 0
                yield rec
        except (McapError, EOFError, ValueError, OSError, struct.error, zstandard.ZstdError) as e:  # a cut record or chunk
            contents.complete = False
            detail = f"{type(e).__name__}: {e}" if str(e) else type(e).__name__
            contents.error = f"cut inside a record, read up to the last complete one ({detail})"
            return
    if not summary:
        contents.complete = False
        contents.error = NO_SUMMARY


def iter_log(path: str | os.PathLike, contents: LogContents | None = None) -> Iterator[LogMessage]:
    """Messages in file order, up to the last complete chunk of a cut file (see :func:`read_log`)."""
    out = contents if contents is not None else LogContents(path=Path(path))
    schemas: dict[int, str] = {}
    topics: dict[int, tuple[str, str]] = {}
    for rec in iter_records(Path(path), out):
        if isinstance(rec, Message):
            if rec.channel_id in topics:
                topic, sname = topics[rec.channel_id]
                yield LogMessage(topic, sname, rec.log_time, rec.sequence, rec.data)
        elif isinstance(rec, Schema):
            schemas[rec.id] = rec.name
        elif isinstance(rec, Channel):
            topics[rec.id] = (rec.topic, schemas.get(rec.schema_id, ""))
        elif isinstance(rec, Metadata):
            out.metadata[rec.name] = dict(rec.metadata)
        elif isinstance(rec, Attachment):
            out.attachments[rec.name] = rec.data


def read_log(path: str | os.PathLike) -> LogContents:
    """Read a simstack MCAP file: messages, metadata and attachments, in one pass.

    A file cut short (a killed run, a full disk) is read up to its last complete
    chunk; then ``complete`` is False and ``error`` says why. Raises ValueError
    naming the file if it is not an MCAP file at all.
    """
    path = Path(path)
    with open(path, "rb") as f:
        magic = f.read(8)
    if magic != MAGIC:
        raise ValueError(f"{path}: not an MCAP file")
    out = LogContents(path=path)
    out.messages = list(iter_log(path, out))
    return out
