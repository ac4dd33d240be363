"""simstack ensemble: the vectorised Simple Simulator against the scalar one, spread against perturbation,
a real Dask LocalCluster with a failing member, resume after a real kill, spec errors."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from simstack.ensemble.dataset import build_dataset, end_spread, write_dataset
from simstack.ensemble.members import member_dr_list, prepare, run_batch
from simstack.ensemble.perturb import EddyNoise, perturbed_current, perturbed_current_batch
from simstack.ensemble.simple_batch import fly_dr_lists
from simstack.ensemble.spec import SpecError, load_spec
from simstack.guidance.simple_sim import fly_dr_list

DATA = Path(__file__).parent / "data" / "ensemble"
ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def simple_spec():
    return load_spec(DATA / "short_simple.toml")


@pytest.fixture(scope="module")
def simple_plan(simple_spec):
    return prepare(simple_spec)


def _departures(shared, inputs):
    return np.array([shared.start_time_s + m["delay_s"] for m in inputs])


def test_vectorised_simple_simulator_matches_scalar_member_by_member(simple_spec, simple_plan):
    import dataclasses

    from simstack.ensemble.spec import Varied

    # every kind of variation the Simple Simulator has: forecast, departure, start position
    spec = dataclasses.replace(simple_spec, delay_h=Varied("uniform", (-2.0, 2.0)),
                               start_dx_m=Varied("normal", (0.0, 300.0)), start_dy_m=Varied("normal", (0.0, 300.0)))
    inputs = spec.member_inputs(10)
    sh = simple_plan
    b = fly_dr_lists(perturbed_current_batch(sh.current, sh.forecast, inputs),
                     np.stack([member_dr_list(m, sh) for m in inputs]), _departures(sh, inputs),
                     sh.v_dr_mps, sh.v_sim_mps, sh.climb_to_m, sh.dive_to_m)
    for i, m in enumerate(inputs):
        ref = fly_dr_list(perturbed_current(sh.current, sh.forecast, m), member_dr_list(m, sh),
                          sh.start_time_s + m["delay_s"], sh.v_dr_mps, sh.v_sim_mps, sh.climb_to_m, sh.dive_to_m)
        # the same arithmetic in the same order: the same step sequence and the same end point
        assert b.nsteps[i] == ref.nsteps and b.nrejected[i] == ref.nrejected
        np.testing.assert_allclose(b.end_xy[i], ref.end_xy, rtol=0, atol=1e-6)
        assert b.duration_s[i] == pytest.approx(ref.duration_s, abs=1e-6)
    # the members really differ (the comparison is not of 10 copies of one flight)
    assert end_spread(b.end_xy[:, 0], b.end_xy[:, 1]) > 100.0


def test_zero_perturbation_is_the_forecast_run(simple_spec, simple_plan):
    import dataclasses

    sh = simple_plan
    zero = sh.forecast.scaled(0.0)
    inputs = dataclasses.replace(simple_spec, forecast=zero).member_inputs(4)
    flat = perturbed_current_batch(sh.current, zero, inputs)
    b = fly_dr_lists(flat, np.stack([sh.xy_dr] * 4), sh.start_time_s, sh.v_dr_mps, sh.v_sim_mps,
                     sh.climb_to_m, sh.dive_to_m)
    from simstack.planner import load_scenario

    scn = load_scenario(simple_spec.scenario)
    ref = fly_dr_list(scn.make_field(), sh.xy_dr, sh.start_time_s, sh.v_dr_mps, sh.v_sim_mps, sh.climb_to_m,
                      sh.dive_to_m)
    np.testing.assert_allclose(b.end_xy, np.tile(ref.end_xy, (4, 1)), rtol=0, atol=1e-6)


def test_eddy_noise_is_divergence_free_with_the_rms_asked_for():
    f = EddyNoise.draw(3, rms_mps=0.05, modes=64, wavelength_m=80e3, period_s=3 * 86400.0)
    rng = np.random.default_rng(0)
    x, y = rng.uniform(-5e5, 5e5, (2, 20000))
    u, v = f.velocity(x, y, 0.0, 1e5)
    assert np.sqrt(np.mean(u ** 2 + v ** 2)) == pytest.approx(0.05, rel=0.05)
    h = 1.0  # central differences: du/dx + dv/dy = 0 to rounding
    ux = (f.velocity(x + h, y, 0, 1e5)[0] - f.velocity(x - h, y, 0, 1e5)[0]) / (2 * h)
    vy = (f.velocity(x, y + h, 0, 1e5)[1] - f.velocity(x, y - h, 0, 1e5)[1]) / (2 * h)
    assert np.max(np.abs(ux + vy)) < 1e-9


def test_spread_of_end_positions_grows_with_the_forecast_perturbation(simple_spec, simple_plan):
    sh = simple_plan
    spreads = {}
    for scale in (0.0, 0.5, 2.0):
        import dataclasses

        shs = dataclasses.replace(sh, forecast=sh.forecast.scaled(scale))
        spec = dataclasses.replace(simple_spec, forecast=shs.forecast)
        res = run_batch(spec.member_inputs(24), shs)
        assert all(r["error"] is None for r in res)
        spreads[scale] = end_spread([r["end_x_m"] for r in res], [r["end_y_m"] for r in res])
    assert spreads[0.0] == 0.0  # every member in the forecast itself: one end point
    assert spreads[2.0] > 2.0 * spreads[0.5] > 0.0, spreads


def test_local_cluster_records_a_failing_member_and_the_dataset_reads_back(tmp_path, simple_spec, simple_plan):
    import xarray as xr

    from simstack.ensemble.runner import dask_client, run_members
    from simstack.ensemble.store import MemberStore

    import logging

    from distributed import LocalCluster

    spec = load_spec(DATA / "short_glider.toml")
    shared = prepare(spec)
    inputs = spec.member_inputs(5)
    # an existing cluster reached by its address, as --scheduler does (the CLI test below starts its own)
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=":0",
                      silence_logs=logging.ERROR) as cluster, dask_client(scheduler=cluster.scheduler_address) as client:
        assert len(client.scheduler_info()["workers"]) == 2
        run = run_members(client, inputs, shared, MemberStore(tmp_path), progress=False)
        assert run.scheduler == cluster.scheduler_address and run.workers == 2
        # the vectorised Simple Simulator in tasks of 3 members: the same end points as one batch here
        sin = simple_spec.member_inputs(6)
        vec = run_members(client, sin, simple_plan, MemberStore(tmp_path / "simple"), progress=False, chunk=3,
                          task=run_batch)
        here = run_batch(sin, simple_plan)
        assert [r["result"]["end_x_m"] for r in vec.records] == [r["end_x_m"] for r in here]
    assert run.failed_members == [1, 4]  # pitch_zeta 1.5: the vehicle model refuses an overdamped pitch
    ds = build_dataset(run.records, shared, arrival_radius_m=spec.arrival_radius_m)
    path = write_dataset(ds, tmp_path / "ensemble.nc")
    back = xr.open_dataset(path)
    try:
        assert list(back["completed"].values) == [1, 0, 1, 1, 0]
        assert "pitch_zeta" in str(back["error"].values[1]) and back["error"].values[0] == ""
        ok = back["completed"].values == 1
        assert np.all(np.isfinite(back["end_x_m"].values[ok])) and np.all(np.isnan(back["end_x_m"].values[~ok]))
        # 1.5 mission hours flown by each member that flew, none by those that failed
        np.testing.assert_allclose(back["mission_hours"].values[ok], 1.5, atol=0.01)
        assert back.attrs["summary_completed"] == 3 and back.attrs["summary_failed"] == 2
        # the members' inputs are in the Dataset: current correction alternates, drag varies
        assert list(back["current_correction"].values) == [0, 1, 0, 1, 0]
        assert np.ptp(back["vehicle_cd0"].values) > 0
    finally:
        back.close()


def _ensemble_cmd(spec: Path, out: Path, *extra: str) -> list[str]:
    return [sys.executable, "-m", "simstack", "ensemble", str(spec), "--out", str(out), "--json", "--no-figures", *extra]


def test_resume_after_a_kill_recomputes_nothing_completed(tmp_path):
    spec = tmp_path / "kill.toml"
    spec.write_text((DATA / "short_glider.toml").read_text().replace(
        'scenario = "short_scenario.toml"', f'scenario = "{(DATA / "short_scenario.toml").as_posix()}"')
        .replace("pitch_zeta = { cycle = [0.447, 1.5, 0.447] }", "").replace("max_hours = 1.5", "max_hours = 2.0"))
    out = tmp_path / "out"
    n = 12
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    p = subprocess.Popen(_ensemble_cmd(spec, out, "--members", str(n), "--workers", "1"), env=env,
                         stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, start_new_session=True)
    members = out / "members"
    t0 = time.monotonic()
    try:
        while len(list(members.glob("m*.json"))) < 3:
            assert p.poll() is None, "the ensemble ended before it could be killed"
            assert time.monotonic() - t0 < 120, "no member finished in 120 s"
            time.sleep(0.05)
    finally:
        os.killpg(p.pid, signal.SIGKILL)  # the command, its LocalCluster's nanny and worker: all at once
        p.wait()
    done = {f.name: f.stat().st_mtime_ns for f in members.glob("m*.json")}
    assert 3 <= len(done) < n
    r = subprocess.run(_ensemble_cmd(spec, out, "--members", str(n), "--workers", "1", "--resume"), env=env,
                       capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    summary = json.loads(r.stdout.strip().splitlines()[-1])
    assert set(summary) >= {"members", "completed", "failed", "wall_s", "glider_hours", "dataset"}
    assert summary["reused"] == len(done) and summary["computed"] == n - len(done)
    assert summary["members"] == summary["completed"] == n and summary["failed"] == 0
    assert summary["glider_hours"] == pytest.approx(2.0 * n, abs=0.1)
    for name, mtime in done.items():  # not one completed member was flown (or written) again
        assert (members / name).stat().st_mtime_ns == mtime
    assert Path(summary["dataset"]).is_file()


@pytest.mark.parametrize("line, expected", [
    ('simulator = "boat"', "simulator: expected one of glider, simple"),
    ("[vehicle]\nwing_span = 1.0", "[vehicle] wing_span: unknown key"),
    ("[departure]\ndelay_h = { normal = [0.0] }", "[departure] delay_h: normal: expected 2 numbers"),
    ("[departure]\ndelay_h = { gamma = [1, 2] }", "[departure] delay_h: expected a number or one of"),
    ("[vehicle]\ncd0 = { normal = [0.15, 0.01] }", "[vehicle] cd0: the Simple Simulator has no vehicle model"),
])
def test_spec_errors_name_file_line_and_key(tmp_path, line, expected):
    text = (DATA / "short_simple.toml").read_text().replace(
        'scenario = "short_scenario.toml"', f'scenario = "{(DATA / "short_scenario.toml").as_posix()}"')
    if line.startswith("simulator"):
        text = text.replace('simulator = "simple"', line)
    else:
        text += "\n" + line + "\n"
    p = tmp_path / "bad.toml"
    p.write_text(text)
    with pytest.raises(SpecError) as e:
        load_spec(p)
    msg = str(e.value)
    assert msg.startswith(f"{p}:") and expected in msg
    lineno = int(msg.split(":")[1])
    key = expected.split("]")[-1].split(":")[0].strip() if "]" in expected else "simulator"
    assert key in text.splitlines()[lineno - 1]
