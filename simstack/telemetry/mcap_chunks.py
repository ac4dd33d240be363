"""The MCAP writer under the run's log: small chunks, each written with a trailer, so the file on disk
is always a complete MCAP file up to its last closed chunk (see :mod:`simstack.telemetry.mcaplog`).
"""

from __future__ import annotations

import struct
import sys
import zlib
from array import array
from bisect import bisect_left
from itertools import accumulate
from typing import Any, Mapping

import zstandard
from mcap.data_stream import RecordBuilder
from mcap.opcode import Opcode
from mcap.writer import MCAP0_MAGIC
from mcap.records import (
    Attachment, AttachmentIndex, Channel, Chunk, ChunkIndex, DataEnd, Footer, Header, Metadata, MetadataIndex,
    Schema, Statistics, SummaryOffset,
)


#: MCAP profile string: plain JSON messages (no ROS).
PROFILE = ""
LIBRARY = "simstack-telemetry"

MAGIC = MCAP0_MAGIC  # the first and last bytes of every MCAP file
#: a Message record's head: opcode, record length, channel id, sequence, log time, publish time
_MSG_HEAD = struct.Struct("<BQHIQQ")
#: a MessageIndex record's head: opcode, record length, channel id, byte length of the entries
_IDX_HEAD = struct.Struct("<BQHI")


def _record_bytes(*recs: Any) -> bytes:
    b = RecordBuilder()
    for r in recs:
        r.write(b)
    return b.end()


#: what ends the file between chunk writes: a data section with no CRC, a footer with no
#: summary (``summary_start`` 0: readers then read the data section in order), the magic
TRAILER = _record_bytes(DataEnd(data_section_crc=0), Footer(summary_start=0, summary_offset_start=0, summary_crc=0)) + MAGIC


def _write_all(out: Any, data: bytes) -> None:
    """Every byte of ``data`` (a raw file may take a write in parts), then flushed to the OS."""
    view = memoryview(data)
    while view:
        n = out.write(view)
        if n is None:  # a non-blocking stream: not what a log is written to
            raise OSError(f"short write to {getattr(out, 'name', 'the stream')}")
        view = view[n:]
    out.flush()


class ChunkedWriter:
    """An MCAP writer for many small messages: zstd chunks, message indexes, summary.

    The ``mcap`` library's ``Writer`` spends ~7 us of Python per message
    (a record object, statistics, index bookkeeping) -- more than encoding the
    message. Here a message is one ``struct.pack`` of its record head plus the
    payload appended to the chunk buffer, and its index entry two appends to
    an ``array`` that becomes the chunk's MessageIndex record as it is; every
    record written once per chunk or per file (chunk, chunk index, schemas,
    channels, statistics,
    metadata, attachments, summary offsets, footer) is the ``mcap`` library's
    own record class, so the layout is the library's. Files are read back by
    the library's readers in the tests. ``zstd_level`` 1: on simstack's JSON
    states it compresses as well as level 3 (~7x) in 60 % of the time.

    Records are collected in memory and written when a chunk closes (or at
    :meth:`flush` / :meth:`finish`), in one write at the end of the data so far
    followed by :data:`TRAILER`: the stream (seekable) holds a valid MCAP file
    after every such write. ``committed_messages`` / ``committed_end_time``:
    what the file holds for sure (the messages of the chunks written).
    """

    def __init__(self, stream, *, chunk_size: int = 256 * 1024, profile: str = "", library: str = LIBRARY,
                 zstd_level: int = 1):
        self._out = stream
        self._pos = 0  # where the next record lands in the file
        self._pending = bytearray()  # records not written yet (they go at _data_end)
        self._data_end = 0  # the end of the records written; a trailer follows them
        self._trailer_written = False
        self.committed_messages = 0
        self.committed_end_time = 0
        self.chunk_size = int(chunk_size)
        self._zstd = zstandard.ZstdCompressor(level=zstd_level)
        self._schemas: list[Schema] = []
        self._channels: dict[int, Channel] = {}
        self._chunk = bytearray()
        self._chunk_index: dict[int, array] = {}  # channel -> [log_time, offset, ...] in this chunk
        self._chunk_t0: int | None = None
        self._chunk_t1 = 0
        self._chunk_indexes: list[ChunkIndex] = []
        self._attachment_indexes: list[AttachmentIndex] = []
        self._metadata_indexes: list[MetadataIndex] = []
        self._counts: dict[int, int] = {}
        self._t0: int | None = None
        self._t1 = 0
        self.message_count = 0
        self.chunk_count = 0
        self._write(MAGIC)
        self._record(Header(profile=profile, library=library))
        self._commit()  # a run killed before its first chunk leaves a valid, empty file

    def _write(self, data) -> None:
        self._pending += data
        self._pos += len(data)

    def _commit(self, tail: bytes = TRAILER) -> None:
        """Write the pending records and ``tail`` over the last trailer, in one write.

        On an OSError (a full disk, a file size limit) the last trailer is put
        back -- into bytes the file already had, so it needs no new space -- and
        the error raised: the file stays valid up to the last chunk written.
        """
        out = self._out
        try:
            out.seek(self._data_end)
            _write_all(out, bytes(self._pending) + tail)
        except OSError:
            self._restore()
            raise
        self._data_end += len(self._pending)
        self._pending = bytearray()
        self._trailer_written = bool(tail)
        # (commits happen with no chunk open: every message counted is in the file)
        self.committed_messages = self.message_count
        self.committed_end_time = self._t1

    def _restore(self) -> None:
        """After a failed write: the file as it was before it (best effort; raises nothing)."""
        out = self._out
        try:
            if self._trailer_written:
                out.truncate(self._data_end + len(TRAILER))
                out.seek(self._data_end)
                _write_all(out, TRAILER)
            else:
                out.truncate(self._data_end)
        except (OSError, ValueError):
            pass
        self._pos = self._data_end + len(self._pending)

    def _record(self, rec) -> tuple[int, int]:
        """Write one library record at the current position; (offset, length)."""
        b = RecordBuilder()
        rec.write(b)
        data = b.end()
        off = self._pos
        self._write(data)
        return off, len(data)

    def register_schema(self, name: str, encoding: str, data: bytes) -> int:
        sid = len(self._schemas) + 1
        sch = Schema(id=sid, name=name, encoding=encoding, data=data)
        self._schemas.append(sch)
        self._record(sch)
        return sid

    def register_channel(self, topic: str, message_encoding: str, schema_id: int) -> int:
        cid = len(self._channels) + 1
        ch = Channel(id=cid, topic=topic, message_encoding=message_encoding, metadata={}, schema_id=schema_id)
        self._channels[cid] = ch
        self._counts[cid] = 0
        self._record(ch)
        return cid

    def add_message(self, channel_id: int, log_time: int, data: bytes, publish_time: int, sequence: int = 0) -> None:
        chunk = self._chunk
        idx = self._chunk_index.get(channel_id)
        if idx is None:
            idx = self._chunk_index[channel_id] = array("Q")
        idx.append(log_time)
        idx.append(len(chunk))
        chunk += _MSG_HEAD.pack(Opcode.MESSAGE, 22 + len(data), channel_id, sequence, log_time, publish_time)
        chunk += data
        if self._chunk_t0 is None or log_time < self._chunk_t0:
            self._chunk_t0 = log_time
        if log_time > self._chunk_t1:
            self._chunk_t1 = log_time
        self._counts[channel_id] += 1
        self.message_count += 1
        if len(chunk) >= self.chunk_size:
            self.finish_chunk()

    def add_messages(self, channel_ids: list[int], log_times: list[int], datas: list[bytes],
                     sequences: list[int]) -> None:
        """Many messages at once (publish time = log time): the bytes :meth:`add_message`
        would write one by one, chunks closed at the same messages, with the
        per-message Python work cut to one ``struct.pack`` in a comprehension
        (record heads), one ``join`` per chunk and the index built per channel."""
        n = len(datas)
        pack = _MSG_HEAD.pack
        op = int(Opcode.MESSAGE)
        sizes = [31 + len(d) for d in datas]  # a Message record: 31-byte head + payload
        i = 0
        while i < n:
            chunk = self._chunk
            base = len(chunk)
            # messages up to the one that fills the chunk (add_message closes it right after)
            ends = list(accumulate(sizes[i:], initial=base))  # ends[j] = chunk length before message i + j
            room = self.chunk_size
            j = bisect_left(ends, room, 1) if ends[-1] >= room else len(ends) - 1
            stop = i + max(1, j)
            cids, times, ds, seqs = channel_ids[i:stop], log_times[i:stop], datas[i:stop], sequences[i:stop]
            offs = ends[:stop - i]
            heads = [pack(op, sz - 9, c, q, t, t) for sz, c, q, t in zip(sizes[i:stop], cids, seqs, times)]
            body = [None] * (2 * len(ds))
            body[0::2] = heads
            body[1::2] = ds
            chunk += b"".join(body)
            uniq = set(cids)
            if len(uniq) == 1:
                per = {cids[0]: [x for tp in zip(times, offs) for x in tp]}
            else:
                per = {c: [] for c in uniq}
                for c, t, o in zip(cids, times, offs):
                    per[c] += (t, o)
            for cid, pairs in per.items():
                idx = self._chunk_index.get(cid)
                if idx is None:
                    idx = self._chunk_index[cid] = array("Q")
                idx.extend(pairs)
                self._counts[cid] += len(pairs) // 2
            t0, t1 = min(times), max(times)
            if self._chunk_t0 is None or t0 < self._chunk_t0:
                self._chunk_t0 = t0
            if t1 > self._chunk_t1:
                self._chunk_t1 = t1
            self.message_count += len(ds)
            if len(chunk) >= self.chunk_size:
                self.finish_chunk()
            i = stop

    def finish_chunk(self) -> None:
        if not self._chunk:
            return
        raw = bytes(self._chunk)
        comp = self._zstd.compress(raw)
        t0, t1 = self._chunk_t0 or 0, self._chunk_t1
        start, length = self._record(Chunk(
            compression="zstd", data=comp, message_start_time=t0, message_end_time=t1,
            uncompressed_crc=zlib.crc32(raw), uncompressed_size=len(raw),
        ))
        offsets: dict[int, int] = {}
        idx_start = self._pos
        for cid in sorted(self._chunk_index):
            a = self._chunk_index[cid]  # (log_time, offset) pairs: the record's entries as they are
            if sys.byteorder != "little":
                a.byteswap()
            offsets[cid] = self._pos
            body = a.tobytes()
            self._write(_IDX_HEAD.pack(Opcode.MESSAGE_INDEX, 6 + len(body), cid, len(body)) + body)
        self._chunk_indexes.append(ChunkIndex(
            message_start_time=t0, message_end_time=t1, chunk_start_offset=start, chunk_length=length,
            message_index_offsets=offsets, message_index_length=self._pos - idx_start, compression="zstd",
            compressed_size=len(comp), uncompressed_size=len(raw),
        ))
        if self._t0 is None or t0 < self._t0:
            self._t0 = t0
        self._t1 = max(self._t1, t1)
        self.chunk_count += 1
        self._chunk = bytearray()
        self._chunk_index = {}
        self._chunk_t0, self._chunk_t1 = None, 0
        self._commit()

    def flush(self) -> None:
        """Close the chunk in progress and hand everything to the OS."""
        self.finish_chunk()
        if self._pending:
            self._commit()

    def add_metadata(self, name: str, data: Mapping[str, str]) -> None:
        off, length = self._record(Metadata(name=name, metadata=dict(data)))
        self._metadata_indexes.append(MetadataIndex(offset=off, length=length, name=name))

    def add_attachment(self, create_time: int, log_time: int, name: str, media_type: str, data: bytes) -> None:
        off, length = self._record(Attachment(create_time=create_time, log_time=log_time, name=name,
                                              media_type=media_type, data=data))
        self._attachment_indexes.append(AttachmentIndex(
            offset=off, length=length, log_time=log_time, create_time=create_time, data_size=len(data),
            name=name, media_type=media_type))

    def finish(self) -> None:
        """The summary section (schemas, channels, statistics, indexes, offsets) and the footer."""
        self.finish_chunk()
        self._record(DataEnd(data_section_crc=0))
        summary_start = self._pos
        offsets: list[SummaryOffset] = []
        stats = Statistics(
            message_count=self.message_count, schema_count=len(self._schemas), channel_count=len(self._channels),
            attachment_count=len(self._attachment_indexes), metadata_count=len(self._metadata_indexes),
            chunk_count=self.chunk_count, message_start_time=self._t0 or 0, message_end_time=self._t1,
            channel_message_counts=dict(self._counts),
        )
        groups = [
            (Opcode.SCHEMA, self._schemas), (Opcode.CHANNEL, list(self._channels.values())),
            (Opcode.STATISTICS, [stats]), (Opcode.CHUNK_INDEX, self._chunk_indexes),
            (Opcode.ATTACHMENT_INDEX, self._attachment_indexes), (Opcode.METADATA_INDEX, self._metadata_indexes),
        ]
        for opcode, recs in groups:
            if not recs:
                continue
            g0 = self._pos
            for r in recs:
                self._record(r)
            offsets.append(SummaryOffset(group_opcode=opcode, group_start=g0, group_length=self._pos - g0))
        summary_offset_start = self._pos
        for o in offsets:
            self._record(o)
        self._record(Footer(summary_start=summary_start, summary_offset_start=summary_offset_start, summary_crc=0))
        self._write(MAGIC)
        self._commit(tail=b"")  # over the last trailer, which is shorter than a summary and footer
        self._out.truncate(self._data_end)
