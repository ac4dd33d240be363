"""The compiled behaviours against the Python ones, cycle by cycle, on real missions.

Why this test: :func:`simstack.control.kernel.behaviors_k.behaviors_step` must do in every cycle where
nothing is reported exactly what FlightSoftware._behaviors_step does -- the same requests, the same
per-behaviour numbers, bit for bit -- and must WAKE wherever Python reports an event or changes a
behaviour's state. The Python runner flies the mission; before each Python behaviours step the flight
software's fields and its behaviours are packed and the kernel runs on the copy; after the Python step
both are compared.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pytest

from drivers.environment import Environment
from drivers.state import StartState
from drivers.vehicle import comet
from simstack.control.flight import FlightSoftware
from simstack.control.kernel import behaviors_layout as B
from simstack.control.kernel import fs_layout as FL
from simstack.control.kernel.behaviors_k import OK, WAKE, behaviors_step
from simstack.control.kernel.pack_behaviors import (kind_of, owner_code, owner_from_code, pack_behaviors,
                                                    unpack_behaviors)
from simstack.control.mission_file import load_mission
from simstack.geo import LocalFrame
from simstack.glidersim.runner import fly
from simstack.ocean import UniformCurrent

ROOT = Path(__file__).resolve().parents[1]
NAN = float("nan")

#: the flight software's attributes the behaviours read or write, with their F index
_ATTRS = (
    ("use_cc", FL.USE_CC), ("u_reqd_depth_at_surface", FL.U_REQD_DEPTH_AT_SURFACE),
    ("u_iridium_call_secs", FL.U_IRIDIUM_CALL_SECS), ("f_max_working_depth", FL.F_MAX_WORKING_DEPTH),
    ("pump_max", FL.PUMP_MAX), ("surface_battpos", FL.SURFACE_BATTPOS), ("cycle_index", FL.CYCLE_INDEX),
    ("m_present_time", FL.M_PRESENT_TIME), ("t", FL.T), ("dt", FL.DT), ("m_depth", FL.M_DEPTH),
    ("m_altitude", FL.M_ALTITUDE), ("m_battery", FL.M_BATTERY), ("m_lithium_battery_relative_charge", FL.M_CHARGE),
    ("gps_fix", FL.GPS_FIX), ("has_origin", FL.HAS_ORIGIN), ("m_dist_to_wpt", FL.M_DIST_TO_WPT),
    ("x_hit_a_waypoint", FL.X_HIT_A_WAYPOINT), ("t_last_comms", FL.T_LAST_COMMS),
    ("want_c_heading", FL.WANT_C_HEADING), ("pitch_mode", FL.PITCH_MODE), ("pitch_value", FL.PITCH_VALUE),
    ("bpump_value", FL.BPUMP_VALUE), ("surface_kit", FL.SURFACE_KIT), ("c_battpos", FL.C_BATTPOS),
    ("c_de_oil_vol", FL.C_DE_OIL_VOL), ("status", FL.STATUS), ("_idle_cycles", FL.IDLE_CYCLES),
    ("_abort_phase", FL.ABORT_PHASE))
_OWNERS = (("hdg_owner", FL.HDG_OWNER), ("pitch_owner", FL.PITCH_OWNER), ("bpump_owner", FL.BPUMP_OWNER),
           ("prev_hdg_owner", FL.PREV_HDG_OWNER), ("prev_pitch_owner", FL.PREV_PITCH_OWNER),
           ("prev_bpump_owner", FL.PREV_BPUMP_OWNER))
_DR = (("x", B.DR_X), ("y", B.DR_Y), ("state", B.DR_STATE), ("speed", B.DR_SPEED), ("avg_speed", B.DR_AVG_SPEED),
       ("water_vx", B.DR_WATER_VX), ("water_vy", B.DR_WATER_VY))


def pack_f(fs: FlightSoftware) -> np.ndarray:
    """The F fields the behaviours use (the rest nan), from the flight software's attributes."""
    F = np.full(FL.F_SIZE, NAN)
    for attr, i in _ATTRS:
        F[i] = float(getattr(fs, attr))
    wf = fs.want_fin_value
    F[FL.WANT_FIN_VALUE] = NAN if wf is None else float(wf)
    for attr, i in _OWNERS:
        F[i] = owner_code(fs.cycle_list, getattr(fs, attr))
    for attr, i in _DR:
        F[i] = float(getattr(fs.dr, attr))
    return F


def _bits(a: np.ndarray) -> np.ndarray:
    return np.ascontiguousarray(a).view(np.int64)


class _Compare:
    """Wraps FlightSoftware._behaviors_step: the kernel on packed copies, then the Python step, then ==."""

    def __init__(self) -> None:
        self.cycles = self.wakes = self.event_cycles = self.quiet_wakes = 0
        self.kinds_stepped: set[int] = set()

    def step(self, fs: FlightSoftware, python_step: Any) -> None:
        F = pack_f(fs)
        BK, BS, BD = pack_behaviors(fs)
        active = {int(BK[j]) for j in range(len(BK)) if BS[j, B.STATE] == B.ACTIVE}
        rc = behaviors_step(F, BK, BS, BD)
        n_ev = len(fs.events)
        python_step(fs)
        new_events = fs.events[n_ev:]
        F2 = pack_f(fs)
        BK2, BS2, BD2 = pack_behaviors(fs)
        self.cycles += 1
        changed = bool(new_events) or fs.status != 0 or fs._abort_phase != 0 \
            or not np.array_equal(BS[:, B.STATE], BS2[:, B.STATE])
        self.event_cycles += changed
        if rc == WAKE:
            self.wakes += 1
            self.quiet_wakes += not changed
            return
        assert rc == OK
        self.kinds_stepped |= active
        assert not changed, f"cycle {fs.cycle_index}: the kernel flew a cycle with {new_events}"
        bad = np.nonzero(_bits(F) != _bits(F2))[0]
        assert bad.size == 0, f"cycle {fs.cycle_index}: F fields {bad.tolist()} differ: {F[bad]} vs {F2[bad]}"
        assert np.array_equal(BK, BK2)
        badr, badc = np.nonzero(_bits(BS) != _bits(BS2))
        assert badr.size == 0, f"cycle {fs.cycle_index}: BS [{badr.tolist()}, {badc.tolist()}] differ: " \
                               f"{BS[badr, badc]} vs {BS2[badr, badc]}"
        assert np.array_equal(_bits(BD), _bits(BD2))


def _fly_compared(monkeypatch: pytest.MonkeyPatch, mission: str, hours: float) -> _Compare:
    cmp = _Compare()
    python_step = FlightSoftware._behaviors_step
    monkeypatch.setattr(FlightSoftware, "_behaviors_step", lambda fs: cmp.step(fs, python_step))
    env = Environment(UniformCurrent(0.0, 0.0), LocalFrame(54.31612, 7.40984), water_depth_m=45.0)
    m = load_mission(str(ROOT / mission))
    fly(m, vehicle=comet(), environment=env, start=StartState(battpos_in=1.21), max_mission_s=hours * 3600.0,
        record=False)
    return cmp


def test_nsb3_behaviours_match_python_cycle_by_cycle(monkeypatch: pytest.MonkeyPatch) -> None:
    """4 h of nsb3: a 3-hourly surfacing, the waypoint list, ~70 inflections; every quiet cycle equal."""
    cmp = _fly_compared(monkeypatch, "missions/comet/missions/nsb3.mi", 4.0)
    print(f"nsb3: {cmp.cycles} cycles, {cmp.wakes} wakes ({100.0 * cmp.wakes / cmp.cycles:.2f} %), "
          f"{cmp.event_cycles} with events or state changes, {cmp.quiet_wakes} wakes without")
    assert cmp.cycles > 3000
    assert {B.KIND_ABEND, B.KIND_SURFACE, B.KIND_GOTO_LIST, B.KIND_YO, B.KIND_PREPARE_TO_DIVE} <= cmp.kinds_stepped
    # every wake is a cycle Python reports on (or the first cycle, before any origin)
    assert cmp.quiet_wakes <= 1
    assert cmp.wakes < 0.05 * cmp.cycles


def test_pack_unpack_pack_is_identity() -> None:
    """The arrays survive a round trip through the objects, for every kind nsb3 and spiral fly."""
    for mission in ("missions/comet/missions/nsb3.mi", "missions/comet/spiral/missions/spiral_simstack.mi"):
        fs = FlightSoftware.from_mission(load_mission(str(ROOT / mission)), initial_fix=(54.3, 7.4))
        for b in fs.cycle_list:  # activate each as the flight software would, so every leg field exists
            b.activate(fs)
        BK, BS, BD = pack_behaviors(fs)
        assert B.KIND_UNKNOWN not in BK.tolist()
        BS[:, B.T_ENDED] = 12.5  # state the objects must take back
        unpack_behaviors(BK, BS, BD, fs)
        BK2, BS2, BD2 = pack_behaviors(fs)
        assert np.array_equal(BK, BK2) and np.array_equal(_bits(BS), _bits(BS2)) and np.array_equal(BD, BD2)
        assert all(b.t_ended == 12.5 for b in fs.cycle_list)
        for j, b in enumerate(fs.cycle_list):
            assert owner_from_code(fs.cycle_list, owner_code(fs.cycle_list, b)) is b
            assert kind_of(b) == BK[j]
