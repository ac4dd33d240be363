"""Issue 16, bad numbers: one-line errors (exit 2) instead of tracebacks, and no result that is wrong but not NaN.

Every case is a finding of the issue-16 fuzz and attack run; each raised a
traceback (exit 1) or "succeeded" on main. The limits live in
``simstack.limits`` and the service checks the same ones (tests/test_trust_serve.py).
"""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest

from simstack.cli import main

REPO = Path(__file__).resolve().parents[1]
NSB3 = REPO / "missions" / "comet" / "missions" / "nsb3.mi"
TABLE11 = REPO / "missions" / "table11.toml"
RUN = ["run", str(NSB3), "--no-zenoh", "--no-mcap", "--max-hours", "0.05"]


def _one_line_error(capsys, argv, match, code=2):
    rc = main(argv)  # in-process: a traceback would fail the test itself
    err = capsys.readouterr().err.strip()
    assert rc == code, err
    assert len(err.splitlines()) == 1 and "Traceback" not in err, err
    assert match in err, err
    return err


@pytest.mark.parametrize("extra,match", [
    (["--cycle", "1e308"], "--cycle: expected u_cycle_time"),
    (["--cycle", "1e-9"], "--cycle: expected u_cycle_time"),
    (["--cycle-overrun-ms", "1e308"], "--cycle-overrun-ms: expected"),
    (["--set", "u_cycle_time=1e9"], "--set u_cycle_time=1e9: expected u_cycle_time"),
    (["--field", "uniform:1e308,0"], "--field uniform:1e308,0: U: expected a current component"),
    (["--speed", "1e-300"], "--speed: expected a speed factor"),
    (["--speed", "1e-4"], "--speed: expected a speed factor"),
    (["--command-latency", "1e308"], "--command-latency: expected"),
    (["--water-depth", "1e308"], "--water-depth: expected"),
    (["--max-hours", "1e308"], "--max-hours: expected"),
])
def test_run_options_beyond_their_limits_are_one_line_errors(capsys, extra, match):
    _one_line_error(capsys, RUN + extra, match)


def _tree(tmp_path: Path) -> Path:
    tree = tmp_path / "comet"
    shutil.copytree(REPO / "missions" / "comet", tree)
    return tree


def test_a_waypoint_at_latitude_90_is_refused_at_its_line(tmp_path, capsys):
    tree = _tree(tmp_path)
    ma = tree / "mafiles" / "goto_l10.ma"
    lines = ma.read_text().split("\n")
    i = next(k for k, ln in enumerate(lines) if ln.strip().startswith("713.000"))
    lines[i] = "713.000 9000.000"
    ma.write_text("\n".join(lines))
    run = ["run", str(tree / "missions" / "nsb3.mi"), "--no-zenoh", "--no-mcap", "--max-hours", "0.05"]
    _one_line_error(capsys, run, f"goto_l10.ma:{i + 1}: waypoint latitude")


def test_a_u_cycle_time_sensor_line_beyond_the_limit_is_refused_at_its_line(tmp_path, capsys):
    tree = _tree(tmp_path)
    mi = tree / "missions" / "nsb3.mi"
    text = mi.read_text()
    mi.write_text("sensor: u_cycle_time(sec) 1e9\n" + text)
    _one_line_error(capsys, ["run", str(mi), "--no-zenoh", "--no-mcap"], "nsb3.mi:1: sensor u_cycle_time: expected")


@pytest.mark.parametrize("text", ["", "# nothing but a comment\n", "\n\n   \n"])
def test_an_empty_or_truncated_mi_is_refused_not_flown(tmp_path, capsys, text):
    """(A mission of sensor: lines only is legal -- it sets them and completes at once, as ctdon.mi does on a
    glider, saying so in its end reason: tests/test_real_missions.py.)"""
    tree = _tree(tmp_path)
    mi = tree / "missions" / "nsb3.mi"
    mi.write_text(text)
    _one_line_error(capsys, ["run", str(mi), "--no-zenoh", "--no-mcap", "--max-hours", "0.05"],
                    "expected at least one 'behavior: NAME' or 'sensor:' line")


def test_dr_list_of_a_non_utf8_path_file(tmp_path, capsys):
    p = tmp_path / "path.csv"
    p.write_bytes(b"x_m,y_m,t_s\n0,0,0\n\xe91000,0,3000\n")
    _one_line_error(capsys, ["dr-list", str(p), "--scenario", str(TABLE11), "-o", str(tmp_path / "dr.csv")],
                    "path.csv:3: not UTF-8 text")


def test_listen_jsonl_into_a_folder_that_cannot_be_written(tmp_path, capsys):
    (tmp_path / "afile").write_text("x")
    _one_line_error(capsys, ["listen", "--jsonl", str(tmp_path / "afile" / "x.jsonl"), "--timeout", "0.1"],
                    "--jsonl")


def test_plan_refuses_a_50_m_grid_before_allocating(tmp_path, capsys):
    sc = tmp_path / "g50.toml"
    sc.write_text(TABLE11.read_text().replace("grid_km = 5.0", "grid_m = 50.0"))
    line = next(i for i, ln in enumerate(sc.read_text().split("\n"), 1) if ln.startswith("grid_m"))
    _one_line_error(capsys, ["plan", str(sc), "--no-write"], f"g50.toml:{line}: [area] grid_m: expected grid vertices")


SCEN = """format = "simstack-scenario-1"
name = "equal"
units = "m"
[area]
x_km = [-20.0, 20.0]
y_km = [-20.0, 20.0]
grid_km = 5.0
sectors = 3
[current]
model = "uniform"
u_mps = 0.382
v_mps = 0.0
[tactics]
v_sim_mps = 0.382
v_dr_mps = 0.342
climb_to_m = 2.52
dive_to_m = 102.48
[mission]
start_time_d = 0
start_km = [0.0, 0.0]
goal_km = [-5.0, 15.0]
"""


def test_a_current_exactly_as_strong_as_the_vehicle_is_no_path(tmp_path, capsys):
    """Closed form: the vehicle heads into an east current of its own speed; every track with a west
    component has v_path_ef = e.c + sqrt((e.c)^2) = 0, so the goal (west of north) cannot be reached.
    On main this planned a 9.3e15-day path (rounding left ~1e-17 m/s)."""
    sc = tmp_path / "equal.toml"
    sc.write_text(SCEN)
    _one_line_error(capsys, ["plan", str(sc), "--no-write"], "no path", code=1)


def test_simple_sim_refuses_an_absurd_vehicle_speed(tmp_path, capsys):
    dr = tmp_path / "dr.csv"
    dr.write_text("# simstack dr list v1\n# start_time_s: 0\n# v_dr_mps: 0.342\n# field: uniform:0,0\n"
                  "x_m,y_m,t_s,heading_deg,climb_to_m,dive_to_m\n0,0,0,,,\n1000,0,2924,90,5,100\n")
    _one_line_error(capsys, ["simple-sim", str(dr), "--v-sim", "1e6"], "--v-sim: expected a vehicle speed")


@pytest.mark.parametrize("heading", ["720", "1e9", "-90", "360"])
def test_list_headings_outside_the_compass_are_refused_at_their_line(tmp_path, capsys, heading):
    hl = tmp_path / "hl.csv"
    hl.write_text("# simstack heading list v1\n# start_time_s: 0\n# end_t_s: 3600\n# start_x_m: 0\n# start_y_m: 0\n"
                  f"t_s,heading_deg\n0,{heading}\n")
    _one_line_error(capsys, ["run", str(hl), "--no-zenoh", "--no-mcap"], "hl.csv:7: heading_deg: expected")
    dr = tmp_path / "dr.csv"
    dr.write_text("# simstack dr list v1\n# start_time_s: 0\n# v_dr_mps: 0.342\n"
                  f"x_m,y_m,t_s,heading_deg,climb_to_m,dive_to_m\n0,0,0,,,\n1000,0,2924,{heading},5,100\n")
    _one_line_error(capsys, ["run", str(dr), "--no-zenoh", "--no-mcap"], "dr.csv:6: heading_deg: expected")


# ---- found by tests/test_fuzz_inputs.py (each failed there before its fix)

def test_fuzz_toml_cut_inside_a_table_header_names_the_last_line(tmp_path, capsys):
    sc = tmp_path / "cut.toml"
    sc.write_text(SCEN + "[planner")
    _one_line_error(capsys, ["plan", str(sc), "--no-write"], f"cut.toml:{len(SCEN.splitlines()) + 1}: not valid TOML")


DR_META = ("# simstack dr list v1\n# start_time_s: 0\n# v_dr_mps: {v}\n# field: {f}\n"
           "x_m,y_m,t_s,heading_deg,climb_to_m,dive_to_m\n0,0,0,,,\n{x},0,2924,90,5,100\n")


@pytest.mark.parametrize("v,f,x,match", [
    ("0.342", "uniform:0.1,1e6", "1000", "dr.csv:4: '# field: uniform:0.1,1e6'"),   # was '--field ...'
    ("1e-300", "uniform:0,0", "1000", "dr.csv:3: v_dr_mps: expected a vehicle speed"),  # was an inf leg
    ("0.342", "uniform:0,0", "1e308", "dr.csv:7: x_m: expected a local position"),     # was an overflow
])
def test_fuzz_dr_list_numbers_are_refused_at_their_line(tmp_path, capsys, v, f, x, match):
    dr = tmp_path / "dr.csv"
    dr.write_text(DR_META.format(v=v, f=f, x=x))
    _one_line_error(capsys, ["simple-sim", str(dr), "--v-sim", "0.382"] if "field" not in match else
                    ["simple-sim", str(dr)], match)
