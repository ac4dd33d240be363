"""``simstack dr-list`` and ``simstack simple-sim`` end to end, in-process, on real files."""

import json

import numpy as np
import pytest

from simstack.cli import main
from simstack.guidance import create_dr_list, read_dr_list
from simstack.ocean import MeanderingJet, UniformCurrent
from simstack.tactics import PAPER_DIMENSIONLESS, Tactics

from simstack.guidance.examples import JET_PATH_XY, timed_path


@pytest.fixture()
def jet_path_file(tmp_path):
    path = timed_path(MeanderingJet(), JET_PATH_XY[:7], 0.0, PAPER_DIMENSIONLESS)
    p = tmp_path / "plan.csv"
    path.write(p)
    return p, path


def test_dr_list_then_simple_sim(tmp_path, jet_path_file, capsys):
    p, path = jet_path_file
    dr_csv, hl_csv, track = tmp_path / "dr.csv", tmp_path / "hl.csv", tmp_path / "track.csv"
    rc = main(["dr-list", str(p), "--field", "meandering_jet", "--method", "OPT", "--bracket", "fibonacci",
               "-o", str(dr_csv), "--heading-list", str(hl_csv), "--json"])
    assert rc == 0
    summary = json.loads(capsys.readouterr().out)
    api = create_dr_list(MeanderingJet(), path, PAPER_DIMENSIONLESS, "OPT", bracket="fibonacci")
    assert summary["position_error"] == pytest.approx(api.position_error, rel=1e-12)
    assert summary["time_delay_s"] == pytest.approx(api.time_delay_s, rel=1e-12)
    assert [leg["error_function_calls"] for leg in summary["legs"]] == [h.nfev for h in api.heading_results]
    assert np.array_equal(read_dr_list(dr_csv).xy_dr, api.xy_dr)
    # the list remembers its field: simple-sim needs no --field
    for lst in (dr_csv, hl_csv):
        rc = main(["simple-sim", str(lst), "--path", str(p), "--track", str(track), "--json"])
        assert rc == 0
        s = json.loads(capsys.readouterr().out)
        assert s["position_error"] == pytest.approx(api.position_error, rel=1e-6, abs=1e-9)
        assert s["time_delay_s"] == pytest.approx(api.time_delay_s, abs=1e-9)
        lines = [ln for ln in track.read_text().splitlines() if not ln.startswith("#")]
        assert lines[0] == "t_s,x_m,y_m,z_m"
        rows = np.array([[float(c) for c in ln.split(",")] for ln in lines[1:]])
        assert rows.shape[1] == 4 and rows[0, 0] == 0.0
        assert np.allclose(rows[-1, 1:3], api.sim_end_xy[-1], atol=1e-5)
    # and the human-readable summary
    assert main(["dr-list", str(p), "--field", "meandering_jet", "--method", "CALC", "-o", str(dr_csv)]) == 0
    out = capsys.readouterr().out
    assert "position error at the goal" in out and "time delay" in out


def test_ma_output_and_paper_defaults(tmp_path, capsys):
    f = UniformCurrent(0.1, -0.05)
    tac = Tactics(0.382, 0.342, 2.52, 102.48)
    path = timed_path(f, np.array([[0.0, 0.0], [8e3, -6e3], [16e3, -8e3]]), 0.0, tac)
    p = tmp_path / "plan.csv"
    path.write(p)
    ma = tmp_path / "goto_l20.ma"
    rc = main(["dr-list", str(p), "--field", "uniform:0.1,-0.05", "--v-sim", "0.382", "--v-dr", "0.342",
               "--climb-to", "2.52", "--dive-to", "102.48", "--ma", str(ma), "--origin", "36.0,-70.0"])
    assert rc == 0
    text = ma.read_text()
    assert text.startswith("behavior_name=goto_list") and "num_legs_to_run(nodim) 2" in text
    assert "<start:waypoints>" in text and text.rstrip().endswith("<end:waypoints>")


@pytest.mark.parametrize(
    "argv,match",
    [
        (["dr-list", "{nofile}"], "cannot read path file"),
        (["dr-list", "{one}"], "at least 2 waypoints"),
        (["dr-list", "{repeat}"], "same point"),
        (["dr-list", "{ok}", "--field", "uniform:0,0", "--v-sim", "0"], "--v-sim: expected a vehicle speed"),
        (["dr-list", "{ok}", "--field", "uniform:0,0", "--v-sim", "-0.3"], "--v-sim: expected a vehicle speed"),
        (["dr-list", "{ok}", "--field", "uniform:0,0", "--v-sim", "0.4", "--climb-to", "50", "--dive-to", "10"],
         "deeper"),
        (["dr-list", "{ok}", "--field", "uniform:nan,0", "--v-sim", "0.4"], "finite"),
        (["dr-list", "{ok}", "--field", "gulfstream"], "unknown --field"),
        (["dr-list", "{ok}", "--ma", "x.ma"], "--origin"),
        (["dr-list", "{ok}", "--origin", "95,0"], "origin"),
        (["simple-sim", "{ok}"], "is a planned path, not a list"),
        (["simple-sim", "{one}x"], "cannot read list file"),
    ],
)
def test_bad_input_is_one_line_exit_2(tmp_path, capsys, argv, match):
    files = {"nofile": tmp_path / "missing.csv", "one": tmp_path / "one.csv",
             "repeat": tmp_path / "repeat.csv", "ok": tmp_path / "ok.csv"}
    files["one"].write_text("x_m,y_m,t_s\n0,0,0\n")
    files["repeat"].write_text("x_m,y_m,t_s\n0,0,0\n0,0,10\n")
    files["ok"].write_text("x_m,y_m,t_s\n0,0,0\n1000,0,3000\n")
    argv = [a.format(**{k: str(v) for k, v in files.items()}) for a in argv]
    rc = main(argv)
    err = capsys.readouterr().err
    assert rc == 2
    assert match in err and len(err.strip().splitlines()) == 1 and "Traceback" not in err


def test_current_stronger_than_vehicle_exit_1(tmp_path, capsys):
    p = tmp_path / "ok.csv"
    p.write_text("x_m,y_m,t_s\n0,0,0\n1000,0,3000\n")
    rc = main(["dr-list", str(p), "--field", "uniform:0,0.6", "--v-sim", "0.5", "-o", str(tmp_path / "o.csv")])
    err = capsys.readouterr().err
    assert rc == 1 and "cannot hold the path" in err and "Traceback" not in err


def test_help_is_there(capsys):
    for cmd in ("dr-list", "simple-sim"):
        with pytest.raises(SystemExit) as e:
            main([cmd, "--help"])
        assert e.value.code == 0
        out = capsys.readouterr().out
        assert "DR" in out and "--field" in out


def test_scenario_gives_field_and_tactics(tmp_path, capsys):
    from pathlib import Path

    scen = Path(__file__).resolve().parents[1] / "missions" / "table9_sp5.toml"
    path = timed_path(MeanderingJet(), JET_PATH_XY[:4], 0.0, PAPER_DIMENSIONLESS)
    p = tmp_path / "plan.csv"
    path.write(p)
    out = tmp_path / "dr.csv"
    assert main(["dr-list", str(p), "--scenario", str(scen), "--method", "SIM", "-o", str(out), "--json"]) == 0
    s = json.loads(capsys.readouterr().out)
    api = create_dr_list(MeanderingJet(), path, PAPER_DIMENSIONLESS, "SIM")
    assert s["position_error"] == pytest.approx(api.position_error, rel=1e-12)
    # the list names the field, so simple-sim needs neither --scenario nor --field
    assert main(["simple-sim", str(out), "--path", str(p), "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["position_error"] == pytest.approx(api.position_error, rel=1e-9)


def test_planned_path_end_to_end(tmp_path, capsys):
    """simstack plan -> dr-list (CALC, SIM, OPT) -> simple-sim on a real A*TVE plan (Table IX's SP5
    scenario): OPT lands closest, CALC farthest, as in the paper's Table IX."""
    from pathlib import Path

    scen = Path(__file__).resolve().parents[1] / "missions" / "table9_sp5.toml"
    assert main(["plan", str(scen), "--out", str(tmp_path)]) == 0
    capsys.readouterr()
    (plan,) = tmp_path.glob("*unsmoothed*.csv")
    err = {}
    for m in ("CALC", "SIM", "OPT"):
        out = tmp_path / f"dr_{m}.csv"
        assert main(["dr-list", str(plan), "--scenario", str(scen), "--method", m, "-o", str(out), "--json"]) == 0
        built = json.loads(capsys.readouterr().out)
        assert main(["simple-sim", str(out), "--path", str(plan), "--json"]) == 0
        flown = json.loads(capsys.readouterr().out)
        assert flown["position_error"] == pytest.approx(built["position_error"], rel=1e-9, abs=1e-12)
        assert flown["time_delay_s"] == pytest.approx(built["time_delay_s"], abs=1e-9)
        err[m] = flown["position_error"]
    assert err["OPT"] <= err["SIM"] < err["CALC"], err
