"""The compiled engine records and feeds observers bit for bit as the Python engine (issue 14).

Why these checks: a run that records or has observers is flown by the compiled loop too
(:mod:`simstack.glidersim.compiled`): the kernel writes each cycle's record row from the arrays
(``kernel_loop._write_row``, the field sources found from the cycle schema by
``compiled.record_sources``) and Python hands the rows to the record and the observers after each
compiled chunk. So (1) the two golden flights recorded by either engine must reproduce every field
stored in ``tests/golden/records.npz`` (from the code before the kernels existed) bit for bit, with
test_golden_records' own comparison; (2) real observers -- the Dinkum logger writing .dbd / .dba
files, the MCAP telemetry log -- must write the same files, and every observer call (cycles and
events, in order, every value) must be the same, with a record every 7th cycle (row selection
across the compiled chunks); (3) the runner's distances use CPython's ``math.hypot``, which the C
library's hypot does not reproduce, so the kernel's twin is checked against it.
"""

from __future__ import annotations

import filecmp
import math
import sys
from pathlib import Path

import numpy as np
import pytest

from simstack.jit import numba_enabled

sys.path.insert(0, str(Path(__file__).parent / "golden"))
sys.path.insert(0, str(Path(__file__).parent))
import flights  # noqa: E402
from test_golden_records import differences, stored  # noqa: E402,F401 (stored: the fixture)

NSB3 = flights.REPO / "missions" / "comet" / "missions" / "nsb3.mi"

pytestmark = pytest.mark.skipif(not numba_enabled(), reason="numba is off: the compiled engine is not used")


def test_py_hypot_is_cpythons_math_hypot():
    """Random pairs over 13 decades, nearly equal legs, signs, zeros, inf / nan: every result equal."""
    from simstack.glidersim.kernel_loop import py_hypot
    from simstack.jit import njit

    @njit
    def many(xs, ys):
        out = np.empty(len(xs))
        for i in range(len(xs)):
            out[i] = py_hypot(xs[i], ys[i])
        return out

    rng = np.random.default_rng(14)
    n = 100_000
    xs = np.concatenate([rng.normal(0, 1, n) * 10.0 ** rng.uniform(-8, 5, n), rng.uniform(-1e4, 1e4, n)])
    ys = np.concatenate([rng.normal(0, 1, n) * 10.0 ** rng.uniform(-8, 5, n), xs[n:] * (1 + rng.normal(0, 1e-3, n))])
    special = [(0.0, 0.0), (-0.0, 3.0), (math.inf, math.nan), (math.nan, 1.0), (-math.inf, 2.0), (5e-324, 1e-310),
               (1e308, 1e308), (3.0, -4.0)]
    xs = np.concatenate([xs, [a for a, _ in special]])
    ys = np.concatenate([ys, [b for _, b in special]])
    got = many(xs, ys)
    want = np.array([math.hypot(x, y) for x, y in zip(xs.tolist(), ys.tolist())])
    same = (got == want) | (np.isnan(got) & np.isnan(want))
    assert same.all(), f"{int((~same).sum())} differ, e.g. {xs[~same][:3]}, {ys[~same][:3]}"


@pytest.mark.parametrize("engine", ["compiled"])  # (the Python engine: tests/test_golden_records.py)
@pytest.mark.parametrize("flight", ["nsb3", "table11"])
def test_golden_records_by_either_engine(stored, tmp_path, flight, engine):
    if flight == "nsb3":
        res = flights.fly_nsb3(engine=engine)
        got = flights.numeric_arrays(res)
    else:
        res, extra = flights.fly_table11(tmp_path, engine=engine)
        got = flights.numeric_arrays(res, flights.TABLE11_EVERY)
        got.update({f"__{k}": v for k, v in extra.items()})
        got["__n_events"] = np.array([len(res.events)], float)
    assert res.meta["engine"] == engine, res.meta.get("engine_why")
    if engine == "compiled":  # the kernel flew the run, Python only the event cycles
        assert res.meta["kernel_cycles"] > 0.9 * res.summary()["cycles"], res.meta
    bad = differences(stored[flight], got, flight)
    assert not bad, f"{flight} record ({engine} engine) moved:\n" + "\n".join(bad)


class _Calls:
    """Every observer call of the run, with every value (the observers' view: row and x_behavior)."""

    def __init__(self) -> None:
        self.calls: list[tuple] = []

    def on_start(self, meta):
        self.calls.append(("start", meta["mission"]))

    def on_cycle(self, t, state):
        assert type(state.row) is tuple and all(type(v) is float for v in state.row)
        self.calls.append(("cycle", t, state.row, state.x_behavior))

    def on_event(self, t, kind, detail):
        self.calls.append(("event", t, kind, repr(detail)))

    def on_end(self, summary):
        self.calls.append(("end", summary["cycles"], summary["distance_true_m"], summary["distance_dr_m"]))


def _comet_nsb3_driver():
    """comet in 45 m of water off its first logged fix, as the golden nsb3 flight."""
    from drivers.environment import Environment
    from drivers.state import StartState
    from drivers.vehicle import comet
    from simstack.geo import LocalFrame
    from simstack.glidersim.runner import make_driver
    from simstack.ocean import UniformCurrent

    env = Environment(UniformCurrent(0.05, -0.03), LocalFrame(54.31612, 7.40984), water_depth_m=45.0)
    return make_driver(comet(), env, StartState(battpos_in=1.21))


def _fly_observed(engine: str, out: Path, hours: float = 6.0):
    from simstack.control.mission_file import load_mission
    from simstack.dinkum.observer import DinkumLogger
    from simstack.glidersim.runner import fly
    from simstack.telemetry.observer import telemetry_observers

    drv = _comet_nsb3_driver()
    calls = _Calls()
    obs = [calls, DinkumLogger(dbd_dir=out / "dbd", dba_dir=out / "dba", glider="krec")]
    obs += list(telemetry_observers("krec", mcap_path=out / "run.mcap", zenoh=False))
    res = fly(load_mission(NSB3), driver=drv, max_mission_s=hours * 3600.0, record=7, observers=obs, engine=engine)
    return res, calls.calls


def _same_tree(a: Path, b: Path) -> list[str]:
    """Files that differ (by bytes) or exist on one side only, under two directories."""
    cmp = filecmp.dircmp(a, b)
    out = [str(a / f) for f in cmp.left_only + cmp.right_only + cmp.funny_files]
    out += [str(a / f) for f in filecmp.cmpfiles(a, b, cmp.common_files, shallow=False)[1:] for f in f]
    for d in cmp.common_dirs:
        out += _same_tree(a / d, b / d)
    return out


def _mcap(path: Path) -> tuple[list, list, list]:
    from mcap.reader import make_reader

    with open(path, "rb") as f:
        r = make_reader(f)
        msgs = [(ch.topic, m.log_time, m.publish_time, m.sequence, m.data) for _, ch, m in r.iter_messages()]
    with open(path, "rb") as f:
        r = make_reader(f)
        meta = [(m.name, dict(m.metadata)) for m in r.iter_metadata()]
        att = [(a.name, a.log_time, a.data) for a in r.iter_attachments()]
    return msgs, meta, att


def test_observers_and_records_are_the_python_engines(tmp_path):
    """nsb3 6 h (surfacings, fixes, dives: Dinkum segments) with the Dinkum logger, the MCAP log, a
    call log and record=7: the same files, calls and records from both engines."""
    rp, cp = _fly_observed("python", tmp_path / "python")
    rc, cc = _fly_observed("compiled", tmp_path / "compiled")
    assert rp.meta["engine"] == "python" and rc.meta["engine"] == "compiled", rc.meta.get("engine_why")
    assert rc.meta["kernel_cycles"] > 0.9 * rc.summary()["cycles"]
    assert not rp.observer_errors and not rc.observer_errors
    # every call, in order, with every value (nan == nan: the calls are compared by their repr)
    assert len(cp) == len(cc) and sum(c[0] == "event" for c in cp) > 10
    assert repr(cp) == repr(cc)
    # the Dinkum files, byte for byte (their times are mission times)
    assert len(list((tmp_path / "python" / "dbd").glob("*.dbd"))) >= 3
    differ = set(_same_tree(tmp_path / "python", tmp_path / "compiled"))
    assert differ <= {str(tmp_path / "python" / "run.mcap")}, differ  # (the MCAP holds the wall clock)
    # the MCAP log: every message and attachment equal; of the metadata only the wall clock and path differ
    (mp, metp, ap), (mc, metc, ac) = _mcap(tmp_path / "python" / "run.mcap"), _mcap(tmp_path / "compiled" / "run.mcap")
    assert len(mp) > 5000 and mp == mc and ap == ac
    wall = {"wall_s", "speedup", "mcap_path"}
    assert [(n, {k: v for k, v in m.items() if k not in wall}) for n, m in metp] == \
        [(n, {k: v for k, v in m.items() if k not in wall}) for n, m in metc]
    # the record (every 7th cycle: its rows picked across the compiled chunks)
    ap_, ac_ = rp.arrays, rc.arrays
    assert ap_.keys() == ac_.keys() and len(ap_["t_s"]) == (rp.summary()["cycles"] + 6) // 7
    for k in ap_:
        assert np.array_equal(ap_[k], ac_[k], equal_nan=ap_[k].dtype.kind == "f"), k


def test_every_record_field_has_its_schema_source_and_an_unknown_one_is_refused(monkeypatch):
    """The kernel's column map is the schema's: each fs. / dr. field reads the F slot pack_fs packs that
    attribute into (checked on a packed flight software), each sensor. field its reading; a field whose
    source the kernel does not know leaves the run to the Python engine, which says which field."""
    from drivers.protocol import READINGS
    from simstack.control.kernel.pack_fs import pack_fs
    from simstack.cycle_schema import FIELDS_BY_NAME, FLIGHT_SOFTWARE, RECORD_FIELDS, CycleField
    from simstack.glidersim import compiled
    from simstack.glidersim import kernel_loop as K
    from simstack.glidersim.runner import _load, _start_flight_software, make_driver

    rmap, missing = compiled.record_sources()
    assert missing == () and rmap.shape == (len(RECORD_FIELDS), 2)
    drv = make_driver()
    fs = _start_flight_software(_load(NSB3), (), drv)
    fs.dr.x, fs.dr.y, fs.m_depth, fs.c_wpt_lat = 12.5, -7.25, 3.5, 5419.0  # (distinct values)
    F = pack_fs(fs).F
    for (src, k), name in zip(rmap.tolist(), RECORD_FIELDS):
        f = FIELDS_BY_NAME[name]
        if f.kind in ("fs", "dr"):
            obj = fs if f.kind == "fs" else fs.dr
            assert src == K.SRC_F and F[k] == float(getattr(obj, f.attribute)) or \
                (F[k] != F[k] and getattr(obj, f.attribute) != getattr(obj, f.attribute)), name
        elif f.kind == "sensor":
            assert (src, READINGS[k]) == (K.SRC_R, f.attribute), name
    fake = CycleField("m_fake_sensor", "m", "f4", FLIGHT_SOFTWARE, "fs.m_fake_sensor", "not a kernel field")
    monkeypatch.setattr(compiled, "RECORD_FIELDS", (*RECORD_FIELDS, fake.name))
    monkeypatch.setattr(compiled, "FIELDS_BY_NAME", {**FIELDS_BY_NAME, fake.name: fake})
    assert compiled.record_sources()[1] == ("m_fake_sensor (fs.m_fake_sensor)",)
    from simstack.glidersim.runner import fly

    res = fly(NSB3, max_mission_s=60.0, record=True, engine="compiled")
    assert res.meta["engine"] == "python" and "m_fake_sensor" in res.meta["engine_why"]


class _FailsAt:
    """An observer that raises at its n-th cycle (the runner drops it and flies on)."""

    def __init__(self, n: int) -> None:
        self.n = n

    def on_start(self, meta):
        pass

    def on_cycle(self, t, state):
        self.n -= 1
        if self.n == 0:
            raise RuntimeError(f"observer gave up at t = {t!r}")

    def on_event(self, t, kind, detail):
        pass

    def on_end(self, summary):
        pass


def test_an_observer_dropped_mid_chunk_is_dropped_at_the_same_cycle(capsys):
    """An observer raising in the middle of a compiled chunk: the same error (naming the same cycle's
    time), the other observers' calls unchanged, and the flight's distances as without records."""
    from simstack.glidersim.runner import fly

    got = {}
    for engine in ("python", "compiled"):
        calls = _Calls()
        res = fly(NSB3, driver=_comet_nsb3_driver(), max_mission_s=6 * 3600.0, record=False,
                  observers=[_FailsAt(1000), calls], engine=engine)
        assert res.meta["engine"] == engine, res.meta.get("engine_why")
        s = res.summary()
        got[engine] = (res.observer_errors, repr(calls.calls), s["distance_true_m"], s["distance_dr_m"],
                       s["final_dr_error_m"])
    assert got["python"][0] and got["python"][0] == got["compiled"][0]
    assert got["python"] == got["compiled"]
    assert "observer _FailsAt failed in on_cycle" in capsys.readouterr().err


@pytest.mark.parametrize("how", ["cancel", "interrupt"])
def test_a_cancel_or_interrupt_by_an_observer_ends_the_run_at_that_cycle(how):
    """An observer that sets the cancel in on_cycle (as the service's progress does) or raises
    KeyboardInterrupt (Ctrl-C): the run ends at that very cycle with either engine -- same end,
    summary, record, calls -- though the compiled loop had flown on to the end of its chunk (it flies
    that part again from a copy)."""
    import threading

    from simstack.glidersim.runner import fly

    got = {}
    for engine in ("python", "compiled"):
        ev = threading.Event()

        class StopAt(_Calls):
            def on_cycle(self, t, state):
                super().on_cycle(t, state)
                if t >= 5000.0:
                    if how == "interrupt":
                        raise KeyboardInterrupt
                    ev.set()

            def on_end(self, summary):
                s = dict(summary)
                s.pop("wall_s"), s.pop("speedup")
                self.calls.append(("end", repr(s)))
                self.summary = s

        calls = StopAt()
        try:
            res = fly(NSB3, driver=_comet_nsb3_driver(), max_mission_s=6 * 3600.0, record=3, observers=[calls],
                      cancel=ev, engine=engine)
            assert res.meta["engine"] == engine, res.meta.get("engine_why")
            arrays = repr({k: v.tolist() for k, v in res.arrays.items()})
        except KeyboardInterrupt:
            assert how == "interrupt"
            arrays = None
        s = calls.summary
        assert s["end_reason"] == ("cancelled" if how == "cancel" else "interrupted")
        assert 5000.0 <= s["mission_hours"] * 3600.0 < 5000.0 + 5.0
        got[engine] = (repr(calls.calls), arrays)
    assert got["python"][0] == got["compiled"][0]
    assert got["python"][1] == got["compiled"][1]
