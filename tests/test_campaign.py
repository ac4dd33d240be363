"""simstack campaign: plan on the forecast, fly in the truth, re-plan at every surfacing.

Real parts throughout: A*TVE, OPT DR lists, mission files written and parsed
back, the Glider Simulator, MCAP files read back, a real subprocess killed
mid-campaign. Kept fast with a 50 km campaign in the Table XI jet
(tests/data/campaign/jet_short.toml); the full scenario is in
benchmarks/campaign.py.
"""

from __future__ import annotations

import json
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from simstack.campaign.config import load_campaign
from simstack.campaign.loop import run_campaign
from simstack.cli import main

DATA = Path(__file__).parent / "data" / "campaign"
REPO = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def short(tmp_path_factory):
    out = tmp_path_factory.mktemp("camp") / "jet_short"
    rc = main(["campaign", str(DATA / "jet_short.toml"), "--out", str(out), "--json"])
    assert rc == 0
    return out


@pytest.fixture(scope="module")
def short_rows(short, capsys_module=None):
    st = {}
    for slug in ("straight-goto", "open-loop-opt", "replanned-opt"):
        st[slug] = json.loads((short / slug / "state.json").read_text())
    return st


def test_replanning_beats_the_open_loop_in_the_forecast_error(short, short_rows):
    """With the forecast wrong, re-planning at every surfacing arrives closer and sooner than the paper's
    open-loop OPT DR list; the straight goto is shown beside them (here it also arrives)."""
    rp, ol, sg = short_rows["replanned-opt"], short_rows["open-loop-opt"], short_rows["straight-goto"]
    assert rp["arrived"] and rp["arrival_error_m"] <= 2000.0
    assert not ol["arrived"] and ol["arrival_error_m"] > 3 * rp["arrival_error_m"]
    assert rp["t_s"] < ol["t_s"]
    assert rp["plans"] == len(rp["legs"]) >= 2 and len(ol["legs"]) == 1
    assert sg["plans"] == 0 and sg["legs"][0]["surfacings"] >= 2  # a pilot's goto: surfaces, resumes
    # each re-plan starts from the GPS fix the previous leg ended with
    for a, b in zip(rp["legs"], rp["legs"][1:]):
        assert b["start_fix_m"] == a["fix_m"]
        assert b["fix_to_goal_m"] < a["fix_to_goal_m"]


def test_every_leg_leaves_its_files_and_the_glider_flew_them(short, short_rows):
    from simstack.control.mission_file import load_mission

    for slug, st in short_rows.items():
        for leg in st["legs"]:
            d = short / slug / f"leg{leg['leg']:02d}"
            mi = short / leg["mission"]
            assert mi.is_file() and (d / "mission" / "mafiles" / "goto_l10.ma").is_file()
            assert (d / "flight.npz").is_file() and (d / "events.json").is_file()
            assert list((d / "dbd").glob("campaign-*.dbd"))  # the glider's own logs of the leg
            assert load_mission(mi).behaviors  # the glider's parser reads the pilot's files back
            ev = json.loads((d / "events.json").read_text())
            assert any(e["kind"] == "gps_fix" for e in ev)
            if slug != "straight-goto":
                assert (d / "plan.csv").is_file() and (d / "drlist.csv").is_file()
    # the glider's .dbd of a leg, read by the community's reader: its own depth record spans the leg
    import dbdreader

    leg1 = short / "replanned-opt" / "leg01" / "dbd"
    m = dbdreader.MultiDBD(pattern=str(leg1 / "*.dbd"), cacheDir=str(leg1 / "cache"))
    t, depth = m.get("m_depth")
    assert depth.max() > 90.0 and (t[-1] - t[0]) / 3600 == pytest.approx(
        short_rows["replanned-opt"]["legs"][0]["leg_time_s"] / 3600, abs=0.1)
    # a re-planned leg surfaced by its periodic surface behaviour (when_secs 8 h), not at the list's end
    leg1 = short_rows["replanned-opt"]["legs"][0]
    assert 8.0 <= leg1["leg_time_s"] / 3600 < 8.5
    text = (short / leg1["mission"]).read_text()
    assert "when_secs(s) 28800" in text and "start_when(enum) 9" in text
    # the open loop is the paper's mission: no periodic surfacing
    assert "when_secs" not in (short / short_rows["open-loop-opt"]["legs"][0]["mission"]).read_text()
    # the straight goto is the goal itself, with current correction on
    sg = (short / short_rows["straight-goto"]["legs"][0]["mission"]).read_text()
    assert "u_use_current_correction(nodim) 1" in sg


def test_report_figure_and_one_mcap(short, short_rows):
    from simstack.telemetry.mcaplog import read_log

    assert (short / "tracks.png").stat().st_size > 10_000
    md = (short / "report.md").read_text()
    assert "| replanned OPT | yes |" in md and "| open-loop OPT | no |" in md
    log = read_log(short / "campaign.mcap")
    assert log.complete
    topics = log.topics()
    for slug in short_rows:
        assert f"simstack/campaign/{slug}/fix/true" in topics and f"simstack/campaign/{slug}/fix/dr" in topics
    plans = [m for m in log.messages if m.topic == "simstack/campaign/replanned-opt/plan"]
    assert len(plans) == len(short_rows["replanned-opt"]["legs"])
    gj = json.loads(json.loads(plans[0].data)["geojson"])
    line = next(f for f in gj["features"] if f["geometry"]["type"] == "LineString")
    assert line["geometry"]["coordinates"][0] == pytest.approx([-70.0, 36.0])  # planned from the start
    assert [m.schema_name for m in plans] == ["foxglove.GeoJSON"] * len(plans)


def _ma_rows(text: str) -> list[str]:
    rows = text.split("<start:waypoints>")[1].split("<end:waypoints>")[0].strip().split("\n")
    return [r.strip() for r in rows]


def test_perfect_forecast_first_leg_is_simstack_paper(tmp_path):
    """forecast = truth: the campaign's first leg plans, lists and flies what `simstack paper` does
    (the paper chain run by its own command here), until the campaign's first surfacing."""
    from simstack.telemetry.mcaplog import read_log

    for f in ("table11_small.toml",):
        shutil.copy(DATA / f, tmp_path / f)
    (tmp_path / "perfect.toml").write_text(
        'format = "simstack-campaign-1"\nname = "perfect"\nscenario = "table11_small.toml"\n'
        '[campaign]\nmax_days = 0.25\nsurface_every_h = 6.0\npath = "smoothed"\n[forecast]\nkind = "error"\n'
        '[[strategy]]\nname = "replanned OPT"\nguidance = "dr-list"\n')
    out = tmp_path / "c"
    assert main(["campaign", str(tmp_path / "perfect.toml"), "--out", str(out)]) == 0
    pdir = tmp_path / "paper"
    assert main(["paper", "--scenario", str(DATA / "table11_small.toml"), "--path", "smoothed", "--out", str(pdir),
                 "--no-zenoh",
                 "--mcap", str(tmp_path / "paper.mcap"), "--fix-every", "0"]) == 0
    from simstack.guidance.lists import read_dr_list
    from simstack.path import PlannedPath

    leg = out / "replanned-opt" / "leg01"
    a, b = PlannedPath.read(pdir / "table11_small_smoothed.csv"), PlannedPath.read(leg / "plan.csv")
    np.testing.assert_array_equal(a.xy_m, b.xy_m)
    np.testing.assert_array_equal(a.t_s, b.t_s)
    assert len(a.xy_m) >= 3  # a path with legs to switch between
    da, db = read_dr_list(pdir / "table11_small_smoothed_opt_glider_drlist.csv"), read_dr_list(leg / "drlist.csv")
    np.testing.assert_array_equal(da.xy_dr, db.xy_dr)
    assert _ma_rows((pdir / "mission" / "mafiles" / "goto_l10.ma").read_text()) == \
        _ma_rows((leg / "mission" / "mafiles" / "goto_l10.ma").read_text())
    # the flight: the paper's true track (every cycle, from its MCAP) vs the leg's records, same instants
    fixes = {m.log_time_ns: json.loads(m.data) for m in read_log(tmp_path / "paper.mcap").messages
             if m.topic.endswith("/fix/true")}
    fl = np.load(leg / "flight.npz")
    from simstack.campaign.loop import EPOCH_S

    frame = load_campaign(tmp_path / "perfect.toml").scenario.origin
    n = 0
    for t, x, y in zip(fl["t_s"], fl["true_x_m"], fl["true_y_m"]):
        if t >= 6 * 3600.0:  # the campaign's surfacing starts here; the paper dives on
            break
        m = fixes.get(int(round((EPOCH_S + t) * 1e9)))
        if m is None:
            continue
        px, py = frame.to_xy(m["latitude"], m["longitude"])
        assert abs(px - x) < 1e-3 and abs(py - y) < 1e-3, (t, px - x, py - y)
        n += 1
    assert n > 500


def test_unreachable_goal_fails_before_flying(tmp_path, capsys):
    text = (DATA / "table11_small.toml").read_text().replace(
        "[planner]", '[[obstacles]]\nname = "island around the goal"\n'
        "polygon_km = [[30, -40], [50, -40], [50, -20], [30, -20]]\n\n[planner]")
    (tmp_path / "walled.toml").write_text(text.replace('goal_km = [40.0, -30.0]', 'goal_km = [40.0, -30.0]'))
    (tmp_path / "c.toml").write_text('format = "simstack-campaign-1"\nscenario = "walled.toml"\n'
                                     '[[strategy]]\nname = "replanned OPT"\n')
    rc = main(["campaign", str(tmp_path / "c.toml"), "--out", str(tmp_path / "out")])
    err = capsys.readouterr().err
    assert rc == 1 and "unreachable goal" in err and "c.toml" in err
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize("forecast, expect", [
    ('kind = "issued"\n[[forecast.issue]]\nissued_d = 2.5\nmodel = "paper_3d_jet"\n',
     "no forecast issued before field day 2.378"),
    ('kind = "issued"\n[[forecast.issue]]\nissued_d = 2.0\nvalid_d = [2.0, 2.6]\nmodel = "paper_3d_jet"\n',
     "covers field days 2.000 to 2.600, but the plan at departure needs days 2.378 to"),
])
def test_forecast_not_covering_the_time_is_a_clear_error_before_flying(tmp_path, capsys, forecast, expect):
    shutil.copy(DATA / "table11_small.toml", tmp_path / "s.toml")
    (tmp_path / "c.toml").write_text('format = "simstack-campaign-1"\nscenario = "s.toml"\n[forecast]\n' + forecast
                                     + '[[strategy]]\nname = "replanned OPT"\n')
    rc = main(["campaign", str(tmp_path / "c.toml"), "--out", str(tmp_path / "out")])
    err = capsys.readouterr().err
    assert rc == 2 and expect in err and "\n" not in err.strip() and "Traceback" not in err
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize("line, expect", [
    ("surface_every_h = -1", "c.toml:4: [campaign] surface_every_h: must be positive"),
    ('vehicle = "seaglider"', "c.toml:4: [campaign] vehicle: must be one of paper_glider, comet"),
    ("goal_km = [500, 0]", "c.toml:4: [campaign] goal_km: (500, 0) km lies outside the scenario's area"),
    ("max_dayz = 3", "c.toml:4: [campaign] max_dayz: unknown key"),
])
def test_bad_campaign_file_names_file_line_and_key(tmp_path, capsys, line, expect):
    shutil.copy(DATA / "table11_small.toml", tmp_path / "s.toml")
    (tmp_path / "c.toml").write_text(f'format = "simstack-campaign-1"\nscenario = "s.toml"\n[campaign]\n{line}\n'
                                     '[[strategy]]\nname = "x"\n')
    assert main(["campaign", str(tmp_path / "c.toml"), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert expect in err and "Traceback" not in err


def test_scenario_outside_the_campaign_folder_is_refused(tmp_path, capsys):
    (tmp_path / "c.toml").write_text('format = "simstack-campaign-1"\nscenario = "../x.toml"\n'
                                     '[[strategy]]\nname = "x"\n')
    assert main(["campaign", str(tmp_path / "c.toml")]) == 2
    assert "c.toml:2: scenario: must be a file next to the campaign file" in capsys.readouterr().err


def test_killed_campaign_resumes_from_its_last_surfacing(tmp_path, short_rows):
    """SIGKILL a real `simstack campaign` after its first completed surfacing; --resume finishes it, and the
    result is the uninterrupted run's (the module fixture flew the same strategy in the same campaign)."""
    shutil.copy(DATA / "table11_small.toml", tmp_path / "table11_small.toml")
    text = (DATA / "jet_short.toml").read_text()
    head, _, _ = text.partition("[[strategy]]")
    (tmp_path / "one.toml").write_text(head.replace('name = "jet_short"', 'name = "one"')
                                       + '[[strategy]]\nname = "replanned OPT"\nguidance = "dr-list"\n')
    out = tmp_path / "out"
    env = dict(os.environ, PYTHONPATH=str(REPO))
    proc = subprocess.Popen([sys.executable, "-m", "simstack", "campaign", str(tmp_path / "one.toml"), "--out",
                             str(out)], env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, cwd=tmp_path)
    state = out / "replanned-opt" / "state.json"
    deadline = time.monotonic() + 240
    try:
        while time.monotonic() < deadline:
            if state.exists() and len(json.loads(state.read_text())["legs"]) >= 1:
                break
            assert proc.poll() is None, proc.stderr.read().decode()
            time.sleep(0.05)
        else:
            pytest.fail("no completed leg within 240 s")
        proc.send_signal(signal.SIGKILL)
    finally:
        proc.wait()
    st = json.loads(state.read_text())
    assert not st["done"] and len(st["legs"]) < len(short_rows["replanned-opt"]["legs"])
    r = subprocess.run([sys.executable, "-m", "simstack", "campaign", "--resume", str(out), "--json"], env=env,
                       capture_output=True, text=True, cwd=tmp_path, timeout=300)
    assert r.returncode == 0, r.stderr
    row = json.loads(r.stdout)["strategies"][0]
    ref = short_rows["replanned-opt"]
    assert row["arrived"] == ref["arrived"]
    assert row["arrival_error_m"] == ref["arrival_error_m"] and row["travel_time_d"] * 86400 == pytest.approx(ref["t_s"], abs=1e-6)
    done = json.loads(state.read_text())
    assert [leg["fix_m"] for leg in done["legs"]] == [leg["fix_m"] for leg in ref["legs"]]
    assert sorted(p.name for p in (out / "replanned-opt").iterdir() if p.is_dir()) == \
        [f"leg{i:02d}" for i in range(1, len(ref["legs"]) + 1)]


def test_eddy_noise_is_divergence_free_with_the_asked_rms():
    from simstack.campaign.forecast import EddyNoise

    f = EddyNoise(0.05, 40_000.0, seed=3)
    rng = np.random.default_rng(0)
    x, y = rng.uniform(-3e5, 3e5, 20_000), rng.uniform(-3e5, 3e5, 20_000)
    u, v = f.velocity(x, y, 0.0, 0.0)
    assert np.sqrt(np.mean(u ** 2 + v ** 2)) == pytest.approx(0.05, rel=0.1)
    h = 1.0  # central differences: du/dx + dv/dy of a curl vanishes (to the O(h^2) of the difference)
    div = ((f.velocity(x + h, y, 0, 0)[0] - f.velocity(x - h, y, 0, 0)[0])
           + (f.velocity(x, y + h, 0, 0)[1] - f.velocity(x, y - h, 0, 0)[1])) / (2 * h)
    dudx = (f.velocity(x + h, y, 0, 0)[0] - f.velocity(x - h, y, 0, 0)[0]) / (2 * h)
    assert np.max(np.abs(div)) < 1e-6 * np.max(np.abs(dudx))
    assert np.all(np.hypot(u, v) <= f.max_speed())
    assert np.array_equal(EddyNoise(0.05, 40_000.0, seed=3).velocity(x[:5], y[:5], 0, 0)[0], u[:5])  # seeded


def test_forecast_error_is_the_truth_shifted_scaled_and_offset():
    from simstack.campaign.forecast import ForecastErrorField, IssuedForecasts, Issue, TruthWithError
    from simstack.ocean.jet import paper_3d_jet

    truth = paper_3d_jet()
    fe = ForecastErrorField(paper_3d_jet(), time_shift_s=43_200.0, offset_m=(1000.0, 8000.0), speed_factor=0.85)
    x, y, z, t = np.array([0.0, 5e4]), np.array([0.0, -3e4]), np.array([50.0, 5.0]), np.array([2.4e5, 3e5])
    ut, vt = truth.velocity(x - 1000.0, y - 8000.0, z, t + 43_200.0)
    uf, vf = fe.velocity(x, y, z, t)
    np.testing.assert_allclose(uf, 0.85 * ut, rtol=1e-15)
    np.testing.assert_allclose(vf, 0.85 * vt, rtol=1e-15)
    assert TruthWithError(paper_3d_jet).at(0.0).label == "truth"  # a perfect forecast is the truth itself
    src = IssuedForecasts([Issue(2 * 86400.0, paper_3d_jet, "d2"), Issue(1 * 86400.0, paper_3d_jet, "d1")])
    assert src.at(1.5 * 86400).label == "d1" and src.at(2.0 * 86400).label == "d2"
    assert src.at(2.0 * 86400) is src.at(3.0 * 86400)  # built once, kept


def test_mab_truth_is_the_hf_radar_hours_and_the_forecast_the_latest_map(tmp_path, capsys):
    """missions/campaign_mab.toml: the truth is the 24 MARACOOS HF-radar hours, the pilot's forecast the
    newest hourly map issued before now, held steady (persistence)."""
    from simstack.campaign.loop import make_source, truth_factory
    from simstack.ocean.gridded import open_currents

    cfg = load_campaign(REPO / "missions" / "campaign_mab.toml")
    truth = truth_factory(cfg)()
    assert truth.time_span_s == (-3600.0, 22 * 3600.0)  # departure 01:00 UTC is field time 0
    src = make_source(cfg)
    fc = src.at(3.5 * 3600.0)
    assert fc.label == "RU_MARA_20190101T040000Z.nc" and fc.issued_s == 3 * 3600.0
    hour = open_currents(REPO / "tests/data/currents/hfradar_maracoos_6km_oi_20190101_hourly"
                         / "RU_MARA_20190101T040000Z.nc", frame=cfg.scenario.origin)
    x, y = np.array([8e3, 20e3]), np.array([-40e3, -35e3])
    # the forecast is that hour's map at any time; the truth moves on
    np.testing.assert_array_equal(fc.field.velocity(x, y, 10.0, 9 * 3600.0)[0], hour.velocity(x, y, 0.0, 0.0)[0])
    np.testing.assert_array_equal(truth.velocity(x, y, 10.0, 3 * 3600.0)[0], hour.velocity(x, y, 0.0, 0.0)[0])
    assert not np.array_equal(truth.velocity(x, y, 10.0, 9 * 3600.0)[0], hour.velocity(x, y, 0.0, 0.0)[0])
    # a campaign longer than the radar hours: a clear error before anything flies
    text = (REPO / "missions" / "campaign_mab.toml").read_text().replace("max_days = 0.9", "max_days = 1.5")
    for f in ("campaign_mab_scenario.toml",):
        shutil.copy(REPO / "missions" / f, tmp_path / f)
    (tmp_path / "c.toml").write_text(text.replace("../tests/", str(REPO / "tests") + "/"))
    assert main(["campaign", str(tmp_path / "c.toml"), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert "the truth covers field days -0.042 to 0.917, but the campaign needs days 0.000 to 1.500" in err
    assert not (tmp_path / "o").exists()


def test_heading_list_strategy_flies_timed_headings(tmp_path):
    """guidance = "heading-list": the leg's mission is simstack's heading_list behaviour (timed compass
    headings from the same OPT run), surfacing by its periodic surface behaviour like a DR list."""
    shutil.copy(DATA / "table11_small.toml", tmp_path / "s.toml")
    (tmp_path / "h.toml").write_text(
        'format = "simstack-campaign-1"\nname = "hl"\nscenario = "s.toml"\n[campaign]\nmax_days = 0.09\n'
        'surface_every_h = 1.0\npath = "smoothed"\n[[strategy]]\nname = "replanned headings"\n'
        'guidance = "heading-list"\n')
    out = tmp_path / "o"
    assert main(["campaign", str(tmp_path / "h.toml"), "--out", str(out)]) == 0
    st = json.loads((out / "replanned-headings" / "state.json").read_text())
    assert len(st["legs"]) >= 2 and st["plans"] == len(st["legs"]) and "out of time" in st["end_reason"]
    leg = out / "replanned-headings" / "leg01"
    assert (leg / "mission" / "mafiles" / "headin10.ma").is_file()
    mi = (out / st["legs"][0]["mission"]).read_text()
    assert "behavior: heading_list" in mi and "when_secs(s) 3600" in mi
    assert (leg / "heading_list.csv").is_file()
    assert st["legs"][1]["start_fix_m"] == st["legs"][0]["fix_m"]
    # the glider went toward the goal: the fixes close in on it
    assert st["legs"][1]["fix_to_goal_m"] < st["legs"][0]["fix_to_goal_m"] < 50_000.0


def test_forecast_files_that_end_too_soon_fail_before_flying(tmp_path, capsys):
    """An issued forecast from files (here the radar's first five hours, issued at 00:00 UTC) that ends
    before the plan at departure does: a clear error naming the forecast, nothing flown."""
    shutil.copy(REPO / "missions" / "campaign_mab_scenario.toml", tmp_path / "campaign_mab_scenario.toml")
    radar = REPO / "tests/data/currents/hfradar_maracoos_6km_oi_20190101_hourly"
    text = (REPO / "missions" / "campaign_mab.toml").read_text().replace("../tests/", str(REPO / "tests") + "/")
    head, _, rest = text.partition("[forecast]")
    files = ",".join(str(radar / f"RU_MARA_20190101T0{h}0000Z.nc") for h in range(5))
    forecast = (f'[forecast]\nkind = "issued"\n[[forecast.issue]]\nissued_d = -0.0417\nlabel = "radar 00-04 UTC"\n'
                f'files = "{files}"\n\n[[strategy]]' + rest.partition("[[strategy]]")[2])
    (tmp_path / "c.toml").write_text(head + forecast)
    assert main(["campaign", str(tmp_path / "c.toml"), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert "forecast radar 00-04 UTC does not cover the plan at departure" in err and "Traceback" not in err
    assert "2019-01-01T04:00:00" in err  # the reader says where its time span ends
    assert not (tmp_path / "o").exists()
