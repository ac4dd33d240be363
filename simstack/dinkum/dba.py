"""Dinkum ASCII (``.dba``) files: what ``dbd2asc`` makes of a binary file.

Layout (``num_ascii_tags`` counts the ``key: value`` lines, 14 here)::

    dbd_label: DBD_ASC(dinkum_binary_data_ascii)file
    encoding_ver: 2
    num_ascii_tags: 14
    all_sensors: 0
    filename: comet-2019-222-2-154
    the8x3_filename: 01960154
    filename_extension: dbd
    filename_label: comet-2019-222-2-154-dbd(01960154)
    mission_name: NSB3.MI
    fileopen_time: Wed_Aug_21_13:54:25_2019
    sensors_per_cycle: 42
    num_label_lines: 3
    num_segments: 1
    segment_filename_0: comet-2019-222-2-154
    m_present_time m_depth ...      <- names
    timestamp m ...                 <- units
    8 4 ...                         <- byte sizes
    1566395646.2171 0.2 ...         <- one row per cycle, NaN where not updated

Numbers: 8-byte sensors with 15 significant digits (as ``dbd2asc``), 4-byte
with 7 (float32 resolution), 1- and 2-byte as integers.
"""

from __future__ import annotations

from dataclasses import dataclass
from math import isfinite
from pathlib import Path
from typing import Mapping

import numpy as np

from simstack.dinkum.names import DinkumName, fileopen_time_str
from simstack.dinkum.sensor_list import DinkumSensor, SensorList
from simstack.outfiles import write_whole
from simstack.textio import TextFileError, read_lines

__all__ = ["DbaFile", "write_dba", "read_dba"]

_LABEL = "DBD_ASC(dinkum_binary_data_ascii)file"


@dataclass(frozen=True)
class DbaFile:
    """A parsed ``.dba`` file: header tags, the sensors (name, unit, bytes) and a (cycles, sensors) array."""

    header: dict[str, str]
    sensors: tuple[DinkumSensor, ...]
    data: np.ndarray

    def column(self, name: str) -> np.ndarray:
        names = [s.name for s in self.sensors]
        if name not in names:
            raise KeyError(f"no sensor {name} in this dba file")
        return self.data[:, names.index(name)]


def _format_column(values: np.ndarray, nbytes: int) -> list[str]:
    """Text of one sensor's column; non-finite values (not updated) are ``NaN``.

    Each distinct value is formatted once: most of a glider's sensors repeat
    (motor positions, states, waypoints), and formatting is the slow part.
    """
    v = np.asarray(values, dtype=float)
    uniq, inverse = np.unique(v, return_inverse=True)
    u = uniq.tolist()
    if nbytes in (1, 2):
        text = [str(int(x)) if isfinite(x) else "NaN" for x in u]
    else:
        fmt = "%.15g" if nbytes == 8 else "%.7g"
        text = [fmt % x if isfinite(x) else "NaN" for x in u]
    return np.asarray(text, dtype=object)[inverse.ravel()].tolist()


def write_dba(
    directory: str | Path,
    sensor_list: SensorList,
    columns: Mapping[str, np.ndarray],
    name: DinkumName,
    *,
    extension: str = "dbd",
    mission_name: str = "UNKNOWN.MI",
) -> Path:
    """Write ``directory/<padded long name>.dba``: the in-file sensors of ``sensor_list``, one row a cycle.

    ``extension`` is the binary kind this text stands for (``filename_extension``).
    """
    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    sensors = sensor_list.in_file
    unknown = sorted(set(columns) - {s.name for s in sensor_list.sensors})
    if unknown:
        raise ValueError(f"values given for sensor(s) not in the sensor list: {', '.join(unknown)}")
    lengths = {len(np.asarray(v)) for v in columns.values()}
    if len(lengths) > 1:
        raise ValueError(f"sensor arrays differ in length: {sorted(lengths)}")
    n = lengths.pop() if lengths else 0
    t = np.asarray(columns.get("m_present_time", np.full(n, np.nan)), dtype=float)
    fileopen = float(t[np.isfinite(t)][0]) if np.isfinite(t).any() else name.mission_start_s
    tags = [
        ("dbd_label", _LABEL),
        ("encoding_ver", "2"),
        ("num_ascii_tags", "14"),
        ("all_sensors", "0"),
        ("filename", name.full_filename),
        ("the8x3_filename", name.the8x3_filename),
        ("filename_extension", extension),
        ("filename_label", f"{name.full_filename}-{extension}({name.the8x3_filename})"),
        ("mission_name", mission_name.upper()),
        ("fileopen_time", fileopen_time_str(fileopen)),
        ("sensors_per_cycle", str(len(sensors))),
        ("num_label_lines", "3"),
        ("num_segments", "1"),
        ("segment_filename_0", name.full_filename),
    ]
    cols = [
        _format_column(
            np.asarray(columns[s.name], dtype=float) if s.name in columns else np.full(n, np.nan), s.nbytes
        )
        for s in sensors
    ]
    lines = [f"{k}: {v}\n" for k, v in tags]
    lines.append(" ".join(s.name for s in sensors) + " \n")
    lines.append(" ".join(s.unit for s in sensors) + " \n")
    lines.append(" ".join(str(s.nbytes) for s in sensors) + " \n")
    lines.extend(" ".join(row) + " \n" for row in zip(*cols))
    # whole or not at all: a full disk leaves no cut file
    return write_whole(directory / f"{name.padded_filename}.dba", "".join(lines).encode("ascii"))


def read_dba(path: str | Path) -> DbaFile:
    """Parse a ``.dba`` file; errors name ``file:line``."""
    path = Path(path)
    try:
        lines = read_lines(path, encoding="ascii")
    except TextFileError as e:
        raise ValueError(str(e)) from None
    header: dict[str, str] = {}

    def fail(lineno: int, msg: str) -> ValueError:
        return ValueError(f"{path}:{lineno}: {msg}")

    if not lines or not lines[0].startswith("dbd_label:"):
        raise fail(1, "not a dba file (no dbd_label)")
    i = 0
    n_tags = None
    while n_tags is None or i < n_tags:
        if i >= len(lines):
            raise fail(i + 1, "the header ends early")
        key, sep, value = lines[i].partition(":")
        if not sep:
            raise fail(i + 1, f"header line without ':' ({lines[i]!r})")
        header[key.strip()] = value.strip()
        if key.strip() == "num_ascii_tags":
            try:
                n_tags = int(value)
            except ValueError:
                raise fail(i + 1, f"num_ascii_tags {value.strip()!r} is not a number") from None
        i += 1
    n_label = int(header.get("num_label_lines", "3"))
    if n_label != 3:
        raise fail(i, f"num_label_lines is {n_label}; this reader knows 3 (names, units, byte sizes)")
    if len(lines) < i + 3:
        raise fail(len(lines), "the three label lines are missing")
    names = lines[i].split()
    units = lines[i + 1].split()
    try:
        sizes = [int(x) for x in lines[i + 2].split()]
    except ValueError:
        raise fail(i + 3, "byte sizes are not numbers") from None
    if not (len(names) == len(units) == len(sizes)):
        raise fail(i + 1, f"{len(names)} names, {len(units)} units, {len(sizes)} byte sizes")
    spc = int(header.get("sensors_per_cycle", len(names)))
    if spc != len(names):
        raise fail(i + 1, f"sensors_per_cycle is {spc} but {len(names)} names follow")
    sensors = tuple(DinkumSensor(nm, u, b) for nm, u, b in zip(names, units, sizes))
    rows = []
    for k, line in enumerate(lines[i + 3 :], start=i + 4):
        w = line.split()
        if not w:
            continue
        if len(w) != len(names):
            raise fail(k, f"{len(w)} values for {len(names)} sensors")
        try:
            rows.append([float(x) for x in w])
        except ValueError:
            raise fail(k, "a value is not a number") from None
    data = np.array(rows, dtype=float).reshape(len(rows), len(names))
    return DbaFile(header=header, sensors=sensors, data=data)
