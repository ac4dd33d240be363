"""Where the sidecar's messages of one batch go, in publishing order: each cycle's state, then its
track points (decimated in simulation time), then the events raised before the next cycle.

Pure functions over lists, apart from the sink so that the order can be read (and tested) alone.
"""

from __future__ import annotations

import math

import numpy as np

from simstack.geo import ddmm_to_deg

#: (row, rank, [(channel index, log time ns, payload)]): rank 0 track points, 1 events
Insert = tuple[int, int, list[tuple[int, int, bytes]]]


def fix_rows(tl: list[float], last_t: float, every_s: float) -> tuple[list[int], float]:
    """The rows whose time is ``every_s`` or more after the last track point; and the new last time."""
    fix_at: list[int] = []
    for i, ti in enumerate(tl):
        if ti - last_t >= every_s:
            fix_at.append(i)
            last_t = ti
    return fix_at, last_t


def track_inserts(vals: np.ndarray, fix_at: list[int], cols, log_ns: list[int]) -> list[Insert]:
    """The track points of rows ``fix_at``, one per (channel index, encoder, lat, lon, depth column)
    of ``cols``, in decimal degrees with altitude = -depth; rows without a finite position are left out."""
    inserts: list[Insert] = []
    if not fix_at:
        return inserts
    sub = vals[fix_at]
    tracks = []
    for ch_i, encoder, la, lo, de in cols:
        alt = (-sub[:, de]).tolist() if de is not None else [0.0] * len(fix_at)
        tracks.append((ch_i, encoder, np.asarray(ddmm_to_deg(sub[:, la])).tolist(),
                       np.asarray(ddmm_to_deg(sub[:, lo])).tolist(), alt))
    isfinite = math.isfinite
    for j, i in enumerate(fix_at):
        ns = log_ns[i]
        fx = [(ch_i, ns, fe.encode(ns, lat[j], lon[j], alt[j] if isfinite(alt[j]) else 0.0))
              for ch_i, fe, lat, lon, alt in tracks if isfinite(lat[j]) and isfinite(lon[j])]
        if fx:
            inserts.append((i, 0, fx))
    return inserts


def publishing_order(inserts: list[Insert], n: int, log_ns: list[int], payloads: list[bytes]
                     ) -> tuple[list[int], list[int], list[bytes]]:
    """(channel indices, log times, payloads) of the batch: the ``n`` states (channel 0) with each
    insert after its row (events keep their order: the sort is stable)."""
    if not inserts:
        return [0] * n, log_ns, payloads
    inserts.sort(key=lambda x: (x[0], x[1]))
    chans: list[int] = []
    times: list[int] = []
    datas: list[bytes] = []
    prev = 0
    for r, _, msgs in inserts:
        if r + 1 > prev:
            chans.extend([0] * (r + 1 - prev))
            times.extend(log_ns[prev:r + 1])
            datas.extend(payloads[prev:r + 1])
            prev = r + 1
        for ch_i, ns, payload in msgs:
            chans.append(ch_i)
            times.append(ns)
            datas.append(payload)
    chans.extend([0] * (n - prev))
    times.extend(log_ns[prev:])
    datas.extend(payloads[prev:])
    return chans, times, datas
