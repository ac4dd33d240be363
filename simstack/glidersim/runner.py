"""The Glider Simulator's runner: flight software and driver, cycle by cycle.

``fly(mission)`` wires the emulated flight software
(:class:`simstack.control.flight.FlightSoftware`, which knows only sensor
readings) to a driver satisfying :class:`drivers.protocol.GliderDriver`
(:class:`drivers.simdrvr.SimDriver`, which alone knows the truth). Each cycle::

    sensors = driver.sense()            # what the glider's sensors read now
    commands = fs.cycle(sensors)        # dead reckoning, behaviours, control
    truth   = driver.truth_row()        # simulation only: for the record / observers (same instant)
    driver.actuate(changed commands)    # only what changed; they act command_latency_s later
    driver.advance(x_cycle_time)        # u_cycle_time (+ the computer's overrun)

``fly`` is a pipeline of named steps: :func:`_check_options`, :func:`_latency_and_overrun`,
:func:`_start_flight_software` (the initial fix through the driver's GPS model), :func:`_run_meta`,
:class:`_Flight` (the cycle loop, its observers, record and track), :func:`_summary`.

Without records or observers the truth is read only every :data:`TRUTH_EVERY` cycles, at events and
at the end (distance, end position), which is what makes ``record=False`` the fastest mode.

The observers (telemetry, logs, progress) get ``on_cycle(t_s, state)`` with the state *at the time
of the sensor reading* (believed and true position of the same instant: their difference is the DR
error), a :class:`CycleState` (a read-only mapping over the record row, :mod:`simstack.cycle_schema`).

Clock: simulated time only. ``speed=None`` runs as fast as possible; a number paces the loop at that
many times real time against the wall clock. Records: see :mod:`simstack.glidersim.record`.
"""

from __future__ import annotations

import math
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping, Sequence

import numpy as np

from drivers.protocol import GliderDriver
from simstack.control.dead_reckoning import AWAITING_FIX, AWAITING_POSTFIX
from simstack.control.flight import ABORTED, RUNNING, FlightSoftware
from simstack.cycle_schema import RECORD_FIELDS
from simstack.ddmm_k import ddmm_to_deg_scalar, deg_to_ddmm_scalar
from simstack.geo import metres_per_degree
from simstack.glidersim.kernel_cache import machine_code_ready
from simstack.glidersim.record import CHUNK, TRUTH_EVERY, CycleState, Recorder, RowBuilder, RunValues
from simstack.ocean.base import EnvironmentLimit

__all__ = ["fly", "RunResult", "RECORD_FIELDS", "CHUNK", "CycleState", "make_driver", "RunnerError"]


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


def _load(mission: Any) -> Any:
    if isinstance(mission, (str, Path)):
        from simstack.control.mission_file import load_mission
        return load_mission(mission)
    return mission


def make_driver(vehicle: Any = None, environment: Any = None, start: Any = None,
                **driver_kwargs: Any) -> GliderDriver:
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
    for k, v in dict(getattr(vehicle, "flight_settings", ())).items():
        out.append((str(k), float(v), f"vehicle {name} flight_settings"))
    return out


def _check_options(speed: float | None, max_mission_s: float | None, record: bool | int) -> int:
    """Checked run options; returns the record interval (0: none, 1: every cycle, N: every Nth)."""
    if speed is not None and not (isinstance(speed, (int, float)) and math.isfinite(speed) and speed > 0):
        raise RunnerError(f"speed must be None (as fast as possible) or a positive factor, got {speed!r}")
    if max_mission_s is not None and not (math.isfinite(max_mission_s) and max_mission_s > 0):
        raise RunnerError(f"max_mission_s must be positive, got {max_mission_s!r}")
    every = 1 if record is True else (0 if record is False else int(record))
    if every < 0:
        raise RunnerError(f"record must be True, False or a positive int, got {record!r}")
    return every


def _latency_and_overrun(drv: GliderDriver, cycle_overrun_s: float | None,
                         command_latency_s: float | None) -> tuple[float, float]:
    """(command latency s, cycle overrun s): the caller's, else the vehicle's, else 0; the latency set
    on the driver (its actuators hold the one command queue)."""
    veh = drv.vehicle
    if cycle_overrun_s is None:
        cycle_overrun_s = float(getattr(veh, "cycle_overrun_s", 0.0) or 0.0)
    if command_latency_s is None:
        command_latency_s = float(getattr(veh, "command_latency_s", 0.0) or 0.0)
    lat = float(command_latency_s)
    if not (math.isfinite(lat) and lat >= 0):
        raise RunnerError(f"command_latency_s must be >= 0, got {command_latency_s!r}")
    if not (math.isfinite(cycle_overrun_s) and cycle_overrun_s >= 0):
        raise RunnerError(f"cycle_overrun_s must be >= 0, got {cycle_overrun_s!r}")
    drv.set_command_latency(lat)
    return lat, float(cycle_overrun_s)


def _start_flight_software(mission: Any, settings: Sequence[tuple[str, float, str]], drv: GliderDriver) -> FlightSoftware:
    """The flight software for ``mission``, holding the fix GliderDOS had when the mission started:
    a fix from the driver's GPS model (as every later fix; DDMM.mmm as the receiver reports it)."""
    lat_ddmm, lon_ddmm = drv.initial_fix()
    lat0, lon0 = ddmm_to_deg_scalar(lat_ddmm), ddmm_to_deg_scalar(lon_ddmm)
    if isinstance(mission, FlightSoftware):
        fs = mission
        if not fs.has_origin:
            fs.set_origin(lat0, lon0)
        return fs
    return FlightSoftware.from_mission(mission, settings, initial_fix=(lat0, lon0),
                                       vehicle_settings=_factory_settings(drv.vehicle))


def _run_meta(mission: Any, fs: FlightSoftware, drv: GliderDriver, overrun_s: float, latency_s: float,
              speed: float | None, max_mission_s: float | None) -> dict[str, Any]:
    """What ``on_start`` tells the observers (and ``RunResult.meta``)."""
    env = drv.env
    depth = env.water_depth_m
    return {"mission": getattr(mission, "name", fs.name), "path": getattr(mission, "path", None),
            "source_files": list(getattr(mission, "source_files", ())),
            "vehicle": drv.vehicle.name, "origin_lat": fs.lat0, "origin_lon": fs.lon0,
            "u_cycle_time": fs.u_cycle_time, "cycle_overrun_s": overrun_s,
            "u_use_current_correction": int(fs.use_cc), "start_time": drv.truth()["xs_present_time"],
            "command_latency_s": latency_s, "speed": speed, "max_mission_s": max_mission_s,
            "field": repr(env.field), "field_t0_s": env.field_t0_s,
            "water_depth_m": "callable" if callable(depth) else depth, "record_fields": RECORD_FIELDS,
            "sensor_settings": fs.kept_sensors()}  # sensors set but not modelled: the logs keep them


class _Observers:
    """The run's observers: an observer must not take the flight down (one that raises is reported on
    stderr, dropped and listed in ``errors``; the flight goes on)."""

    def __init__(self, observers: Sequence[Any]) -> None:
        self.observers = list(observers)
        self.errors: list[str] = []
        # the per-cycle calls, bound once and rebuilt only when an observer is dropped; a drop mid-cycle
        # replaces the tuple, so the loop over the old one still reaches the observers after it
        self.cycle_fns: tuple[tuple[Any, Any], ...] = tuple((o, o.on_cycle) for o in self.observers)

    def drop(self, o: Any, method: str, e: Exception) -> None:
        self.errors.append(f"{type(o).__name__}.{method}: {type(e).__name__}: {e}")
        print(f"simstack: observer {type(o).__name__} failed in {method} ({e}); dropped", file=sys.stderr)
        self.observers.remove(o)
        self.cycle_fns = tuple((ob, ob.on_cycle) for ob in self.observers)

    def notify(self, method: str, *args: Any) -> None:
        for o in list(self.observers):
            try:
                getattr(o, method)(*args)
            except Exception as e:
                self.drop(o, method, e)

    def cycle(self, t: float, state: CycleState) -> None:
        for o, fn in self.cycle_fns:
            try:
                fn(t, state)
            except Exception as e:
                self.drop(o, "on_cycle", e)


class _Track:
    """Distances flown (true, dead-reckoned), the last positions, the DR error, the last surfacing."""

    __slots__ = ("dist_true", "dist_dr", "prev_tx", "prev_ty", "prev_dx", "prev_dy", "dr_err", "snap")

    def __init__(self, dr: Any) -> None:
        self.dist_true = self.dist_dr = self.dr_err = 0.0
        self.prev_tx = self.prev_ty = None
        self.prev_dx, self.prev_dy = dr.x, dr.y
        self.snap: dict[str, Any] | None = None  # truth + DR at the last surfacing


class _Flight:
    """The cycle loop: sense, cycle the flight software, observe / record, actuate, advance."""

    def __init__(self, fs: FlightSoftware, drv: GliderDriver, observers: _Observers, every: int, overrun_s: float,
                 speed: float | None, max_mission_s: float | None, cancel: Any) -> None:
        self.fs, self.drv, self.obs, self.every = fs, drv, observers, every
        self.speed, self.max_mission_s, self.cancel = speed, max_mission_s, cancel
        self.step_s = fs.u_cycle_time + overrun_s
        #: every cycle is observed (the row built) when something records or watches at the start
        self.full = every > 0 or bool(observers.observers)
        self.recorder = Recorder(every)
        self.rows = RowBuilder()
        self.run = RunValues()
        self.run.x_cycle_time = self.step_s
        self.track = _Track(fs.dr)
        self.events: list[tuple[float, str, dict[str, Any]]] = []
        self.n = 0
        self.t = 0.0
        self.end_reason: str | None = None
        self.sent: dict[str, float] = {}
        self._actuate, self._advance = drv.actuate, drv.advance
        env_frame = drv.env.frame
        self.same_frame = env_frame.lat0_deg == fs.lat0 and env_frame.lon0_deg == fs.lon0
        self.mlat, self.mlon = metres_per_degree(fs.lat0)

    def _ending(self) -> str | None:
        """Why the run ends after this cycle, or None."""
        fs = self.fs
        if fs.status != RUNNING:
            return fs.abort_reason or fs.end_reason
        if self.max_mission_s is not None and self.t >= self.max_mission_s:
            return f"max_mission_s reached ({self.max_mission_s:g} s)"
        if self.cancel is not None and self.cancel.is_set():
            return "cancelled"
        return None

    def _pace(self, wall0: float) -> None:
        """A paced run (``speed``): wait until the wall clock catches up with the simulated one."""
        ahead = (self.fs.t + self.step_s) / self.speed - (time.perf_counter() - wall0)
        if ahead > 0:
            # a cancel reaches a paced run at once (the service's cancel sets it)
            self.cancel.wait(ahead) if hasattr(self.cancel, "wait") else time.sleep(ahead)

    def fly(self, wall0: float, max_cycles: int | None = None) -> bool:
        """Cycle until the mission ends, the time is up or the run is cancelled (True), or until
        ``max_cycles`` more cycles have been flown (False: the compiled engine hands back one cycle).

        Each cycle: sense, the flight software's cycle, (the truth observed), the commands that differ
        from the last ones sent to the driver (re-sending a target changes nothing), the truth advanced
        one cycle, the clock paced. Written as one loop with its names bound once: it runs every cycle.
        """
        fs, trk = self.fs, self.track
        sense, cycle, actuate, advance = self.drv.sense, fs.cycle, self._actuate, self._advance
        dr = fs.dr
        sent = self.sent
        sent_get = sent.get
        step_s = self.step_s
        paced = self.speed is not None
        full = self.full
        hypot = math.hypot
        t_max = math.inf if self.max_mission_s is None else self.max_mission_s
        cancel = self.cancel
        truth_every, running = TRUTH_EVERY, RUNNING
        n = self.n
        n_stop = math.inf if max_cycles is None else n + max_cycles
        try:
            while True:
                s = sense()
                cmds = cycle(s)
                t = self.t = fs.t
                if not (full or fs.events or n % truth_every == 0 or fs.status != running or t >= t_max
                        or (cancel is not None and cancel.is_set())):
                    # nothing records or watches: the truth is sampled (distance, end position), not built every cycle
                    n += 1
                    if not fs.gps_fix:
                        trk.dist_dr += hypot(dr.x - trk.prev_dx, dr.y - trk.prev_dy)
                    trk.prev_dx, trk.prev_dy = dr.x, dr.y
                else:
                    self.n = n
                    self._observe(s)
                    n = self.n = n + 1
                    reason = self._ending()
                    if reason is not None:
                        self.end_reason = reason
                        return True
                changed = {}
                for k, v in cmds.items():
                    if sent_get(k) != v:
                        changed[k] = sent[k] = v
                if changed:
                    actuate(changed)
                advance(step_s)
                if paced:
                    self._pace(wall0)
                if n >= n_stop:
                    return False
        finally:
            self.n = n  # also when interrupted: the cycles flown

    def true_position(self) -> tuple[float, float, tuple[float, ...]]:
        """The true position (m) in the flight software's frame, and the truth row it is in."""
        fs, truth, (ix, iy) = self.fs, self.drv.truth_row(), self.rows.truth_xy
        tx, ty = truth[ix], truth[iy]
        if not self.same_frame:  # true position in the flight software's frame
            ilat, ilon = self.rows.truth_latlon
            tx = (ddmm_to_deg_scalar(truth[ilon]) - fs.lon0) * self.mlon
            ty = (ddmm_to_deg_scalar(truth[ilat]) - fs.lat0) * self.mlat
            moved = list(truth)
            moved[ix], moved[iy] = tx, ty
            truth = tuple(moved)
        return tx, ty, truth

    def _observe(self, s: Mapping[str, float]) -> None:
        """The truth at this instant: distances, DR error, events; the row to the record / observers."""
        fs, trk, dr = self.fs, self.track, self.fs.dr
        tx, ty, truth = self.true_position()
        if trk.prev_tx is not None:
            trk.dist_true += math.hypot(tx - trk.prev_tx, ty - trk.prev_ty)
        trk.prev_tx, trk.prev_ty = tx, ty
        if not fs.gps_fix:
            trk.dist_dr += math.hypot(dr.x - trk.prev_dx, dr.y - trk.prev_dy)
        trk.prev_dx, trk.prev_dy = dr.x, dr.y
        trk.dr_err = math.hypot(dr.x - tx, dr.y - ty)
        ev = fs.events
        if ev:
            fs.events = []
            for e in ev:
                self.events.append(e)
                if e[1] == "surfacing":
                    trk.snap = {"t_s": e[0], "tx": tx, "ty": ty, "dx": dr.surf_x, "dy": dr.surf_y}
                if self.obs.observers:
                    self.obs.notify("on_event", e[0], e[1], e[2])
        rec = self.every and self.n % self.every == 0
        if not (self.obs.cycle_fns or rec):
            return
        run = self.run
        run.t_s = self.t
        run.m_lat = deg_to_ddmm_scalar(fs.lat0 + dr.y / fs.m_per_lat)
        run.m_lon = deg_to_ddmm_scalar(fs.lon0 + dr.x / fs.m_per_lon)
        run.x_dr_state = float(dr.state)
        run.x_wpt_index = float(fs.x_wpt_index)
        run.x_inflecting = 1.0 if fs.x_inflecting else 0.0
        run.m_tot_num_inflections = float(fs.m_tot_num_inflections)
        run.x_dr_error_m = trk.dr_err
        row = self.rows.row(run, s, fs, dr, truth)
        if rec:
            self.recorder.add(row, fs.x_behavior)
        if self.obs.cycle_fns:
            self.obs.cycle(self.t, CycleState(row, fs.x_behavior))


def _compiled_loop(flight: _Flight, engine: str, meta: dict[str, Any], machine_code: str) -> Any:
    """The compiled loop for ``flight`` if ``engine`` allows and it can fly it, else None; ``meta`` told which."""
    from simstack.glidersim.compiled import CompiledLoop, why_not

    why = why_not(flight, engine)
    meta["engine"] = "python" if why else "compiled"
    meta["engine_why"] = why
    meta["kernel_machine_code"] = machine_code
    return None if why else CompiledLoop(flight, machine_code)


def _summary(flight: _Flight, meta: Mapping[str, Any], wall: float) -> dict[str, Any]:
    """Where it ended (at the final surfacing: belief before the fix corrected it; else now), distances."""
    fs, trk, t = flight.fs, flight.track, flight.t
    dr = fs.dr
    if trk.prev_tx is None:  # stopped (cancelled, Ctrl-C) before its first cycle: where it still is
        trk.prev_tx, trk.prev_ty, _ = flight.true_position()
    snap = trk.snap
    at_surface_end = snap is not None and dr.state in (AWAITING_FIX, AWAITING_POSTFIX)
    if at_surface_end:
        ex_t, ey_t, ex_d, ey_d, t_end_pos = snap["tx"], snap["ty"], snap["dx"], snap["dy"], snap["t_s"]
    else:
        ex_t, ey_t, ex_d, ey_d, t_end_pos = trk.prev_tx, trk.prev_ty, dr.x, dr.y, t

    def _pos(x: float, y: float) -> dict[str, float]:
        la, lo = fs.lmc_to_deg(x, y)
        return {"lat": la, "lon": lo, "x_m": x, "y_m": y}

    return {
        "mission": meta["mission"], "mission_hours": t / 3600.0, "wall_s": wall, "cycles": flight.n,
        "speedup": t / wall if wall > 0 else float("inf"),
        "end_true": _pos(ex_t, ey_t), "end_dr": _pos(ex_d, ey_d), "end_t_s": t_end_pos,
        "end_at_surfacing": at_surface_end, "dr_error_m": math.hypot(ex_d - ex_t, ey_d - ey_t),
        "final_true": _pos(trk.prev_tx, trk.prev_ty), "final_dr": _pos(dr.x, dr.y),
        "final_dr_error_m": trk.dr_err, "surfacings": fs.surfacings, "gps_fixes": dr.fixes,
        "inflections": fs.m_tot_num_inflections, "distance_true_m": trk.dist_true, "distance_dr_m": trk.dist_dr,
        "abort": fs.abort_reason if fs.status == ABORTED or fs.abort_reason else None,
        "end_reason": flight.end_reason, "m_water_vx": dr.water_vx, "m_water_vy": dr.water_vy,
        "current_calls": flight.drv.current_calls, "observer_errors": list(flight.obs.errors),
        "not_modelled": list(fs.not_modelled),  # sensors the mission set that simstack keeps but does not model
    }


def fly(mission: Any, *, vehicle: Any = None, environment: Any = None, start: Any = None,
        observers: Sequence[Any] = (), speed: float | None = None, max_mission_s: float | None = None,
        cancel: Any = None, record: bool | int = True, settings: Sequence[tuple[str, float, str]] = (),
        driver: GliderDriver | None = None, cycle_overrun_s: float | None = None,
        command_latency_s: float | None = None, engine: str = "auto") -> RunResult:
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
    ``engine``: "auto" (default), "python" or "compiled": which loop flies a run that is not paced
    (:mod:`simstack.glidersim.compiled`; the same numbers, records and observer calls bit for bit;
    ``RunResult.meta["engine"]`` says which flew, ``meta["engine_why"]`` why not compiled).
    """
    every = _check_options(speed, max_mission_s, record)
    if engine not in ("auto", "python", "compiled"):
        raise RunnerError(f"engine must be 'auto', 'python' or 'compiled', got {engine!r}")
    mission = _load(mission)
    machine_code = machine_code_ready()
    drv = driver if driver is not None else make_driver(vehicle, environment, start)
    latency_s, overrun_s = _latency_and_overrun(drv, cycle_overrun_s, command_latency_s)
    fs = _start_flight_software(mission, settings, drv)
    meta = _run_meta(mission, fs, drv, overrun_s, latency_s, speed, max_mission_s)
    obs = _Observers(observers)
    obs.notify("on_start", meta)
    flight = _Flight(fs, drv, obs, every, overrun_s, speed, max_mission_s, cancel)
    loop = _compiled_loop(flight, engine, meta, machine_code)
    wall0 = time.perf_counter()
    interrupted = False
    try:
        if loop is not None:
            loop.fly(wall0)
        else:
            flight.fly(wall0)
    except KeyboardInterrupt:  # Ctrl-C: finish the record and tell the observers, then re-raise
        interrupted = True
        flight.end_reason = "interrupted"
    except EnvironmentLimit as e:  # beached, or out of the current file's grid / time span: the run ends, says why
        flight.end_reason = str(e)
        flight.events.append((flight.fs.t, "environment_limit", {"reason": str(e)}))
        obs.notify("on_event", flight.fs.t, "environment_limit", {"reason": str(e)})
    wall = time.perf_counter() - wall0
    if loop is not None:
        meta.update(loop.meta())
    arrays = flight.recorder.arrays()
    summary = _summary(flight, meta, wall)
    obs.notify("on_end", summary)
    if interrupted:
        raise KeyboardInterrupt
    return RunResult(arrays, flight.events, meta, summary, obs.errors)
