"""The compiled engine: the runner's record-off loop flown by :func:`kernel_loop.fly_cycles`.

Why: with nothing recorded or watched, a run is the cycle loop and nothing else, and the loop is
~95 % interpreter overhead. Here the driver, the flight software and the runner's numbers are
packed into flat arrays, :func:`simstack.glidersim.kernel_loop.fly_cycles` flies up to
:data:`CHUNK_CYCLES` cycles compiled, and the arrays are unpacked into the objects again. A cycle
the kernel hands back (an event, a fix, a behaviour starting ...) is flown by the Python runner
itself (:meth:`simstack.glidersim.runner._Flight.fly` for one cycle), so every event is made by the
one Python definition, and the numbers are the Python engine's bit for bit
(``tests/test_kernel_flight.py``).

Which engine a run gets (``fly(..., engine=)``): ``"python"`` always the Python loop;
``"compiled"`` this loop wherever it can fly the run (:func:`why_not` says why not, and
``RunResult.meta["engine"]`` which one flew); ``"auto"`` (the default) this loop for runs long
enough to pay for loading numba and its cached machine code (:data:`AUTO_MIN_MISSION_S`).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from simstack.control.kernel.io_layout import COMMANDS
from simstack.jit import numba_enabled

__all__ = ["why_not", "CompiledLoop", "answer_plan", "CHUNK_CYCLES", "AUTO_MIN_MISSION_S", "ENGINES"]

#: cycles per call of the compiled loop (the Python runner checks a cancel between calls: ~0.03 s)
CHUNK_CYCLES = 4096
#: "auto" flies runs at least this long (s of mission) compiled: importing numba and loading the
#: cached kernels costs ~0.5 s CPU once, what the Python loop spends on ~3 mission-hours
AUTO_MIN_MISSION_S = 6 * 3600.0
ENGINES = ("auto", "python", "compiled")


def why_not(flight: Any, engine: str) -> str | None:
    """None if ``flight`` (a :class:`simstack.glidersim.runner._Flight`) can be flown compiled, else why not."""
    if engine == "python":
        return "engine='python'"
    if flight.every or flight.obs.observers:
        return "the run records or has observers (the compiled loop flies record=False runs without observers)"
    if flight.speed is not None:
        return "a paced run (speed=...)"
    if engine == "auto" and flight.max_mission_s is not None and flight.max_mission_s < AUTO_MIN_MISSION_S:
        return f"engine='auto' and max_mission_s < {AUTO_MIN_MISSION_S:g} s (the compile cache would not pay)"
    if not numba_enabled():  # (after the cheap checks: this imports numba)
        return "numba is off (SIMSTACK_NO_NUMBA=1) or not installed"
    from drivers.kernel.pack import supported
    from drivers.simdrvr import SimDriver
    from simstack.control.kernel.pack_fs import supported_fs

    if type(flight.drv) is not SimDriver:
        return f"the driver is a {type(flight.drv).__name__}, not a SimDriver"
    return supported(flight.drv) or supported_fs(flight.fs)


class CompiledLoop:
    """Flies a :class:`simstack.glidersim.runner._Flight` with the compiled loop and Python on WAKE."""

    def __init__(self, flight: Any) -> None:
        from simstack.glidersim import kernel_loop as K  # numba: loaded only for a compiled run

        self.flight = flight
        self.K = K
        self.RN = np.zeros(K.RN_SIZE)
        self.SENT = np.full(len(COMMANDS), np.nan)
        self.wakes = 0
        self.calls = 0
        self.plans = 0
        self._drv_const: Any = None

    # ------------------------------------------------------------ the runner's numbers
    def _pack_runner(self) -> None:
        from simstack.glidersim.runner import TRUTH_EVERY

        K, fl, RN = self.K, self.flight, self.RN
        trk, fs = fl.track, fl.fs
        RN[K.RN_N] = fl.n
        RN[K.RN_STEP_S] = fl.step_s
        RN[K.RN_T_MAX] = math.inf if fl.max_mission_s is None else fl.max_mission_s
        RN[K.RN_TRUTH_EVERY] = TRUTH_EVERY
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
        """Compiled chunks, a Python cycle wherever the kernel hands one back, until the run ends."""
        from drivers.kernel.pack import pack, unpack
        from simstack.control.kernel.pack_fs import pack_fs, unpack_fs

        K, fl = self.K, self.flight
        drv, fs = fl.drv, fl.fs
        cancel = fl.cancel
        da = fa = None
        packed = False
        last_ask = -1
        while True:
            if cancel is not None and cancel.is_set():
                if packed:
                    self._unpack(da, fa, unpack, unpack_fs)
                fl.end_reason = "cancelled"
                return
            if not packed:
                da = pack(drv, da)
                fa = pack_fs(fs)
                self._pack_runner()
                packed = True
            status = K.fly_cycles(da.D, da.P, da.TA, da.TF, da.PLAN, da.Q, fa.F, fa.BK, fa.BS, fa.BD,
                                  self.RN, self.SENT, CHUNK_CYCLES)
            self.calls += 1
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
            self._unpack(da, fa, unpack, unpack_fs)
            packed = False
            if status == K.END_TIME:
                fl.end_reason = f"max_mission_s reached ({fl.max_mission_s:g} s)"
                return
            self.wakes += 1
            if fl.fly(wall0, max_cycles=1):
                return

    def _unpack(self, da: Any, fa: Any, unpack: Any, unpack_fs: Any) -> None:
        unpack(da, self.flight.drv)
        unpack_fs(fa, self.flight.fs)
        self._unpack_runner()

    def meta(self) -> dict[str, Any]:
        """What the run's meta tells of this engine."""
        return {"engine": "compiled", "kernel_cycles": int(self.RN[self.K.RN_KERNEL_CYCLES]),
                "kernel_calls": self.calls, "kernel_wakes": self.wakes, "kernel_plans_answered": self.plans}


def answer_plan(drv: Any, PLAN: np.ndarray) -> bool:
    """Answer the kernel's re-plan request in ``PLAN`` with the field's own vectorised call, on exactly
    the points :meth:`drivers.current_sampling.CurrentSampling._plan_current` would pass (the track,
    then the same points ``PLAN_DZ_M`` deeper). False if the field refuses them (out of the grid or
    its time span: the Python driver then flies the cycle and ends the run the way it does)."""
    from drivers.current_sampling import PLAN_DZ_M
    from drivers.kernel import layout as L
    from simstack.ocean.base import EnvironmentLimit

    xs, ys, zs, ts = PLAN[L.PLAN_RX], PLAN[L.PLAN_RY], PLAN[L.PLAN_RZ], PLAN[L.PLAN_RT]
    try:
        u, v = drv._field.velocity(np.concatenate((xs, xs)), np.concatenate((ys, ys)),
                                   np.concatenate((zs, zs + PLAN_DZ_M)), np.concatenate((ts, ts)))
    except EnvironmentLimit:
        PLAN[L.PLAN_REQ, 0] = L.REQ_NONE
        return False
    n = len(xs)
    u = np.asarray(u, dtype=np.float64)
    v = np.asarray(v, dtype=np.float64)
    PLAN[L.PLAN_AU0], PLAN[L.PLAN_AU1] = u[:n], u[n:]
    PLAN[L.PLAN_AV0], PLAN[L.PLAN_AV1] = v[:n], v[n:]
    PLAN[L.PLAN_REQ, 0] = L.REQ_ANSWERED
    return True
