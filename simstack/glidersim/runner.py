"""The Glider Simulator's runner: flight software and driver, cycle by cycle.

``fly(mission)`` wires the emulated flight software
(:class:`simstack.control.flight.FlightSoftware`, which knows only sensor
readings) to a ``simdrvr``-style driver (:class:`drivers.simdrvr.SimDriver`,
which alone knows the truth). Each cycle::

    sensors = driver.sense()            # what the glider's sensors read now
    commands = fs.cycle(sensors)        # dead reckoning, behaviours, control
    truth   = driver.truth_row()        # simulation only: for the record / observers (same instant)
    driver.actuate(changed commands)    # only what changed; command_latency_s > 0: that much later
    driver.advance(x_cycle_time)        # u_cycle_time (+ the computer's overrun)

Without records or observers the truth is read only every
:data:`TRUTH_EVERY` cycles, at events and at the end (distance, end
position), which is what makes ``record=False`` the fastest mode.

and the observers (telemetry, logs, progress) get ``on_cycle(t_s, state)``
with the state *at the time of the sensor reading* (believed and true
position of the same instant, so their difference is the DR error), as a
:class:`CycleState`: a read-only mapping over the record row (no dict is
built per cycle unless an observer asks for one).

Clock: simulated time only. ``speed=None`` runs as fast as possible; a
number paces the loop at that many times real time against the wall clock.

Records: per-cycle numpy arrays (``RunResult.arrays``), filled in chunks of
:data:`CHUNK` rows so the loop appends tuples and numpy converts them in
bulk, then copied chunk by chunk into one contiguous array per field;
``record=False`` keeps nothing per cycle (memory stays flat for month-long
runs: 30 days of nsb3 peak at ~33 MB RSS), ``record=N`` keeps every Nth
cycle (30 days, N = 15: ~66 MB), ``record=True`` all (30 days: ~370 MB).
"""

from __future__ import annotations

import math
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping, Sequence

import numpy as np

from simstack.control.dead_reckoning import AWAITING_FIX, AWAITING_POSTFIX, MISSION_START
from simstack.control.flight import (ABORTED, RUNNING, FlightSoftware, MissionConfigError, ddmm_to_deg_scalar,
                                     deg_to_ddmm_scalar)
from simstack.geo import LocalFrame, metres_per_degree

__all__ = ["fly", "RunResult", "RECORD_FIELDS", "CHUNK", "make_driver", "RunnerError"]

CHUNK = 4096
#: Without records or observers the truth is read every TRUTH_EVERY cycles (and at events and the end).
TRUTH_EVERY = 8

#: The numeric per-cycle fields recorded and handed to observers (x_behavior is added as a string).
RECORD_FIELDS: tuple[str, ...] = (
    "t_s", "m_present_time", "m_lat", "m_lon", "m_x_lmc", "m_y_lmc", "m_depth", "m_altitude",
    "m_pitch", "m_roll", "m_heading", "c_heading", "m_fin", "c_fin", "m_battpos", "c_battpos",
    "m_de_oil_vol", "c_de_oil_vol", "m_ballast_pumped", "m_water_vx", "m_water_vy", "m_speed",
    "m_avg_speed", "x_dr_state", "m_gps_lat", "m_gps_lon", "m_gps_status", "x_wpt_index",
    "c_wpt_lat", "c_wpt_lon", "c_wpt_x_lmc", "c_wpt_y_lmc", "m_dist_to_wpt", "c_pitch",
    "x_inflecting", "x_cycle_time", "m_tot_num_inflections",
    "xs_lat", "xs_lon", "xs_x_lmc", "xs_y_lmc", "xs_depth", "xs_water_vx", "xs_water_vy",
    "xs_speed", "xs_w", "xs_heading", "xs_glide_angle", "xs_aoa", "x_dr_error_m",
)


_FIELD_INDEX: dict[str, int] = {n: i for i, n in enumerate(RECORD_FIELDS)}


class CycleState(Mapping):
    """What observers get each cycle: a read-only ``{name: value}`` view of the record row.

    Why not a dict: the runner builds the row anyway (it is also the record),
    and a 50-key dict per cycle is most of what an observer that needs a few
    fields costs the flight. Single look-ups index the row; the first
    ``get``/``keys``/``items``/iteration builds the dict once for this cycle,
    so an observer reading every field pays what it paid before. An observer
    that wants raw speed can read ``row`` (the floats, in :data:`fields`
    order) and ``x_behavior`` directly. The view never changes once made: an
    observer may keep it.
    """

    __slots__ = ("row", "x_behavior", "_d")
    fields: tuple[str, ...] = RECORD_FIELDS

    def __init__(self, row: tuple[float, ...], x_behavior: str):
        self.row = row
        self.x_behavior = x_behavior
        self._d: dict[str, Any] | None = None

    def _dict(self) -> dict[str, Any]:
        d = self._d
        if d is None:
            d = self._d = dict(zip(RECORD_FIELDS, self.row))
            d["x_behavior"] = self.x_behavior
        return d

    def __getitem__(self, name: str) -> Any:
        i = _FIELD_INDEX.get(name)
        if i is not None:
            return self.row[i]
        if name == "x_behavior":
            return self.x_behavior
        raise KeyError(name)

    def __contains__(self, name: object) -> bool:
        return name in _FIELD_INDEX or name == "x_behavior"

    def __iter__(self):
        return iter(self._dict())

    def __len__(self) -> int:
        return len(RECORD_FIELDS) + 1

    @property
    def get(self):  # the dict's own (C) get: observers that call it per field stay as fast as with a dict
        return self._dict().get

    def keys(self):
        return self._dict().keys()

    def items(self):
        return self._dict().items()

    def values(self):
        return self._dict().values()

    def __eq__(self, other: object) -> bool:
        return self._dict() == (other._dict() if isinstance(other, CycleState) else other)

    __hash__ = None  # type: ignore[assignment]

    def __repr__(self) -> str:
        return f"CycleState({self._dict()!r})"


class RunnerError(ValueError):
    """Bad input to the runner (message says what)."""


@dataclass
class RunResult:
    """What a run produced: per-cycle arrays, events, and the summary.

    ``arrays[name]`` (numpy, one entry per recorded cycle; names as in
    :data:`RECORD_FIELDS` plus ``x_behavior``, a string array). ``events``:
    (t_s, kind, detail) in order. ``observer_errors``: observers that raised
    and were dropped (the run went on without them).
    """

    arrays: dict[str, np.ndarray]
    events: list[tuple[float, str, dict[str, Any]]]
    meta: dict[str, Any]
    _summary: dict[str, Any]
    observer_errors: list[str] = field(default_factory=list)

    def summary(self) -> dict[str, Any]:
        """mission_hours, wall_s, cycles, end_true / end_dr ({lat, lon, x_m, y_m}, decimal degrees), dr_error_m,
        surfacings, abort (reason or None), end_reason, distance_true_m, distance_dr_m, ..."""
        return dict(self._summary)

    def __getitem__(self, name: str) -> np.ndarray:
        return self.arrays[name]


def _columns(chunks: list[np.ndarray]) -> dict[str, np.ndarray]:
    """Row chunks -> one contiguous array per field, freeing each chunk as it is copied.

    ``np.empty`` pages are only touched when written, so the peak stays near
    one copy of the record (not two, as a concatenate would need).
    """
    total = sum(len(c) for c in chunks)
    data = np.empty((len(RECORD_FIELDS), total))
    pos = 0
    while chunks:
        c = chunks.pop(0)
        data[:, pos:pos + len(c)] = c.T
        pos += len(c)
        del c
    return {k: data[i] for i, k in enumerate(RECORD_FIELDS)}


def _load(mission: Any) -> Any:
    if isinstance(mission, (str, Path)):
        from simstack.control.mission_file import load_mission
        return load_mission(mission)
    return mission


def make_driver(vehicle: Any = None, environment: Any = None, start: Any = None, **driver_kwargs: Any) -> Any:
    """The default driver: comet in still, 1000 m deep water at the paper's origin, unless told otherwise."""
    from drivers.environment import Environment
    from drivers.simdrvr import SimDriver
    from drivers.state import StartState
    from drivers.vehicle import comet
    from simstack.geo import PAPER_ORIGIN
    from simstack.ocean import UniformCurrent

    vehicle = vehicle if vehicle is not None else comet()
    if environment is None:
        environment = Environment(UniformCurrent(0.0, 0.0), PAPER_ORIGIN, water_depth_m=1000.0)
    start = start if start is not None else StartState()
    return SimDriver(vehicle, environment, start, **driver_kwargs)


def _factory_settings(vehicle: Any) -> list[tuple[str, float, str]]:
    """Factory limits (f_) of the vehicle preset's motors, which the flight software must respect.

    On a glider these are the ``f_`` settings of its autoexec.mi; here they
    come from the driver's motor configuration (comet: pump +-233 cc as its
    logs show, battery -1.0..1.5 in), plus the preset's optional
    ``flight_settings`` mapping (sensor -> value). Without a preset, the
    sensor table's defaults stand. A mission's own ``sensor:`` lines and the
    caller's ``settings`` come after these, so they win.
    """
    name = getattr(vehicle, "name", "vehicle")
    out: list[tuple[str, float, str]] = []
    try:
        pump, batt, fin = vehicle.pump, vehicle.battpos, vehicle.fin
    except AttributeError:
        pass
    else:
        out += [
            ("f_ballast_pumped_safety_max", min(-pump.minimum, pump.maximum), f"vehicle {name} pump"),
            ("f_battpos_safety_max", float(batt.maximum), f"vehicle {name} battery"),
            ("f_battpos_safety_min", float(batt.minimum), f"vehicle {name} battery"),
            ("f_fin_safety_max", min(-fin.minimum, fin.maximum), f"vehicle {name} fin"),
        ]
    # a preset may carry the flight-software settings of that glider (its autoexec.mi), e.g. the
    # u_angle_of_attack its dead reckoning assumes: {sensor name: value}
    for k, v in dict(getattr(vehicle, "flight_settings", None) or {}).items():
        out.append((str(k), float(v), f"vehicle {name} flight_settings"))
    return out


def fly(mission: Any, *, vehicle: Any = None, environment: Any = None, start: Any = None,
        observers: Sequence[Any] = (), speed: float | None = None, max_mission_s: float | None = None,
        cancel: Any = None, record: bool | int = True, settings: Sequence[tuple[str, float, str]] = (),
        driver: Any = None, cycle_overrun_s: float | None = None,
        command_latency_s: float | None = None) -> RunResult:
    """Fly ``mission`` (a parsed Mission, or a path to a .mi) and return the :class:`RunResult`.

    ``vehicle`` / ``environment`` / ``start``: the driver's
    :class:`drivers.vehicle.VehicleConfig`, :class:`drivers.environment.Environment`,
    :class:`drivers.state.StartState` (defaults: comet, still water 1000 m
    deep at the paper's origin, at rest at the surface); or a ready ``driver``.
    ``observers``: :class:`simstack.observer.RunObserver` objects, called in
    the flight loop: they must return quickly (the protocol: a slow consumer
    drops data rather than block); one that raises is dropped with a message
    on stderr and listed in ``RunResult.observer_errors``, the flight goes on.
    Ctrl-C ends the run cleanly (``on_end`` is called) and is re-raised.
    ``speed``: None as fast as possible, else x real time. ``max_mission_s``:
    stop after this much mission time (s). ``cancel``: anything with
    ``is_set()``. ``record``: True every cycle, False none, N every Nth.
    ``settings``: (sensor, value, where) overrides after the mission's own
    ``sensor:`` lines (e.g. ``("u_cycle_time", 2.0, "--cycle")``).
    ``cycle_overrun_s``: how long the glider's computer runs past
    ``u_cycle_time`` each cycle (None: the vehicle's ``cycle_overrun_s`` if it
    has one, else 0; comet's logs show 0.465 s). ``command_latency_s``: how
    long after the cycle's sensor reading its commands reach the motors (s,
    may be longer than a cycle: they then act in a later one; None: the
    vehicle's ``command_latency_s`` if it has one, else 0; comet 7.5 s).
    """
    if speed is not None and not (isinstance(speed, (int, float)) and math.isfinite(speed) and speed > 0):
        raise RunnerError(f"speed must be None (as fast as possible) or a positive factor, got {speed!r}")
    if max_mission_s is not None and not (math.isfinite(max_mission_s) and max_mission_s > 0):
        raise RunnerError(f"max_mission_s must be positive, got {max_mission_s!r}")
    every = 1 if record is True else (0 if record is False else int(record))
    if every < 0:
        raise RunnerError(f"record must be True, False or a positive int, got {record!r}")
    mission = _load(mission)
    drv = driver if driver is not None else make_driver(vehicle, environment, start)
    veh = getattr(drv, "vehicle", vehicle)
    env = getattr(drv, "env", environment)
    if cycle_overrun_s is None:
        cycle_overrun_s = float(getattr(veh, "cycle_overrun_s", 0.0) or 0.0)
    if command_latency_s is None:
        command_latency_s = float(getattr(veh, "command_latency_s", 0.0) or 0.0)
    lat = float(command_latency_s)
    if not (math.isfinite(lat) and lat >= 0):
        raise RunnerError(f"command_latency_s must be >= 0, got {command_latency_s!r}")
    if not (math.isfinite(cycle_overrun_s) and cycle_overrun_s >= 0):
        raise RunnerError(f"cycle_overrun_s must be >= 0, got {cycle_overrun_s!r}")

    # the fix GliderDOS had when the mission started: the true start position
    tr0 = drv.truth()
    lat0, lon0 = ddmm_to_deg_scalar(tr0["xs_lat"]), ddmm_to_deg_scalar(tr0["xs_lon"])
    fs = mission if isinstance(mission, FlightSoftware) else FlightSoftware.from_mission(
        mission, settings, initial_fix=(lat0, lon0), vehicle_settings=_factory_settings(veh))
    if not fs.has_origin:
        fs._set_origin(lat0, lon0)
    frame = LocalFrame(fs.lat0, fs.lon0)
    mlat, mlon = metres_per_degree(frame.lat0_deg)
    env_frame = getattr(env, "frame", None)
    same_frame = env_frame is not None and env_frame.lat0_deg == fs.lat0 and env_frame.lon0_deg == fs.lon0

    observers = list(observers)
    obs_errors: list[str] = []
    meta = {"mission": getattr(mission, "name", fs.name), "path": getattr(mission, "path", None),
            "source_files": list(getattr(mission, "source_files", ())),
            "vehicle": getattr(veh, "name", None), "origin_lat": fs.lat0, "origin_lon": fs.lon0,
            "u_cycle_time": fs.u_cycle_time, "cycle_overrun_s": cycle_overrun_s,
            "u_use_current_correction": int(fs.use_cc), "start_time": tr0["xs_present_time"],
            "command_latency_s": lat,
            "speed": speed, "max_mission_s": max_mission_s,
            "field": repr(getattr(env, "field", None)), "field_t0_s": getattr(env, "field_t0_s", None),
            "water_depth_m": getattr(env, "water_depth_m", None) if not callable(getattr(env, "water_depth_m", None))
            else "callable", "record_fields": RECORD_FIELDS}

    # the per-cycle calls, bound once and rebuilt only when an observer is dropped (no list copy or
    # getattr per cycle); a drop mid-cycle replaces the tuple, so the loop over the old one still
    # reaches the observers after the dropped one, as on_event/on_start/on_end do
    cycle_fns: tuple[tuple[Any, Any], ...] = tuple((o, o.on_cycle) for o in observers)

    def _drop(o: Any, method: str, e: Exception) -> None:
        """An observer must not take the flight down: report it, drop it, go on."""
        nonlocal cycle_fns
        obs_errors.append(f"{type(o).__name__}.{method}: {type(e).__name__}: {e}")
        print(f"simstack: observer {type(o).__name__} failed in {method} ({e}); dropped", file=sys.stderr)
        observers.remove(o)
        cycle_fns = tuple((ob, ob.on_cycle) for ob in observers)

    def _notify(method: str, *args: Any) -> None:
        for o in list(observers):
            try:
                getattr(o, method)(*args)
            except Exception as e:
                _drop(o, method, e)

    _notify("on_start", meta)
    rows: list[tuple[float, ...]] = []
    chunks: list[np.ndarray] = []
    beh_codes: list[int] = []
    beh_names: dict[str, int] = {}
    events: list[tuple[float, str, dict[str, Any]]] = []
    end_reason = None
    wall0 = time.perf_counter()
    sense, actuate, advance = drv.sense, drv.actuate, drv.advance
    scheduled = bool(getattr(drv, "schedules_commands", False))  # optional: advance(dt, schedule)
    truth_row = getattr(drv, "truth_row", None)
    if truth_row is None:  # a driver with only the truth() dict: the same values, the slow way
        def truth_row() -> tuple[float, ...]:
            d = drv.truth()
            return (d["xs_lat"], d["xs_lon"], d["xs_x_lmc"], d["xs_y_lmc"], d["xs_depth"], d["xs_water_vx"],
                    d["xs_water_vy"], d["xs_speed"], d["xs_w"], d.get("xs_heading", math.nan),
                    d.get("xs_glide_angle", math.nan), d.get("xs_aoa", math.nan))
    n = 0
    dist_true = 0.0
    dist_dr = 0.0
    prev_tx = prev_ty = None
    prev_dx, prev_dy = fs.dr.x, fs.dr.y
    snap: dict[str, Any] | None = None  # truth + DR at the last surfacing
    t = 0.0
    dr_err = 0.0
    step = fs.u_cycle_time + cycle_overrun_s
    hypot = math.hypot
    nan = float("nan")
    sent: dict[str, float] = {}

    def _changed(cmds: Mapping[str, float]) -> dict[str, float]:
        """Only the commands that differ from the last ones sent (re-sending a target changes nothing)."""
        out = {}
        for k, v in cmds.items():
            if sent.get(k) != v:
                out[k] = sent[k] = v
        return out

    pending: list[list[Any]] = []  # [seconds until due, commands]: decided, not yet at the motors

    def _step(cmds: Mapping[str, float]) -> None:
        """Commands to the motors (now, or ``command_latency_s`` later, in a later cycle if the latency is
        longer than one), truth advanced, clock paced."""
        cmds = _changed(cmds)
        if lat <= 0.0:
            if cmds:
                actuate(cmds)
            advance(step)
        else:
            if cmds:
                pending.append([lat, cmds])
            due_now = []
            while pending and pending[0][0] <= step:
                due_now.append(pending.pop(0))
            if not due_now:
                advance(step)
            elif scheduled:
                advance(step, due_now)  # the driver acts on them where a sub-step ends
            else:  # a driver without schedules: advance to each, actuate, go on
                done = 0.0
                for due, c in due_now:
                    if due > done:
                        advance(due - done)
                        done = due
                    actuate(c)
                if step > done:
                    advance(step - done)
            for p_ in pending:
                p_[0] -= step
        if speed is not None:
            ahead = (fs.t + step) / speed - (time.perf_counter() - wall0)
            if ahead > 0:  # a cancel (an Event) ends the wait at once; --speed has a floor (simstack.limits)
                cancel.wait(ahead) if hasattr(cancel, "wait") else time.sleep(ahead)

    full = every > 0 or bool(observers)
    interrupted = False
    try:
        while True:
            s = sense()
            cmds = fs.cycle(s)
            t = fs.t
            dr = fs.dr
            ending = (fs.status != RUNNING or (max_mission_s is not None and t >= max_mission_s)
                      or (cancel is not None and cancel.is_set()))
            if not (full or ending or fs.events or n % TRUTH_EVERY == 0):
                # nothing records or watches: the truth is sampled (distance, end position), not built every cycle
                n += 1
                if not fs.gps_fix:
                    dist_dr += hypot(dr.x - prev_dx, dr.y - prev_dy)
                prev_dx, prev_dy = dr.x, dr.y
                _step(cmds)
                continue
            xs_lat, xs_lon, tx, ty, xs_depth, xs_vx, xs_vy, xs_speed, xs_w, xs_hdg, xs_gamma, xs_aoa = truth_row()
            # true and believed positions at this instant
            if not same_frame:
                tx = (ddmm_to_deg_scalar(xs_lon) - fs.lon0) * mlon
                ty = (ddmm_to_deg_scalar(xs_lat) - fs.lat0) * mlat
            if prev_tx is not None:
                dist_true += hypot(tx - prev_tx, ty - prev_ty)
            prev_tx, prev_ty = tx, ty
            if not fs.gps_fix:
                dist_dr += hypot(dr.x - prev_dx, dr.y - prev_dy)
            prev_dx, prev_dy = dr.x, dr.y
            dr_err = hypot(dr.x - tx, dr.y - ty)
            ev = fs.events
            if ev:
                fs.events = []
                for e in ev:
                    events.append(e)
                    if e[1] == "surfacing":
                        snap = {"t_s": e[0], "tx": tx, "ty": ty, "dx": dr.surf_x, "dy": dr.surf_y}
                    if observers:
                        _notify("on_event", e[0], e[1], e[2])
            rec = every and n % every == 0
            if observers or rec:
                lat_d = fs.lat0 + dr.y / fs.m_per_lat
                lon_d = fs.lon0 + dr.x / fs.m_per_lon
                row = (t, s["m_present_time"], deg_to_ddmm_scalar(lat_d), deg_to_ddmm_scalar(lon_d), dr.x, dr.y,
                       fs.m_depth, fs.m_altitude, fs.m_pitch, fs.m_roll, fs.m_heading, fs.c_heading, fs.m_fin,
                       fs.c_fin, fs.m_battpos, fs.c_battpos, fs.m_oil, fs.c_de_oil_vol, s["m_ballast_pumped"],
                       dr.water_vx, dr.water_vy, dr.speed, dr.avg_speed, float(dr.state), fs.m_gps_lat,
                       fs.m_gps_lon, s["m_gps_status"], float(fs.x_wpt_index), fs.c_wpt_lat, fs.c_wpt_lon,
                       fs.c_wpt_x, fs.c_wpt_y, fs.m_dist_to_wpt, fs.c_pitch, 1.0 if fs.x_inflecting else 0.0,
                       step, float(fs.m_tot_num_inflections),
                       xs_lat, xs_lon, tx, ty, xs_depth, xs_vx, xs_vy, xs_speed, xs_w, xs_hdg, xs_gamma, xs_aoa,
                       dr_err)
                if rec:
                    rows.append(row)
                    code = beh_names.get(fs.x_behavior)
                    if code is None:
                        code = beh_names[fs.x_behavior] = len(beh_names)
                    beh_codes.append(code)
                    if len(rows) >= CHUNK:
                        chunks.append(np.array(rows, dtype=np.float64))
                        rows = []
                if cycle_fns:
                    st = CycleState(row, fs.x_behavior)
                    for o, fn in cycle_fns:
                        try:
                            fn(t, st)
                        except Exception as e:
                            _drop(o, "on_cycle", e)
            n += 1
            if fs.status != RUNNING:
                end_reason = fs.abort_reason or fs.end_reason
                break
            if max_mission_s is not None and t >= max_mission_s:
                end_reason = f"max_mission_s reached ({max_mission_s:g} s)"
                break
            if cancel is not None and cancel.is_set():
                end_reason = "cancelled"
                break
            _step(cmds)
    except KeyboardInterrupt:  # Ctrl-C: finish the record and tell the observers, then re-raise
        interrupted = True
        end_reason = "interrupted"
    wall = time.perf_counter() - wall0
    if rows:
        chunks.append(np.array(rows, dtype=np.float64))
    arrays = _columns(chunks)
    names = np.array(sorted(beh_names, key=beh_names.get) or [""], dtype=str)
    arrays["x_behavior"] = names[np.asarray(beh_codes, dtype=int)] if beh_codes else np.zeros(0, dtype=str)

    # where it ended: at the final surfacing (belief before the fix corrected it), else now
    dr = fs.dr
    at_surface_end = snap is not None and dr.state in (AWAITING_FIX, AWAITING_POSTFIX)
    if at_surface_end:
        ex_t, ey_t, ex_d, ey_d, t_end_pos = snap["tx"], snap["ty"], snap["dx"], snap["dy"], snap["t_s"]
    else:
        ex_t, ey_t, ex_d, ey_d, t_end_pos = prev_tx, prev_ty, dr.x, dr.y, t

    def _pos(x: float, y: float) -> dict[str, float]:
        la, lo = fs.lmc_to_deg(x, y)
        return {"lat": la, "lon": lo, "x_m": x, "y_m": y}

    summary = {
        "mission": meta["mission"],
        "mission_hours": t / 3600.0,
        "wall_s": wall,
        "cycles": n,
        "speedup": t / wall if wall > 0 else float("inf"),
        "end_true": _pos(ex_t, ey_t),
        "end_dr": _pos(ex_d, ey_d),
        "end_t_s": t_end_pos,
        "end_at_surfacing": at_surface_end,
        "dr_error_m": hypot(ex_d - ex_t, ey_d - ey_t),
        "final_true": _pos(prev_tx, prev_ty),
        "final_dr": _pos(dr.x, dr.y),
        "final_dr_error_m": dr_err,
        "surfacings": fs.surfacings,
        "gps_fixes": dr.fixes,
        "inflections": fs.m_tot_num_inflections,
        "distance_true_m": dist_true,
        "distance_dr_m": dist_dr,
        "abort": fs.abort_reason if fs.status == ABORTED or fs.abort_reason else None,
        "end_reason": end_reason,
        "m_water_vx": dr.water_vx,
        "m_water_vy": dr.water_vy,
        "current_calls": getattr(drv, "current_calls", None),
        "observer_errors": list(obs_errors),
    }
    _notify("on_end", summary)
    if interrupted:
        raise KeyboardInterrupt
    return RunResult(arrays, events, meta, summary, obs_errors)
