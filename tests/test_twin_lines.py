"""The twin-line detector (``benchmarks/twin_lines.py``) on small synthetic trees, not on the live count.

Why: the issue's "below 800 lines" is measured by this script; a detector that stops seeing twins
(or counts tables as hand-written code) would move the number without any code changing.
"""

from __future__ import annotations

import importlib.util
import sys
import textwrap
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def tl():
    spec = importlib.util.spec_from_file_location("twin_lines", REPO / "benchmarks" / "twin_lines.py")
    mod = importlib.util.module_from_spec(spec)
    sys.modules["twin_lines"] = mod  # dataclasses look their module up
    spec.loader.exec_module(mod)
    return mod


def _write(root: Path, rel: str, src: str) -> None:
    p = root / rel
    p.parent.mkdir(parents=True, exist_ok=True)
    p.write_text(textwrap.dedent(src), encoding="utf-8")


KERNEL = '''
    from simstack.jit import njit


    @njit
    def drag_force(D, P):
        """The drag on the hull (N)."""
        rho = P[RHO]
        u = D[U]
        q = 0.5 * rho * u * u
        if q > P[QMAX]:
            q = P[QMAX]
        return q * P[CD] + D[BIAS]


    @njit
    def count_positive(A, n):
        total = 0
        for i in range(n):
            if A[i] > 0.0:
                total += 1
        return total
'''

PYTHON = '''
    class Hull:
        def drag_force(self) -> float:
            density = self.rho
            speed = self.u
            dyn = 0.5 * density * speed * speed
            if dyn > self.qmax:
                dyn = self.qmax
            return dyn * self.cd + self.bias


    def parse_line(text: str) -> list[str]:
        parts = text.split(",")
        out = {p.strip(): len(p) for p in parts if p}
        return sorted(out, key=lambda k: (out[k], k))
'''


def test_a_kernel_and_its_renamed_python_twin_are_found_an_unrelated_one_is_not(tl, tmp_path):
    _write(tmp_path, "drivers/kernel/hull_k.py", KERNEL)
    _write(tmp_path, "drivers/hull.py", PYTHON)
    c = tl.measure(tmp_path)
    assert sorted(k.name for k in c.kernels) == ["count_positive", "drag_force"]
    twins = {t.kernel.name: t for t in c.twins}
    assert list(twins) == ["drag_force"]  # count_positive resembles nothing
    t = twins["drag_force"]
    assert t.python.owner == "Hull" and t.python.name == "drag_force" and t.rule == "any"
    assert t.ratio > 0.9  # renamed locals and self.x for P[X] read alike
    assert c.kernel_twin_lines == t.kernel.lines == 8


LAYOUT = '''
    """Layout."""
    from state_table import OTHER, Table

    KIND_UNKNOWN = -1
    KIND_DRIFT_AT_DEPTH = 0
    KIND_GOTO_LIST = 1
    KIND_GOTO_WPT = 2
    KIND_PREPARE_TO_DIVE = 3

    DD_T = Table(16)
    DD_TARGET = DD_T.add("drift_at_depth", "target", "m", "")
    DD_BAND = DD_T.add("drift_at_depth", "band", "m",
                       "half width of the band")
    DD_Z_PREV = DD_T.add("drift_at_depth", "", "m", "the last depth", OTHER)
    NB = 16 + 3
'''

BEHAVIOR_K = '''
    from simstack.jit import njit


    @njit
    def drift_hold(F, BS, j):
        """DriftAtDepth.step."""
        z = F[FL.M_DEPTH]
        err = z - BS[j, B.DD_TARGET]
        if abs(err) <= BS[j, B.DD_BAND]:
            return 1
        BS[j, B.DD_Z_PREV] = z
        want_bpump(F, float(j), BS[j, B.DD_NEUTRAL] + 0.1 * err)
        return 0
'''

BEHAVIOR_PY = '''
    class Behavior:
        def step(self, fs) -> None:
            pass


    class DriftAtDepth(Behavior):
        name = "drift_at_depth"

        def hold(self, fs) -> None:
            depth = fs.m_depth
            miss = depth - self.target
            if abs(miss) <= self.band:
                fs.report(self, "at_depth", {"depth": depth, "band": self.band})
                self.t_in = fs.t if self.t_in is None else self.t_in
                for arg in ("target", "band"):
                    fs.log(self, arg, getattr(self, arg))
                if self.end_action == 1:
                    fs.abort(self, "drift ended")
                self.complete(fs)
                return
            self.z_prev = depth
            fs.want_bpump(self, self.neutral + 0.1 * miss)

        def describe(self) -> dict:
            return {"target": self.target, "band": self.band, "neutral": self.neutral, "z": self.z_prev}
'''


def test_a_behaviour_step_pairs_with_its_kinds_method(tl, tmp_path):
    _write(tmp_path, "simstack/control/kernel/behaviors_layout.py", LAYOUT)
    _write(tmp_path, "simstack/control/kernel/behavior_kinds_k.py", BEHAVIOR_K)
    _write(tmp_path, "simstack/control/behaviors/drift.py", BEHAVIOR_PY)
    kinds = tl.kind_names(tmp_path)
    assert kinds == ["drift_at_depth", "goto_list", "goto_wpt", "prepare_to_dive"]
    assert tl.kind_of("drift_hold", kinds) == ("drift_at_depth", ["hold"])
    assert tl.kind_of("prepare_step", kinds) == ("prepare_to_dive", ["step"])
    assert tl.kind_of("goto_wpt_step", kinds) == ("goto_wpt", ["step"])
    assert tl.kind_of("_leg_step", kinds) == ("", ["leg", "step"])
    kernels, _ = tl.collect(tmp_path)
    found = tl.behavior_twins(kernels, 0.6, root=tmp_path)  # the kind's bar: 0.4
    assert [(t.kernel.name, t.python.owner, t.python.name) for t in found] == [("drift_hold", "DriftAtDepth", "hold")]
    # the Python step reports an event where the kernel returns: too unlike for the general rule's 0.6,
    # alike enough for a pair the kind's name makes (0.4)
    assert 0.4 <= found[0].ratio < 0.6
    c = tl.measure(tmp_path)
    assert [(t.kernel.name, t.rule) for t in c.twins] == [("drift_hold", "behaviour")]
    assert tl.behavior_twins(kernels, 0.6, kind_threshold=0.6, root=tmp_path) == []
    # a kind with no method of that name: nothing to pair with
    assert tl.behavior_twins([tl.Func(kernels[0].path, "drift_describe_more", 1, 3, kernels[0].tokens)], 0.6,
                             root=tmp_path) == []


def test_tables_written_as_rows_or_calls_count_as_tables(tl):
    src = textwrap.dedent('''
        """A layout (docstring lines are not code)."""
        from table import Field, Table

        FIELDS = (
            Field("X", "m", "east"),
            Field("Y", "m", "north"),
        )
        ROWS = [("Z", "m", "depth, + down"), ("T", "s", "time")]
        FS = Table()
        U_CYCLE = FS.add("fs", "u_cycle_time", "s", "")
        M_DEPTH = FS.add("fs", "m_depth", "m",
                         "depth from the pressure")
        FS.add("fs", "spare", "", "a row nobody names")
        N = FS.next  # hand-written


        def pack(fs, F):
            F[U_CYCLE] = fs.u_cycle_time
            F[M_DEPTH] = fs.m_depth
    ''')
    code, tables = tl.source_bridge_lines(src)
    assert tables == 4 + 1 + 4  # the Field tuple, the tuple list, the three .add rows (one on two lines)
    # the hand-written lines: the import, FS = Table(), N = ..., def pack and its two lines
    assert code == 6
