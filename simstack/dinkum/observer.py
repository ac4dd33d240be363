"""A run observer that writes the run as a glider would: ``.dbd`` / ``.sbd`` segments and ``.dba`` text.

A real glider closes one file and opens the next (a new *segment*) whenever
it surfaces and whenever it dives again, so one mission is a series of files
that ``dbdreader.MultiDBD`` reads as one. :class:`DinkumLogger` does the same
on the runner's ``surfacing`` and ``dive`` events (a run without such events
is one segment). It buffers a segment's cycles and encodes them in one
vectorised pass when the segment closes, so a cycle costs the run a few
dictionary look-ups, never a file write.

Every numeric key of the state (at the first cycle) is logged: the glider's own view (``m_``,
``c_``, ``x_`` ...) beside the simulation's truth (``xs_...``, and
``x_dr_error_m``), so one file shows both. Names, units and byte sizes come
from :data:`simstack.control.sensors.SENSORS`; a numeric key the table does
not know is still logged (8-byte, unit ``nodim``) and listed in
:attr:`DinkumLogger.unlisted`, never dropped in silence.
"""

from __future__ import annotations

import math
import sys
import time
from pathlib import Path
from typing import Any, Iterable, Mapping, Sequence

import numpy as np

from simstack.dinkum.dba import write_dba
from simstack.dinkum.dbd import WrittenFile, write_dbd
from simstack.dinkum.names import DinkumName
from simstack.dinkum.sensor_list import DinkumSensor, SensorList
from simstack.observer import NullObserver
from simstack.outfiles import describe_os_error

__all__ = ["DinkumLogger", "table_sensors", "mark_updates", "SET_ON_EVENT"]

#: rows per buffer chunk: a segment costs 8 bytes per sensor and cycle, not a Python list per cycle
_CHUNK = 2048

#: Sensors the glider sets only when something happens, not every cycle: a GPS fix
#: (``m_gps_*``), a new depth-averaged current estimate (``m_water_vx/vy``), a new
#: waypoint or dive/climb command (``c_wpt_*``, ``c_pitch``, ``c_de_oil_vol``), an
#: inflection (``m_tot_num_inflections``). A Dinkum file marks such a sensor updated
#: only in the cycle it was set -- comet's own files: ``m_gps_lat`` 88 updates in
#: 6866 cycles, ``m_water_vx`` 6, ``c_wpt_lat`` 1 -- so a dbdreader script finds
#: the fixes and estimates by their updates. The flight software's state carries
#: the value it holds; a cycle that sets it is one where it changes (a new fix or
#: estimate never repeats the last to the bit). Every other sensor -- the measured
#: ones (depth, attitude, motor positions, time) and the simulation's truth
#: (``xs_...``) -- is updated every cycle.
SET_ON_EVENT: frozenset[str] = frozenset({
    "m_gps_lat", "m_gps_lon", "m_gps_status", "m_water_vx", "m_water_vy",
    "c_wpt_lat", "c_wpt_lon", "c_wpt_x_lmc", "c_wpt_y_lmc", "c_pitch", "c_de_oil_vol",
    "m_tot_num_inflections",
})


def mark_updates(columns: Mapping[str, np.ndarray], held: Mapping[str, float],
                 on_event: frozenset[str] = SET_ON_EVENT) -> dict[str, np.ndarray]:
    """Per-cycle columns with the :data:`SET_ON_EVENT` sensors NaN (not updated) in every cycle
    that does not change them; ``held``: what each held before the first row (the file's
    initial line). Other columns are returned as given."""
    out = dict(columns)
    for n in on_event.intersection(columns):
        col = np.asarray(columns[n], dtype=float)
        full = np.concatenate(([held.get(n, np.nan)], col))
        # what the sensor held before each row: the last value it was set to (NaN rows set nothing)
        idx = np.maximum.accumulate(np.where(np.isfinite(full), np.arange(len(full)), 0))
        prev = full[idx][:-1]
        out[n] = np.where(col == prev, np.nan, col)
    return out


def table_sensors() -> tuple[tuple[DinkumSensor, ...], dict[str, float]]:
    """The flight software's sensor table and the truth as Dinkum sensors (the numeric ones), and their
    numeric defaults."""
    from simstack.control.sensors import SENSORS

    sensors = []
    defaults: dict[str, float] = {}
    for name, d in SENSORS.items():
        if d.nbytes == 0:
            continue
        sensors.append(DinkumSensor(name, d.unit, d.nbytes))
        if isinstance(d.default, (int, float)) and math.isfinite(float(d.default)):
            defaults[name] = float(d.default)
    # the simulation's truth beside them (defined on the driver's side, simstack.cycle_schema)
    from simstack.cycle_schema import truth_dinkum_sensors

    for name, unit, nbytes, _ in truth_dinkum_sensors():
        sensors.append(DinkumSensor(name, unit, nbytes))
        if unit not in ("lat", "lon"):
            defaults[name] = 0.0
    return tuple(sensors), defaults


def _as_float(v: Any) -> float | None:
    """A state value as a float; None for values that are not numbers (strings)."""
    if v is None:
        return math.nan
    if isinstance(v, (bool, np.bool_)):
        return 1.0 if v else 0.0
    if isinstance(v, (int, float, np.integer, np.floating)):
        return float(v)
    return None


class DinkumLogger(NullObserver):
    """Write a run's cycles as Dinkum files.

    ``dbd_dir``: write ``.dbd`` (every sensor) there; ``sbd_sensors``: also a
    ``.sbd`` with just those sensors (``m_present_time`` is added: it is the
    time base) into ``dbd_dir``; ``dba_dir``: write the ``.dbd`` content as
    ``.dba`` text there. ``factored``: binary files rely on the ``.cac``
    cache file (``<dbd_dir>/cache/<crc>.cac``, always written) instead of
    carrying their sensor list. ``glider`` names the files (default: the run
    meta's ``glider``, else ``<vehicle>_sim``, else ``simglider``). ``segment_on``: event kinds that
    close a segment.
    """

    def __init__(
        self,
        *,
        dbd_dir: str | Path | None = None,
        dba_dir: str | Path | None = None,
        sbd_sensors: Sequence[str] | None = None,
        factored: bool = False,
        glider: str | None = None,
        mission_number: int = 0,
        sensors: Sequence[DinkumSensor] | None = None,
        segment_on: Iterable[str] = ("surfacing", "dive"),
        say_errors: bool = True,
    ) -> None:
        """``say_errors``: print a failed write's one line on stderr (off where the caller says it, e.g. a
        campaign that fails the leg); it is in ``report["error"]`` either way."""
        if dbd_dir is None and dba_dir is None:
            raise ValueError("DinkumLogger needs dbd_dir and/or dba_dir")
        if sbd_sensors and dbd_dir is None:
            raise ValueError("sbd files go beside the dbd files: give dbd_dir too")
        self.dbd_dir = Path(dbd_dir) if dbd_dir is not None else None
        self.dba_dir = Path(dba_dir) if dba_dir is not None else None
        self.factored = factored
        self.glider = glider
        self.mission_number = mission_number
        self._base_sensors = tuple(table_sensors()[0] if sensors is None else sensors)
        known = {s.name for s in self._base_sensors}
        self.sbd_sensors: tuple[str, ...] | None = None
        if sbd_sensors:
            unknown = [n for n in sbd_sensors if n not in known]
            if unknown:
                raise ValueError(f"unknown sbd sensor(s): {', '.join(unknown)}")
            names = list(dict.fromkeys(["m_present_time", *sbd_sensors]))
            self.sbd_sensors = tuple(names)
        self.segment_on = frozenset(segment_on)
        self.mission_name = "UNKNOWN.MI"
        self.unlisted: list[str] = []
        self.skipped_non_numeric: set[str] = set()
        #: sbd sensors the run never handed over (their column stays empty)
        self.sbd_not_in_state: list[str] = []
        self.written: list[WrittenFile] = []
        self.written_dba: list[Path] = []
        self._sensors: tuple[DinkumSensor, ...] | None = None
        self._names: list[str] = []
        # where the logged sensors sit in the runner's row (CycleState.row), once seen (_row_map)
        self._row_fields: tuple[str, ...] | None = None
        self._row_pos = self._row_src = np.zeros(0, dtype=np.int64)
        # the open segment's cycles: full numpy chunks plus the one being filled
        self._chunks: list[np.ndarray] = []
        self._buf: np.ndarray | None = None
        self._nbuf = 0
        self._name: DinkumName | None = None
        self._last: dict[str, float] = {}
        self._segment = 0
        self._settings: dict[str, Any] = {}
        self._consts: dict[str, float] = {}
        #: ``error``: set (one line) when a file could not be written; the logger then stops
        self.report: dict[str, Any] = {}
        self._say_errors = say_errors
        self._stopped = False

    # -- RunObserver ---------------------------------------------------------
    def on_start(self, meta: Mapping[str, Any]) -> None:
        path = meta.get("path") or meta.get("mission_file")
        mission = meta.get("mission_name") or meta.get("mission")
        if isinstance(path, (str, Path)) and str(path):
            self.mission_name = Path(str(path)).name
        elif isinstance(mission, (str, Path)) and str(mission):
            m = Path(str(mission)).name
            self.mission_name = m if "." in m else m + ".mi"
        self.mission_name = self.mission_name.upper().replace(" ", "_")
        # sensors the mission set that the simulation does not model: logged holding their value
        self._settings = {str(k): v for k, v in dict(meta.get("sensor_settings") or {}).items()}
        if self.glider is None:
            g, v = meta.get("glider"), meta.get("vehicle")
            if isinstance(g, str) and g:
                self.glider = g
            elif isinstance(v, str) and v:  # comet_sim: the vehicle model's name, never the real glider's
                self.glider = f"{v}_sim"
            else:
                self.glider = "simglider"
        self.glider = "".join(c if (c.isalnum() or c == "_") else "_" for c in self.glider)

    def on_cycle(self, t_s: float, state: Mapping[str, Any]) -> None:
        if self._stopped:
            return
        if self._sensors is None:
            self._setup(state)
        fields = getattr(state, "fields", None)
        if fields is not None and fields is self._row_fields:
            if self._from_row(t_s, state.row):
                return
        elif fields is not None and self._row_fields is None and hasattr(state, "row"):
            self._row_map(fields)
            if self._from_row(t_s, state.row):
                return
        row = [math.nan] * len(self._names)
        get = state.get
        for i, n in enumerate(self._names):
            v = get(n)
            if type(v) is float:  # the common case, without a call
                row[i] = v
                continue
            f = _as_float(v)
            if f is None:
                self.skipped_non_numeric.add(n)
                continue
            row[i] = f
        if self._t_s_as_secs:
            row[self._secs_index] = float(t_s)
        if self._buf is None or self._nbuf == _CHUNK:
            if self._buf is not None:
                self._chunks.append(self._buf)
            self._buf = np.empty((_CHUNK, len(self._names)))
            self._nbuf = 0
        self._buf[self._nbuf] = row
        self._nbuf += 1

    def _row_map(self, fields: tuple[str, ...]) -> None:
        """Where each logged sensor sits in the runner's row (a :class:`CycleState`'s ``row``, in
        ``fields`` order): the logger then takes a cycle's values with one numpy gather instead of a
        dict look-up per sensor (that look-up was half of a compiled dbd run's time)."""
        at = {n: i for i, n in enumerate(fields)}
        pairs = [(i, at[n]) for i, n in enumerate(self._names) if n in at]
        self._row_pos = np.array([i for i, _ in pairs], dtype=np.int64)
        self._row_src = np.array([j for _, j in pairs], dtype=np.int64)
        self._row_fields = fields

    def _from_row(self, t_s: float, values: Sequence[Any]) -> bool:
        """The cycle's row from the runner's row (a sensor the row lacks reads nan, as ``state.get``
        gives None for it); False if a value is not a number (the general path then says which)."""
        try:
            arr = np.array(values, dtype=np.float64)
        except (TypeError, ValueError):
            return False
        if self._buf is None or self._nbuf == _CHUNK:
            if self._buf is not None:
                self._chunks.append(self._buf)
            self._buf = np.empty((_CHUNK, len(self._names)))
            self._nbuf = 0
        out = self._buf[self._nbuf]
        out[:] = math.nan
        out[self._row_pos] = arr[self._row_src]
        if self._t_s_as_secs:
            out[self._secs_index] = float(t_s)
        self._nbuf += 1
        return True

    def on_event(self, t_s: float, kind: str, detail: Mapping[str, Any]) -> None:
        if kind in self.segment_on and self._cycles_open():
            self._write_segment()

    def on_end(self, summary: Mapping[str, Any]) -> None:
        if self._cycles_open():
            self._write_segment()
        odd = sorted(self.skipped_non_numeric - {"x_behavior"})
        if odd:
            print(f"dinkum: not logged (values are not numbers): {', '.join(odd)}", file=sys.stderr)
        if self.sbd_not_in_state:
            print(f"dinkum: sbd sensor(s) the run does not log: {', '.join(self.sbd_not_in_state)}", file=sys.stderr)
        if self.unlisted:
            print(
                f"dinkum: logged sensor(s) not in the sensor table as 8-byte nodim: {', '.join(self.unlisted)}",
                file=sys.stderr,
            )

    # -- internals -----------------------------------------------------------
    def _cycles_open(self) -> bool:
        return not self._stopped and (bool(self._chunks) or self._nbuf > 0)

    def _write_segment(self) -> None:
        """Close the segment; a file that cannot be written (a full disk: any OSError) stops the
        logger with one line naming it -- every file written is whole (``write_whole``), none is cut."""
        try:
            self._close_segment()
        except OSError as e:
            self._stopped = True
            self._chunks, self._buf, self._nbuf = [], None, 0
            kept = [w.path for w in self.written] + list(self.written_dba)
            counts: dict[str, int] = {}
            for p in kept:
                counts[p.suffix] = counts.get(p.suffix, 0) + 1
            segs = sorted({p.stem.rsplit("-", 1)[1] for p in kept})
            what = (", ".join(f"{n} {ext}" for ext, n in counts.items()) + f" file(s) of segments {segs[0]}-{segs[-1]},"
                    " each complete") if kept else "no file"
            self.report["error"] = (
                f"Dinkum log {e.filename or self.dbd_dir or self.dba_dir}: {describe_os_error(e)}; "
                f"logging stopped, kept {what}")
            if self._say_errors:
                print(f"simstack: {self.report['error']}", file=sys.stderr, flush=True)

    def _setup(self, state: Mapping[str, Any]) -> None:
        """Fix the sensor list at the first cycle: the table's sensors the state carries, then unknown keys.

        Only what the run hands over is in the files: a sensor the state
        does not carry would show only a default, which the mission may have
        changed. The runner's ``t_s`` becomes ``m_present_secs_into_mission``.
        """
        base = list(self._base_sensors)
        known = {s.name for s in base}
        keys = {k for k, v in state.items() if isinstance(k, str) and _as_float(v) is not None}
        self._t_s_as_secs = "t_s" in keys and "m_present_secs_into_mission" not in keys
        keys.discard("t_s")
        if self._t_s_as_secs and "m_present_secs_into_mission" in known:
            keys.add("m_present_secs_into_mission")
        for k in sorted(keys - known):
            try:
                base.append(DinkumSensor(k, "nodim", 8))
                self.unlisted.append(k)
            except ValueError:
                self.skipped_non_numeric.add(k)
        self._consts = {}
        for k, (v, unit, nb) in getattr(self, "_settings", {}).items():
            if k not in keys:
                if k not in known:
                    base.append(DinkumSensor(k, unit, nb))
                self._consts[k] = float(v)
        self._sensors = tuple(base)
        self._row_fields = None  # (the sensor list is new: the row map is made again)
        present = [s.name for s in base if s.name in keys]
        self._names = present
        self._secs_index = present.index("m_present_secs_into_mission") if self._t_s_as_secs else -1
        self._full = SensorList(self._sensors, [*present, *self._consts])
        self._sbd = SensorList(self._sensors, self.sbd_sensors) if self.sbd_sensors else None
        if self._sbd is not None:
            missing = [n for n in self.sbd_sensors if n not in keys]
            if missing:
                self.sbd_not_in_state = missing
        self._last = {}

    def _free_mission_number(self, name: DinkumName) -> int:
        """The glider numbers its missions of a day; so do we, past any run already in the directories.

        Two runs into one directory then never overwrite each other, and a
        ``glider-YYYY-DDD-MM-*`` pattern picks one run.
        """
        from simstack.logtargets import claim_number

        stem = name.padded_filename.rsplit("-", 2)[0]  # glider-YYYY-DDD
        dirs = [d for d in (self.dbd_dir, self.dba_dir) if d is not None]
        return claim_number(dirs, stem, self.mission_number)  # O_EXCL: two runs never share a number

    def _close_segment(self) -> None:
        parts = self._chunks + ([self._buf[: self._nbuf]] if self._buf is not None else [])
        data = np.concatenate(parts) if parts else np.zeros((0, len(self._names)))
        self._chunks, self._buf, self._nbuf = [], None, 0
        columns = {n: data[:, i] for i, n in enumerate(self._names)}
        for n, v in self._consts.items():
            columns[n] = np.full(data.shape[0], v)
        t = columns.get("m_present_time")
        t0 = float(t[0]) if t is not None and np.isfinite(t[0]) else time.time()
        if self._name is None:
            first = DinkumName(self.glider or "simglider", t0, self.mission_number, 0)
            self._name = DinkumName(first.glider, t0, self._free_mission_number(first), 0)
        else:
            self._name = self._name.next_segment()
        if self._name.segment == 0:  # what the sensors held when the file opened: the first reading
            self._last = {n: float(columns[n][0]) for n in self._names if np.isfinite(columns[n][0])}
        initial = dict(self._last)
        initial["m_present_time"] = t0
        # held before this file: the previous segment's last values (the first file: its first cycle)
        columns = mark_updates(columns, initial if self._name.segment else {})
        if self.dbd_dir is not None:
            cache = self.dbd_dir / "cache"
            self.written.append(
                write_dbd(
                    self.dbd_dir, self._full, columns, self._name, extension="dbd",
                    mission_name=self.mission_name, factored=self.factored, cache_dir=cache, initial=initial,
                )
            )
            if self._sbd is not None:
                self.written.append(
                    write_dbd(
                        self.dbd_dir, self._sbd, columns, self._name, extension="sbd",
                        mission_name=self.mission_name, factored=self.factored, cache_dir=cache, initial=initial,
                    )
                )
        if self.dba_dir is not None:
            self.written_dba.append(
                write_dba(self.dba_dir, self._full, columns, self._name, extension="dbd", mission_name=self.mission_name)
            )
        # the next segment's initial line: what every sensor held when this one closed
        for i, n in enumerate(self._names):
            col = data[:, i]
            ok = np.flatnonzero(np.isfinite(col))
            if ok.size:
                self._last[n] = float(col[ok[-1]])
