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

__all__ = ["why_not", "CompiledLoop", "CHUNK_CYCLES", "AUTO_MIN_MISSION_S", "ENGINES"]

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
        while True:
            if cancel is not None and cancel.is_set():
                fl.end_reason = "cancelled"
                return
            da = pack(drv)
            fa = pack_fs(fs)
            self._pack_runner()
            status = K.fly_cycles(da.D, da.P, da.TA, da.TF, da.PLAN, da.Q, fa.F, fa.BK, fa.BS, fa.BD,
                                  self.RN, self.SENT, CHUNK_CYCLES)
            self.calls += 1
            unpack(da, drv)
            unpack_fs(fa, fs)
            self._unpack_runner()
            if status == K.END_TIME:
                fl.end_reason = f"max_mission_s reached ({fl.max_mission_s:g} s)"
                return
            if status == K.WAKE:
                self.wakes += 1
                if fl.fly(wall0, max_cycles=1):
                    return

    def meta(self) -> dict[str, Any]:
        """What the run's meta tells of this engine."""
        return {"engine": "compiled", "kernel_cycles": int(self.RN[self.K.RN_KERNEL_CYCLES]),
                "kernel_calls": self.calls, "kernel_wakes": self.wakes}
