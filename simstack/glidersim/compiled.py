"""The compiled engine: the runner's cycle loop flown by :func:`kernel_loop.fly_cycles`.

Why: with nothing recorded or watched, a run is the cycle loop and nothing else, and the loop is
~95 % interpreter overhead. Here the driver, the flight software and the runner's numbers are
packed into flat arrays, :func:`simstack.glidersim.kernel_loop.fly_cycles` flies up to
:data:`CHUNK_CYCLES` cycles compiled, and the arrays are unpacked into the objects again. A cycle
the kernel hands back (an event, a fix, a behaviour starting ...) is flown by the Python runner
itself (:meth:`simstack.glidersim.runner._Flight.fly` for one cycle), so every event is made by the
one Python definition, and the numbers are the Python engine's bit for bit
(``tests/test_kernel_flight.py``).

A run that records or has observers is flown the same way: the kernel writes each cycle's record
row into a buffer (the fields' sources found from the cycle schema, :func:`record_sources`), and
after each compiled call the rows go to the record (every ``every``-th cycle) and to each
observer's ``on_cycle`` in order, before the next Python cycle -- so records, observer calls and
their order (events come only from Python cycles) are the Python engine's bit for bit
(``tests/test_kernel_records.py``).

Which engine a run gets (``fly(..., engine=)``): ``"python"`` always the Python loop;
``"compiled"`` this loop wherever it can fly the run (:func:`why_not` says why not, and
``RunResult.meta["engine"]`` which one flew); ``"auto"`` (the default) this loop once the kernels
are loaded in the process (an ensemble's, a campaign's second run on), and before that for runs long
enough to pay for loading numba and its cached machine code (:data:`AUTO_MIN_MISSION_S`). Either
way the numbers are the same: the choice is only about speed.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from simstack.control.kernel.events_k import kernel_events
from simstack.control.kernel.fs_layout import EV_LEN
from drivers.protocol import COMMANDS
from simstack.cycle_schema import FIELDS_BY_NAME, RECORD_FIELDS
from simstack.glidersim.record import TRUTH_EVERY, CycleState
from simstack.jit import numba_enabled

__all__ = ["why_not", "CompiledLoop", "answer_plan", "record_sources", "CHUNK_CYCLES", "AUTO_MIN_MISSION_S",
           "ENGINES"]

#: cycles per call of the compiled loop (the Python runner checks a cancel between calls: ~0.03 s)
CHUNK_CYCLES = 4096
#: "auto" flies runs at least this long (s of mission) compiled in a process that has not loaded the
#: kernels yet: importing numba and loading the cached kernels costs ~0.55 s CPU once, the compiled
#: loop saves ~0.036 s per mission-hour of nsb3 (whole-process CPU, 3 to 24 h runs: break-even ~15 h)
AUTO_MIN_MISSION_S = 16 * 3600.0
ENGINES = ("auto", "python", "compiled")
_LOADED = False  #: a compiled run has flown in this process: its machine code is loaded


def why_not(flight: Any, engine: str) -> str | None:
    """None if ``flight`` (a :class:`simstack.glidersim.runner._Flight`) can be flown compiled, else why not."""
    if engine == "python":
        return "engine='python'"
    if flight.speed is not None:
        return "a paced run (speed=...)"
    if engine == "auto" and flight.max_mission_s is not None and flight.max_mission_s < AUTO_MIN_MISSION_S \
            and not _LOADED:
        return (f"engine='auto', max_mission_s < {AUTO_MIN_MISSION_S:g} s and the kernels not loaded in this "
                "process yet (loading them would cost more than they save)")
    if not numba_enabled():  # (after the cheap checks: this imports numba)
        return "numba is off (SIMSTACK_NO_NUMBA=1) or not installed"
    from drivers.kernel.pack import supported
    from drivers.simdrvr import SimDriver
    from simstack.control.kernel.pack_fs import supported_fs

    if type(flight.drv) is not SimDriver:
        return f"the driver is a {type(flight.drv).__name__}, not a SimDriver"
    if flight.full:
        missing = record_sources()[1]
        if missing:
            return f"the compiled loop has no source for the record field(s) {', '.join(missing)}"
    return supported(flight.drv) or supported_fs(flight.fs)


def record_sources() -> tuple[np.ndarray, tuple[str, ...]]:
    """(RMAP, missing): for each of :data:`RECORD_FIELDS` (in row order) the kernel's (source, index)
    it is read from (:mod:`simstack.glidersim.kernel_loop`'s SRC_* / V_*), and the fields it cannot source.

    Why built from the schema here: a field is found by its schema source (``fs.m_depth`` -> the F slot
    :mod:`simstack.control.kernel.pack_fs` packs ``m_depth`` into, ``sensor.m_battery`` -> its slot of
    the readings ...), so a field added to or moved in the schema cannot land in another's column: it
    is found or the run is not compiled. The ``run.`` and ``truth.`` sources are computed by the
    runner's ``_observe`` and the driver's ``truth_row``; their kernel twins are named here one by one.
    """
    from drivers.kernel import layout as DL
    from simstack.control.kernel import fs_layout as FL
    from drivers.protocol import READINGS
    from simstack.control.kernel.pack_fs import DR_ATTRS, FS_ATTRS
    from simstack.glidersim import kernel_loop as K

    run = {"t_s": (K.SRC_V, K.V_T_S), "m_lat": (K.SRC_V, K.V_M_LAT), "m_lon": (K.SRC_V, K.V_M_LON),
           "x_dr_state": (K.SRC_F, FL.DR_STATE), "x_wpt_index": (K.SRC_F, FL.X_WPT_INDEX),
           "x_inflecting": (K.SRC_F, FL.X_INFLECTING), "x_cycle_time": (K.SRC_V, K.V_CYCLE_TIME),
           "m_tot_num_inflections": (K.SRC_F, FL.M_TOT_NUM_INFLECTIONS), "x_dr_error_m": (K.SRC_V, K.V_DR_ERR)}
    truth = {"xs_lat": (K.SRC_V, K.V_XS_LAT), "xs_lon": (K.SRC_V, K.V_XS_LON), "xs_x_lmc": (K.SRC_V, K.V_XS_X),
             "xs_y_lmc": (K.SRC_V, K.V_XS_Y), "xs_depth": (K.SRC_D, DL.Z), "xs_water_vx": (K.SRC_D, DL.UC),
             "xs_water_vy": (K.SRC_D, DL.VC), "xs_speed": (K.SRC_D, DL.U), "xs_w": (K.SRC_D, DL.W),
             "xs_heading": (K.SRC_D, DL.PSI), "xs_glide_angle": (K.SRC_D, DL.GAMMA), "xs_aoa": (K.SRC_D, DL.ALPHA)}
    by_kind = {"run": run, "truth": truth,
               "sensor": {k: (K.SRC_R, i) for i, k in enumerate(READINGS)},
               "fs": {a: (K.SRC_F, i) for i, a in FS_ATTRS}, "dr": {a: (K.SRC_F, i) for i, a in DR_ATTRS}}
    rmap = np.zeros((len(RECORD_FIELDS), 2), dtype=np.int64)
    missing = []
    for j, name in enumerate(RECORD_FIELDS):
        f = FIELDS_BY_NAME[name]
        src = by_kind.get(f.kind, {}).get(f.attribute)
        if src is None:
            missing.append(f"{name} ({f.source})")
        else:
            rmap[j] = src
    return rmap, tuple(missing)


class CompiledLoop:
    """Flies a :class:`simstack.glidersim.runner._Flight` with the compiled loop and Python on WAKE."""

    def __init__(self, flight: Any, machine_code: str) -> None:
        from simstack.glidersim import kernel_loop as K

        self.flight = flight
        self.K = K
        #: how the machine code came (cached, or compiled in a child process: the runner's _machine_code)
        self.machine_code = machine_code if not _LOADED else "loaded"
        self.RN = np.zeros(K.RN_SIZE)
        self.SENT = np.full(len(COMMANDS), np.nan)
        self.wakes = 0
        self.calls = 0
        self.plans = 0
        self._drv_const: Any = None
        # the rows of the cycles flown compiled, when something records or watches (flight.full)
        self.full = flight.full
        nf = len(RECORD_FIELDS)
        self.RMAP = record_sources()[0] if self.full else np.zeros((nf, 2), dtype=np.int64)
        self.ROWS = np.empty((CHUNK_CYCLES if self.full else 0, nf))
        self.BEH = np.zeros(CHUNK_CYCLES if self.full else 0, dtype=np.int64)
        self.BIDX = np.zeros(0, dtype=np.int64)
        self.names: tuple[str, ...] = ("", "abort")
        self._t_col = RECORD_FIELDS.index("t_s")

    # ------------------------------------------------------------ the runner's numbers
    def _pack_runner(self) -> None:
        K, fl, RN = self.K, self.flight, self.RN
        trk, fs = fl.track, fl.fs
        RN[K.RN_N] = fl.n
        RN[K.RN_STEP_S] = fl.step_s
        RN[K.RN_T_MAX] = math.inf if fl.max_mission_s is None else fl.max_mission_s
        RN[K.RN_TRUTH_EVERY] = 1 if self.full else TRUTH_EVERY  # (the runner observes every cycle then)
        RN[K.RN_FULL] = 1.0 if self.full else 0.0
        RN[K.RN_ROWS] = 0.0
        RN[K.RN_DIST_TRUE] = trk.dist_true
        RN[K.RN_DIST_DR] = trk.dist_dr
        RN[K.RN_HAVE_PREV_T] = 0.0 if trk.prev_tx is None else 1.0
        RN[K.RN_PREV_TX] = 0.0 if trk.prev_tx is None else trk.prev_tx
        RN[K.RN_PREV_TY] = 0.0 if trk.prev_ty is None else trk.prev_ty
        RN[K.RN_PREV_DX] = trk.prev_dx
        RN[K.RN_PREV_DY] = trk.prev_dy
        RN[K.RN_DR_ERR] = trk.dr_err
        RN[K.RN_SAME_FRAME] = 1.0 if fl.same_frame else 0.0
        RN[K.RN_FS_LAT0] = fs.lat0
        RN[K.RN_FS_LON0] = fs.lon0
        RN[K.RN_FS_MLAT] = fl.mlat
        RN[K.RN_FS_MLON] = fl.mlon
        sent = fl.sent
        for j, k in enumerate(COMMANDS):
            self.SENT[j] = sent[k] if k in sent else math.nan
        if self.full:  # x_behavior: the behaviours' mission indexes and names, by position in cycle_list
            cl = fs.cycle_list
            self.BIDX = np.array([b.index for b in cl], dtype=np.int64)
            self.names = ("", "abort", *(b.name for b in cl))

    def _unpack_runner(self) -> None:
        K, fl, RN = self.K, self.flight, self.RN
        trk = fl.track
        fl.n = int(RN[K.RN_N])
        fl.t = fl.fs.t
        trk.dist_true = float(RN[K.RN_DIST_TRUE])
        trk.dist_dr = float(RN[K.RN_DIST_DR])
        if RN[K.RN_HAVE_PREV_T] != 0.0:
            trk.prev_tx, trk.prev_ty = float(RN[K.RN_PREV_TX]), float(RN[K.RN_PREV_TY])
        trk.prev_dx, trk.prev_dy = float(RN[K.RN_PREV_DX]), float(RN[K.RN_PREV_DY])
        trk.dr_err = float(RN[K.RN_DR_ERR])
        sent = fl.sent
        for j, k in enumerate(COMMANDS):
            v = float(self.SENT[j])
            if v == v or k in sent:
                sent[k] = v

    # ------------------------------------------------------------ the loop
    def fly(self, wall0: float) -> None:
        """Compiled chunks, a Python cycle wherever the kernel hands one back, until the run ends.

        Interrupted (Ctrl-C, or an observer's KeyboardInterrupt) the objects get the state the run
        reached -- an observer's interrupt at the cycle it was raised in, as the runner stops there."""
        global _LOADED
        self._arrays: tuple[Any, Any] | None = None  # (driver, flight-software arrays) while they hold the state
        try:
            self._fly(wall0)
            _LOADED = True
        except BaseException:
            if self._arrays is not None:
                self._unpack(*self._arrays)
            raise

    def _fly(self, wall0: float) -> None:
        from drivers.kernel.pack import pack
        from simstack.control.kernel.pack_fs import pack_fs

        K, fl = self.K, self.flight
        drv, fs = fl.drv, fl.fs
        cancel = fl.cancel
        da = fa = None
        last_ask = -1
        while True:
            if cancel is not None and cancel.is_set():
                if self._arrays is not None:
                    self._unpack(da, fa)
                fl.end_reason = "cancelled"
                return
            if self._arrays is None:
                da = pack(drv, da)
                fa = pack_fs(fs)
                self._pack_runner()
                self._arrays = (da, fa)
            n0 = int(self.RN[K.RN_N])
            # an observer may cancel or interrupt in on_cycle: the run then ends at that cycle (from a copy)
            start = self._state(da, fa) if self.full else None
            status = self._call(da, fa, CHUNK_CYCLES)
            events = kernel_events(fa.EV, fa.F, fs) if fa.F[EV_LEN] != 0.0 else []
            if self.RN[K.RN_ROWS]:
                self._row_at = -1
                try:
                    stop = self._hand_rows(n0, status == K.END_TIME, events)
                except BaseException:
                    if self._row_at >= 0:
                        self._fly_to(n0, self._row_at, start, da, fa)
                        self._unpack(da, fa)
                        fl.n -= 1  # (the runner does not count the cycle its observers interrupted)
                    raise
                if stop >= 0:
                    self._fly_to(n0, stop, start, da, fa)
                    self._unpack(da, fa)
                    fl.end_reason = "cancelled"
                    return
            elif events:
                self._emit(events)
            if status == K.NEED_PLAN:
                n = int(self.RN[K.RN_N])
                # a second request in the same cycle (two re-plans in one cycle): Python flies that cycle
                if n != last_ask and answer_plan(drv, da.PLAN):
                    last_ask = n
                    self.plans += 1
                    continue
                status = K.WAKE
            if status == K.LIMIT:
                continue  # the arrays are the state: fly on (a cancel is checked first)
            self._unpack(da, fa)
            if status == K.END_TIME:
                fl.end_reason = f"max_mission_s reached ({fl.max_mission_s:g} s)"
                return
            self.wakes += 1
            if fl.fly(wall0, max_cycles=1):
                return

    def _call(self, da: Any, fa: Any, n_max: int) -> int:
        self.calls += 1
        return self.K.fly_cycles(da.D, da.P, da.TA, da.TF, da.PLAN, da.Q, fa.F, fa.BK, fa.BS, fa.BD, fa.EV,
                                 self.RN, self.SENT, self.RMAP, self.ROWS, self.BEH, self.BIDX, n_max)

    def _state(self, da: Any, fa: Any) -> tuple[np.ndarray, ...]:
        """A copy of every array a call of the loop changes (to fly part of a chunk again)."""
        return tuple(a.copy() for a in (da.D, da.Q, da.PLAN, fa.F, fa.BK, fa.BS, fa.BD, self.RN, self.SENT))

    def _fly_to(self, n0: int, stop: int, start: tuple[np.ndarray, ...], da: Any, fa: Any) -> None:
        """Fly the last chunk (from cycle ``n0``) again from ``start`` up to its row ``stop``'s reading: the run
        ends there, as the runner ends a cycle whose observers set the cancel (before it actuates and
        advances). The same cycles, so the same numbers; their rows were handed on already."""
        K = self.K
        for a, b in zip((da.D, da.Q, da.PLAN, fa.F, fa.BK, fa.BS, fa.BD, self.RN, self.SENT), start):
            a[...] = b
        t_max = self.RN[K.RN_T_MAX]
        self.RN[K.RN_T_MAX] = self.ROWS[stop, self._t_col]  # the kernel ends at that cycle's reading
        status = self._call(da, fa, stop + 1)
        self.RN[K.RN_T_MAX] = t_max
        self.RN[K.RN_ROWS] = 0.0
        fa.F[EV_LEN] = 0.0  # (its events were handed on with their rows)
        if status != K.END_TIME or int(self.RN[K.RN_N]) != n0 + stop + 1:
            raise RuntimeError(f"compiled engine: flying the chunk again to the cancel did not end at its cycle "
                               f"(status {status})")

    def _emit(self, events: list[tuple[float, str, dict[str, Any]]]) -> None:
        """Events the kernel flew, to the run's events and the observers, as ``_observe`` hands them on."""
        fl = self.flight
        for e in events:
            fl.events.append(e)
            if fl.obs.observers:
                fl.obs.notify("on_event", e[0], e[1], e[2])

    def _hand_rows(self, n0: int, ended: bool, events: list[tuple[float, str, dict[str, Any]]] = ()) -> int:
        """The rows the kernel wrote (cycles n0, n0 + 1, ...) to the record and the observers, as the
        runner's ``_observe`` hands each cycle's row on: the record keeps every ``every``-th cycle, each
        observer gets ``on_cycle(t_s, CycleState(row, x_behavior))`` in order. Returns the row after
        whose observers the cancel was set (the run ends at that cycle), else -1; ``ended``: the last
        row ends the run anyway (max_mission_s, which the runner reports before a cancel). ``events``:
        those the kernel flew in these cycles, each handed on before its cycle's row (as ``_observe``
        does); those of cycles after a cancel are dropped with the cycles."""
        K, fl = self.K, self.flight
        n = int(self.RN[K.RN_ROWS])
        self.RN[K.RN_ROWS] = 0.0
        names = self.names
        beh = [names[c] for c in self.BEH[:n].tolist()]
        obs, cancel = fl.obs, fl.cancel
        upto, stop = n, -1
        try:
            pending = list(events)
            if obs.cycle_fns:
                it = self._t_col
                for i, (row, b) in enumerate(zip(self.ROWS[:n].tolist(), beh)):
                    upto = i + 1  # (the runner records a cycle before its observers see it)
                    self._row_at = i
                    row = tuple(row)
                    k = 0
                    while k < len(pending) and pending[k][0] <= row[it]:
                        k += 1
                    if k:
                        self._emit(pending[:k])
                        del pending[:k]
                    obs.cycle(row[it], CycleState(row, b))
                    if cancel is not None and cancel.is_set():
                        if not (ended and i == n - 1):
                            stop = i
                        break
                else:
                    upto = n
                    self._emit(pending)
            else:
                self._emit(pending)
        finally:
            every = fl.every
            if every:
                first = (-n0) % every  # the first row whose cycle number is a multiple of every
                fl.recorder.add_rows(self.ROWS[first:upto:every], beh[first:upto:every])
        return stop

    def _unpack(self, da: Any, fa: Any) -> None:
        """The arrays back into the objects (which then hold the state again)."""
        from drivers.kernel.pack import unpack
        from simstack.control.kernel.pack_fs import unpack_fs

        self._arrays = None
        unpack(da, self.flight.drv)
        unpack_fs(fa, self.flight.fs)
        self._unpack_runner()

    def meta(self) -> dict[str, Any]:
        """What the run's meta tells of this engine."""
        return {"engine": "compiled", "kernel_cycles": int(self.RN[self.K.RN_KERNEL_CYCLES]),
                "kernel_calls": self.calls, "kernel_wakes": self.wakes, "kernel_plans_answered": self.plans,
                "kernel_machine_code": self.machine_code}


def answer_plan(drv: Any, PLAN: np.ndarray) -> bool:
    """Answer the kernel's re-plan request in ``PLAN`` with the field's own vectorised call, on exactly
    the points :meth:`drivers.current_sampling.CurrentSampling._plan_current` would pass (the track,
    then the same points ``PLAN_DZ_M`` deeper). False if the field refuses them (out of the grid or
    its time span: the Python driver then flies the cycle and ends the run the way it does)."""
    from drivers.current_sampling import answer_plan as answer
    from drivers.kernel import layout as L
    from simstack.ocean.base import EnvironmentLimit

    try:
        answer(drv._field, PLAN)
    except EnvironmentLimit:
        PLAN[L.PLAN_REQ, 0] = L.REQ_NONE
        return False
    return True
