"""Write Dinkum binary data files (``.dbd``, ``.sbd`` ...), encoding version 5.

The layout a Slocum glider writes and ``dbdreader`` / ``dbd2asc`` read:

1. ASCII header, ``key:    value`` lines in a fixed order (``num_ascii_tags``
   counts them), then -- unless ``sensor_list_factored: 1`` -- the sensor
   list (see :mod:`simstack.dinkum.sensor_list`);
2. the *known-bytes cycle* a reader uses to learn the byte order:
   ``'s'``, ``'a'``, int16 0x1234, float32 123.456, float64 123456789.12345;
3. per cycle: ``'d'``, then 2 state bits per written sensor, 4 to a byte, most
   significant first (``0`` not updated, ``1`` updated with the same value,
   ``2`` updated with a new value), then the new values only, in sensor order,
   as int8 / int16 / float32 / float64 by the sensor's byte size;
4. ``'X'`` at the end.

The first cycle of every file is the *initial line*: the values the sensors
held when the file opened. ``dbdreader`` skips it by default (it "has no
scientific merit" on a real glider), so the cycles a run logged are exactly
what a reader gets back. We write big-endian, as the glider's own CPU does.

Values are given per cycle as float arrays; NaN means "not updated this cycle".
"""

from __future__ import annotations

import struct
from dataclasses import dataclass
from pathlib import Path
from typing import Mapping

import numpy as np

from simstack.dinkum.names import DinkumName, fileopen_time_str
from simstack.dinkum.sensor_list import SensorList
from simstack.outfiles import write_whole

__all__ = ["ENCODING_VER", "KNOWN_BYTES", "WrittenFile", "encode_cycles", "dbd_header", "write_dbd", "ENG_EXTENSIONS"]

ENCODING_VER = 5
_BYTEORDER = ">"
#: the known-bytes cycle, big-endian
KNOWN_BYTES = b"s" + b"a" + struct.pack(">h", 0x1234) + struct.pack(">f", 123.456) + struct.pack(">d", 123456789.12345)
_DTYPES = {1: "i1", 2: "i2", 4: "f4", 8: "f8"}
_UINT = {1: np.uint8, 2: np.uint16, 4: np.uint32, 8: np.uint64}
_INT_RANGE = {1: (-128, 127), 2: (-32768, 32767)}
#: flight-computer file kinds (time base m_present_time); ebd/tbd/nbd are science files (sci_m_present_time)
ENG_EXTENSIONS = ("dbd", "sbd", "mbd")
_SCI_EXTENSIONS = ("ebd", "tbd", "nbd")


@dataclass(frozen=True)
class WrittenFile:
    """What was written: the data file, its cache file (if any), the CRC and the cycle count."""

    path: Path
    cac_path: Path | None
    crc: str
    cycles: int
    factored: bool


def _check_and_cast(name: str, nbytes: int, values: np.ndarray, present: np.ndarray) -> np.ndarray:
    """Cast to the on-file type, raising on values the type cannot hold."""
    v = np.where(present, values, 0.0)
    if nbytes in _INT_RANGE:
        lo, hi = _INT_RANGE[nbytes]
        bad = present & ((v != np.round(v)) | (v < lo) | (v > hi))
        if bad.any():
            i = int(np.flatnonzero(bad)[0])
            raise ValueError(
                f"sensor {name} ({nbytes}-byte integer) cannot hold {float(values[i])!r} (cycle {i}); "
                f"it takes whole numbers {lo}..{hi}"
            )
    elif nbytes == 4:
        big = present & (np.abs(v) > np.finfo(np.float32).max)
        if big.any():
            i = int(np.flatnonzero(big)[0])
            raise ValueError(f"sensor {name} (4-byte float) overflows with {float(values[i])!r} (cycle {i})")
    return v.astype(_BYTEORDER + _DTYPES[nbytes])


def encode_cycles(
    sensor_list: SensorList,
    columns: Mapping[str, np.ndarray],
    initial: Mapping[str, float] | None = None,
) -> bytes:
    """The binary part of a file: known-bytes cycle, initial line, one cycle per row, ``'X'``.

    ``columns`` maps the in-file sensor names to per-cycle float arrays of one
    length (NaN = not updated; a missing name is never updated). ``initial``
    holds the initial line's values (missing / NaN = not set); its
    ``m_present_time`` defaults to the first cycle's.
    """
    sensors = sensor_list.in_file
    lengths = {len(np.asarray(v)) for v in columns.values()}
    if len(lengths) > 1:
        raise ValueError(f"sensor arrays differ in length: {sorted(lengths)}")
    n = lengths.pop() if lengths else 0
    known = set(s.name for s in sensor_list.sensors)
    extra = sorted(set(columns) - known)
    if extra:
        raise ValueError(f"values given for sensor(s) not in the sensor list: {', '.join(extra)}")
    initial = dict(initial or {})
    if "m_present_time" not in initial and "m_present_time" in columns and n:
        initial["m_present_time"] = float(np.asarray(columns["m_present_time"], dtype=float)[0])

    rows = n + 1  # the initial line first
    nsb = sensor_list.state_bytes_per_cycle
    states = np.zeros((rows, nsb * 4), dtype=np.uint8)
    raw_blocks: list[np.ndarray] = []
    keep_blocks: list[np.ndarray] = []
    for j, s in enumerate(sensors):
        col = np.full(n, np.nan) if s.name not in columns else np.asarray(columns[s.name], dtype=float)
        full = np.empty(rows)
        full[0] = float(initial.get(s.name, np.nan))
        full[1:] = col
        present = np.isfinite(full)
        cast = _check_and_cast(s.name, s.nbytes, full, present)
        key = cast.view(_UINT[s.nbytes])  # bit pattern: "same" means the same bits on file
        idx = np.where(present, np.arange(rows), -1)
        last = np.maximum.accumulate(idx)
        prev = np.concatenate(([-1], last[:-1]))  # last present row strictly before
        same = present & (prev >= 0) & (key == key[np.maximum(prev, 0)])
        st = np.where(present, np.where(same, 1, 2), 0).astype(np.uint8)
        states[:, j] = st
        raw_blocks.append(np.ascontiguousarray(cast).view(np.uint8).reshape(rows, s.nbytes))
        keep_blocks.append(np.repeat((st == 2)[:, None], s.nbytes, axis=1))
    q = states.reshape(rows, nsb, 4)
    state_bytes = (q[:, :, 0] << 6) | (q[:, :, 1] << 4) | (q[:, :, 2] << 2) | q[:, :, 3]
    tag = np.full((rows, 1), ord("d"), dtype=np.uint8)
    matrix = np.concatenate([tag, state_bytes.astype(np.uint8)] + raw_blocks, axis=1)
    keep = np.concatenate(
        [np.ones((rows, 1 + nsb), dtype=bool)] + keep_blocks, axis=1
    )
    return KNOWN_BYTES + matrix[keep].tobytes() + b"X"


def dbd_header(
    sensor_list: SensorList,
    name: DinkumName,
    *,
    extension: str,
    mission_name: str,
    fileopen_s: float,
    factored: bool,
) -> str:
    """The ASCII header (and, unless ``factored``, the sensor list after it)."""
    tags = [
        ("dbd_label", "DBD(dinkum_binary_data)file"),
        ("encoding_ver", str(ENCODING_VER)),
        ("num_ascii_tags", "14"),
        ("all_sensors", "T" if sensor_list.all_sensors else "F"),
        ("the8x3_filename", name.the8x3_filename),
        ("full_filename", name.full_filename),
        ("filename_extension", extension),
        ("mission_name", mission_name.upper()),
        ("fileopen_time", fileopen_time_str(fileopen_s)),
        ("total_num_sensors", str(sensor_list.total_num_sensors)),
        ("sensors_per_cycle", str(sensor_list.sensors_per_cycle)),
        ("state_bytes_per_cycle", str(sensor_list.state_bytes_per_cycle)),
        ("sensor_list_crc", sensor_list.crc),
        ("sensor_list_factored", "1" if factored else "0"),
    ]
    assert len(tags) == 14
    text = "".join(f"{k}:    {v}\n" for k, v in tags)
    if not factored:
        text += sensor_list.cac_text()
    return text


def _check_mission_name(mission_name: str) -> str:
    m = mission_name.strip()
    if not m or any(c.isspace() for c in m):
        raise ValueError(f"mission name {mission_name!r} must be one word, e.g. NSB3.MI")
    return m


def write_dbd(
    directory: str | Path,
    sensor_list: SensorList,
    columns: Mapping[str, np.ndarray],
    name: DinkumName,
    *,
    extension: str = "dbd",
    mission_name: str = "UNKNOWN.MI",
    factored: bool = False,
    cache_dir: str | Path | None = None,
    initial: Mapping[str, float] | None = None,
) -> WrittenFile:
    """Write one Dinkum binary file ``directory/<padded long name>.<extension>``.

    The sensor list goes into ``cache_dir/<crc>.cac`` (default
    ``directory/cache``) whether or not the file carries it too; with
    ``factored=True`` the file relies on that cache file, as a glider's
    ``.sbd`` files sent over Iridium do. Returns what was written.
    """
    ext = extension.lower()
    if ext in _SCI_EXTENSIONS and not any(s.name == "sci_m_present_time" for s in sensor_list.in_file):
        raise ValueError(f".{ext} is a science file: it needs sci_m_present_time, which the simulator has not")
    if ext not in ENG_EXTENSIONS + _SCI_EXTENSIONS:
        raise ValueError(f"unknown Dinkum file extension .{extension} (one of {', '.join(ENG_EXTENSIONS)})")
    mission_name = _check_mission_name(mission_name)
    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    cache = Path(cache_dir) if cache_dir is not None else directory / "cache"
    cache.mkdir(parents=True, exist_ok=True)
    unknown = sorted(set(columns) - {s.name for s in sensor_list.sensors})
    if unknown:
        raise ValueError(f"values given for sensor(s) not in the sensor list: {', '.join(unknown)}")
    cols = {k: v for k, v in columns.items() if k in {s.name for s in sensor_list.in_file}}
    t = np.asarray(columns.get("m_present_time", []), dtype=float)
    fileopen = float(t[np.isfinite(t)][0]) if np.isfinite(t).any() else name.mission_start_s
    body = encode_cycles(sensor_list, cols, initial)
    header = dbd_header(
        sensor_list, name, extension=ext, mission_name=mission_name, fileopen_s=fileopen, factored=factored
    )
    crc = sensor_list.crc
    cac_path = cache / f"{crc}.cac"
    if not cac_path.exists():
        write_whole(cac_path, sensor_list.cac_text().encode("ascii"))
    # whole or not at all: a full disk leaves no cut file dbdreader cannot open
    path = write_whole(directory / f"{name.padded_filename}.{ext}", header.encode("ascii") + body)
    return WrittenFile(path=path, cac_path=cac_path, crc=crc, cycles=len(t), factored=factored)
