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
from simstack.control.kernel.behaviors_k import OK, WAKE, behaviors_step
from simstack.control.kernel.pack_behaviors import kind_of, pack_behaviors, supported_behaviors, unpack_behaviors
from simstack.control.kernel.pack_fs import pack_fs
from simstack.control.mission_file import load_mission
from simstack.geo import LocalFrame
from simstack.glidersim.runner import fly
from simstack.ocean import UniformCurrent

ROOT = Path(__file__).resolve().parents[1]

def pack_f(fs: FlightSoftware) -> np.ndarray:
    """F of the flight software (kfsa's pack_fs: every field, so a stray write of the kernel shows)."""
    return pack_fs(fs).F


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
    """24 h of nsb3: the 3- and 12-hourly surfacings, the waypoint list, ~270 inflections; every quiet cycle equal."""
    cmp = _fly_compared(monkeypatch, "missions/comet/missions/nsb3.mi", 24.0)
    print(f"nsb3: {cmp.cycles} cycles, {cmp.wakes} wakes ({100.0 * cmp.wakes / cmp.cycles:.2f} %), "
          f"{cmp.event_cycles} with events or state changes, {cmp.quiet_wakes} wakes without")
    assert cmp.cycles > 19000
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
        assert supported_behaviors(fs) is None
        assert [kind_of(b) for b in fs.cycle_list] == BK.tolist()
