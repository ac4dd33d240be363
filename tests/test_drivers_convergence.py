"""The driver's truth converges with its sub-step: 20 minutes of inflection transients at sub-steps
h, h/4, h/16 against h/64 show (at least) second order.

Why it matters: the flight software samples the truth every 4 s and turns on thresholds (depth,
pitch); a truth that depends on where sub-steps end by millimetres flips such decisions and the
whole yo pattern shifts by a cycle. Before the fixes of this driver (exact sqrt|B| through neutral
buoyancy, Simpson's rule in transients, sub-steps ending at the stall kinks and at the
pitch-snap instant, fin at the sub-step middle, a continuous stalled turn rate) the depth
error fell only ~8x and the horizontal one ~5x for 4x finer sub-steps (orders 1.5 and 1.2).

The commands are open loop (a fixed schedule: pump, battery and fin switched every 300 s), so
every run sees the same inputs; the current is still water (the horizontal position then
depends on the glide and heading only).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from drivers.environment import Environment
from drivers.simdrvr import SimDriver
from drivers.state import StartState
from drivers.vehicle import comet, paper_glider
from simstack.geo import PAPER_ORIGIN
from simstack.ocean import UniformCurrent

DEFAULT_STEPS = dict(max_substep_s=1.0, max_steady_step_s=5.0, max_dynamic_step_s=2.0)


def run(vehicle, factor: float, duration_s: float = 1200.0, **driver_options) -> np.ndarray:
    """(z, x, y) after every 4 s cycle with every sub-step divided by ``factor``."""
    env = Environment(UniformCurrent(0.0, 0.0), PAPER_ORIGIN, water_depth_m=4000.0)
    drv = SimDriver(vehicle, env, StartState(pumped_cc=-vehicle.pump.maximum, heading_rad=math.radians(135),
                                             depth_m=20.0),
                    **{k: v / factor for k, v in DEFAULT_STEPS.items()}, **driver_options)
    out = []
    for k in range(int(duration_s / 4.0)):
        t = 4 * k
        if t % 300 == 0:
            up = (t // 300) % 2 == 1
            drv.actuate({"c_de_oil_vol": vehicle.pump.maximum if up else -vehicle.pump.maximum,
                         "c_battpos": 0.2 if up else 0.6, "c_fin": 0.1 if up else -0.1})
        drv.advance(4.0)
        out.append((drv.z, drv.x, drv.y))
    return np.array(out)


@pytest.mark.parametrize("make", [paper_glider, comet], ids=["paper_glider", "comet"])
def test_truth_converges_at_second_order_through_inflections(make):
    v = make()
    runs = {f: run(v, f) for f in (1, 4, 16, 64)}
    ref = runs[64]
    assert ref[:, 0].max() - ref[:, 0].min() > 40.0  # real yos: the transients are in there
    ez = {f: np.abs(runs[f][:, 0] - ref[:, 0]).max() for f in (1, 4, 16)}
    exy = {f: np.hypot(runs[f][:, 1] - ref[:, 1], runs[f][:, 2] - ref[:, 2]).max() for f in (1, 4, 16)}
    print(f"{v.name}: max |dz| vs h/64 at h, h/4, h/16: {ez[1]:.2e} {ez[4]:.2e} {ez[16]:.2e} m; "
          f"max |dxy|: {exy[1]:.2e} {exy[4]:.2e} {exy[16]:.2e} m")
    # second order: 4x finer sub-steps shrink the error 16x (against h/64: 16.9x); allow rounding
    # and the residual low-order terms down to 10x (depth) and 8x (position)
    assert ez[1] / ez[4] > 10.0, ez
    assert exy[1] / exy[4] > 8.0, exy
    assert ez[16] < ez[4] < ez[1] and exy[16] < exy[4] < exy[1]
    # and small at the default sub-step: well under a millimetre of depth through four inflections
    assert ez[1] < 1e-3, ez


def test_dynamic_glide_of_a_heeled_glider_converges_and_its_snap_stays_close():
    """comet with the dynamic flight model: a heeled glider whose turn reverses at every apex.

    Without the snap to the steady glide (``dynamic_snap_mps2=0``) the truth
    converges at (at least) second order like the steady model's; the heel's
    turn is integrated over each step's changing speed and split where the
    glide reverses (with the step's end speed, the track was off by 3.7 m
    after 20 minutes at the default sub-step). With the default snap the
    glide continues as the steady one plus its lag once settled (three calm
    sub-steps in a row, not the turning point of a swing): it stays within a
    centimetre of depth and 10 cm of track of the unsnapped truth.
    """
    v = comet().with_(flight_model="dynamic")
    truth = run(v, 64, dynamic_snap_mps2=0.0)
    ez, exy = {}, {}
    for f in (1, 4):
        r = run(v, f, dynamic_snap_mps2=0.0)
        ez[f] = np.abs(r[:, 0] - truth[:, 0]).max()
        exy[f] = np.hypot(r[:, 1] - truth[:, 1], r[:, 2] - truth[:, 2]).max()
    print(f"comet dynamic, no snap: max |dz| at h, h/4: {ez[1]:.2e} {ez[4]:.2e} m; |dxy| {exy[1]:.2e} {exy[4]:.2e} m")
    assert ez[1] / ez[4] > 10.0 and exy[1] / exy[4] > 10.0, (ez, exy)
    assert ez[1] < 1e-3 and exy[1] < 1e-2
    snapped = run(v, 1)
    dz = np.abs(snapped[:, 0] - truth[:, 0]).max()
    dxy = np.hypot(snapped[:, 1] - truth[:, 1], snapped[:, 2] - truth[:, 2]).max()
    print(f"comet dynamic, default snap vs the unsnapped truth: |dz| {dz:.2e} m, |dxy| {dxy:.2e} m")
    assert dz < 1e-2 and dxy < 0.1
