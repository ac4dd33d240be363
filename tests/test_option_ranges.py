"""Issue 23, ranges: every numeric option declares its range, ``--set`` values meet the sensor's, and a
start that is off the globe is reported against the file and line that set it.

On main ``--water-depth 0.001`` and ``--set u_angle_of_attack=1e308`` flew, ``s_ini_lat 90`` in a .mi was
reported against the goto_list's .ma, and most numeric options were a bare ``type=float``.
"""

from __future__ import annotations

import argparse
import json
import math
import shutil
from pathlib import Path

import pytest

from simstack.cli import build_parser, main
from simstack.control.autoexec import read_autoexec
from simstack.control.mission_file import load_mission
from simstack.control.sensor_ranges import SENSOR_LIMITS, sensor_limit, setting_refusal
from simstack.control.sensors import SENSORS
from simstack.control.vocabulary import INERT_SETTINGS, SIMULATOR_SETTINGS, sensor_vocabulary
from simstack.limits import Bounded
from simstack.telemetry import serve

REPO = Path(__file__).resolve().parents[1]
COMET = REPO / "missions" / "comet"
NSB3 = COMET / "missions" / "nsb3.mi"
MAFILES = {p.name: p.read_text() for p in (COMET / "mafiles").glob("*.ma")}
QUIET = ["--no-zenoh", "--no-mcap"]


def _options() -> list[tuple[str, argparse.Action]]:
    """(subcommand, action) of every option of every subcommand of the real ``simstack`` parser."""
    out = []
    for top in build_parser(None)._actions:
        if isinstance(top, argparse._SubParsersAction):
            for name, sub in top.choices.items():
                out += [(name, a) for a in sub._actions if a.option_strings]
    return out


def _numeric(a: argparse.Action) -> bool:
    return a.type in (int, float) or isinstance(a.type, Bounded) or (
        isinstance(a.default, (int, float)) and not isinstance(a.default, bool))


NUMERIC = [(cmd, a) for cmd, a in _options() if _numeric(a)]


def test_the_walk_sees_the_options_it_must():
    names = {(cmd, a.option_strings[-1]) for cmd, a in NUMERIC}
    for want in [("run", "--water-depth"), ("paper", "--water-depth"), ("plan", "--grid-km"), ("run", "--speed"),
                 ("replay", "--rate"), ("serve", "--workers"), ("ensemble", "--members"), ("tactical", "--pitch-deg")]:
        assert want in names
    assert len(NUMERIC) >= 60


@pytest.mark.parametrize("cmd,action", NUMERIC, ids=[f"{c} {a.option_strings[-1]}" for c, a in NUMERIC])
def test_every_numeric_option_declares_its_range(cmd, action):
    if action.choices is not None:  # a closed set of numbers is a declared range too
        assert all(isinstance(c, (int, float)) for c in action.choices)
        return
    assert isinstance(action.type, Bounded), f"{cmd} {action.option_strings[-1]}: type={action.type!r}, not limits.arg"
    lim = action.type.limit
    assert math.isfinite(lim.lo) and math.isfinite(lim.hi) and lim.lo < lim.hi
    words = dict(action.type.words)
    d = action.default
    if isinstance(d, str):
        d = action.type(d)
    if d is not None and d not in words.values():
        assert lim.ok(d), f"the default {d!r} is outside {lim.describe()}"
    for edge in ([lim.hi] if lim.lo_open else [lim.lo, lim.hi]):  # the ends themselves are accepted
        assert action.type(str(int(edge) if action.type.integer else edge)) == edge


def _bad_values(b: Bounded) -> list[str]:
    lim = b.limit
    above = lim.hi + max(1.0, abs(lim.hi))
    below = lim.lo if lim.lo_open else lim.lo - max(1.0, abs(lim.lo))
    vals = [above, below] + ([] if b.integer else [1e308])
    return [str(int(v)) if b.integer else repr(float(v)) for v in vals] + ["nan"]


CHECKED = [(c, a) for c, a in NUMERIC if isinstance(a.type, Bounded)]


@pytest.mark.parametrize("cmd,action", CHECKED, ids=[f"{c} {a.option_strings[-1]}" for c, a in CHECKED])
def test_out_of_range_values_are_refused_with_exit_2_naming_option_value_and_range(capsys, cmd, action):
    flag = action.option_strings[-1]
    for bad in _bad_values(action.type):
        assert main([cmd, flag, bad]) == 2, (cmd, flag, bad)
        err = capsys.readouterr().err.strip()
        assert len(err.splitlines()) == 1 and "Traceback" not in err, err
        assert flag in err and action.type.limit.describe() in err, err
        shown = "nan" if bad == "nan" else repr(int(bad) if action.type.integer else float(bad))
        assert f"got {shown}" in err.replace("'", ""), err


@pytest.mark.parametrize("argv", [
    ["run", str(NSB3), "--water-depth", "0.001", *QUIET, "--max-hours", "0.01"],
    ["paper", "--water-depth", "0.001"],
])
def test_a_millimetre_of_water_is_refused(capsys, argv):
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert "--water-depth: expected a water depth >= 1 and <= 11000 m" in err and "got 0.001" in err, err


def test_a_southern_start_is_still_read_as_a_value_with_equals(tmp_path):
    """(``--start -38.5,30.0`` without '=' is argparse's negative-number question: another issue.)"""
    a = build_parser("plan").parse_args(["plan", "--start=-38.5,30.0", "--goal=-38.0,30.5"])
    assert a.start == "-38.5,30.0" and a.goal == "-38.0,30.5"


# ---------------------------------------------------------------------------- --set and sensor: lines

@pytest.mark.parametrize("argv", [
    ["run", str(NSB3), *QUIET, "--max-hours", "0.01", "--set", "u_angle_of_attack=1e308"],
    ["tactical", "--hours", "0.5", "--set", "u_angle_of_attack=1e308"],
])
def test_a_set_value_beyond_the_sensors_range_is_refused_naming_sensor_value_unit_range(capsys, argv):
    assert main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "Traceback" not in err, err
    assert ("--set u_angle_of_attack=1e308: expected u_angle_of_attack >= -0.5 and <= 0.5 rad" in err
            and "got 1e+308" in err), err


@pytest.mark.parametrize("setting,words", [
    ("c_science_on=5", "expected c_science_on >= 0 and <= 1 bool"),             # a switch
    ("u_max_dr_speed=40", "expected u_max_dr_speed >= 0.001 and <= 5 m/s"),      # a modelled setting
    ("c_iridium_phone_num=1e300", "expected c_iridium_phone_num >= -1e+12 and <= 1e+12"),  # the general bound
])
def test_sensors_without_a_range_of_their_own_have_their_units_bound(capsys, setting, words):
    assert main(["run", str(NSB3), *QUIET, "--max-hours", "0.01", "--set", setting]) == 2
    assert words in capsys.readouterr().err


def test_a_set_value_within_the_range_flies():
    assert main(["tactical", "--hours", "3", "--json", "--set", "u_angle_of_attack=0.09"]) == 0


def test_every_modelled_setting_has_a_range_that_holds_its_default():
    settable = [n for n, s in SENSORS.items() if n[:2] in ("u_", "f_") and n not in INERT_SETTINGS]
    for n in [*settable, *SIMULATOR_SETTINGS]:
        assert n in SENSOR_LIMITS, f"{n}: a modelled setting without a range"
        assert SENSOR_LIMITS[n].why, f"{n}: a range without its reason"
    for n in settable:
        d = SENSORS[n].default
        assert SENSOR_LIMITS[n].ok(d), f"{n}: its default {d} is outside {SENSOR_LIMITS[n].describe()}"


def test_every_public_missions_sensor_lines_are_within_their_ranges():
    """The bounds must not refuse what real gliders fly: every sensor: line of the public missions passes."""
    voc = sensor_vocabulary()
    n = 0
    for mi in sorted((REPO / "tests" / "data" / "missions").rglob("*.mi")):
        try:
            m = read_autoexec(mi) if mi.name.lower() == "autoexec.mi" else load_mission(mi, known_sensors=voc)
        except ValueError:  # a file the parser refuses for another reason (tests/test_real_missions.py)
            continue
        for s in m.sensors.values():
            n += 1
            assert setting_refusal(s.name, s.value, f"{mi}:{s.line}") is None
    assert n > 300


def test_a_sensor_line_beyond_its_range_is_refused_at_its_line_by_cli_and_service(tmp_path, capsys):
    tree = tmp_path / "comet"
    shutil.copytree(COMET, tree)
    mi = tree / "missions" / "nsb3.mi"
    text = "sensor: u_angle_of_attack(rad) 2\n" + NSB3.read_text()
    mi.write_text(text)
    assert main(["run", str(mi), *QUIET, "--max-hours", "0.01"]) == 2
    assert "nsb3.mi:1: sensor u_angle_of_attack: expected u_angle_of_attack >= -0.5" in capsys.readouterr().err
    body = json.dumps({"mission": text, "mafiles": MAFILES, "name": "nsb3"}).encode()
    with pytest.raises(serve.SubmissionError, match=r"nsb3\.mi:1: sensor u_angle_of_attack: expected"):
        serve.validate_submission(body, 2_000_000, 240.0)


def test_sensor_limit_takes_the_loosest_of_a_sensors_units():
    lim = sensor_limit("c_heading")  # rad: an angle within a full turn
    assert lim.unit == "rad" and lim.hi == pytest.approx(2 * math.pi)


# ---------------------------------------------------------------------------- the file that holds the bad value

def _tree(tmp_path: Path, head: str = "") -> Path:
    tree = tmp_path / "comet"
    shutil.copytree(COMET, tree)
    mi = tree / "missions" / "nsb3.mi"
    mi.write_text(head + mi.read_text())
    return mi


@pytest.mark.parametrize("head,line,words", [
    ("sensor: s_ini_lat(deg) 90\nsensor: s_ini_lon(deg) 7\n", 1, "sensor s_ini_lat (the run's start) latitude: "
                                                                 "expected a latitude >= -89"),
    ("sensor: s_ini_lat(deg) 8959\nsensor: s_ini_lon(deg) 7\n", 1, "latitude: expected a latitude"),  # DDMM 89.98
    ("sensor: s_ini_lat(deg) 54\nsensor: s_ini_lon(deg) -18100\n", 2, "sensor s_ini_lon: expected s_ini_lon"),
])
def test_a_bad_start_in_the_mi_is_reported_against_the_mi_line(tmp_path, capsys, head, line, words):
    mi = _tree(tmp_path, head)
    assert main(["run", str(mi), *QUIET, "--max-hours", "0.01"]) == 2
    err = capsys.readouterr().err.strip()
    assert f"nsb3.mi:{line}: " in err and words in err and ".ma" not in err, err
    body = json.dumps({"mission": mi.read_text(), "mafiles": MAFILES, "name": "nsb3"}).encode()
    with pytest.raises(serve.SubmissionError) as e:  # the service names the same line of the same file
        serve.validate_submission(body, 2_000_000, 240.0)
    assert f"nsb3.mi:{line}: " in str(e.value) and words in str(e.value), str(e.value)


def test_a_first_waypoint_near_the_pole_is_reported_at_its_ma_line(tmp_path, capsys):
    mi = _tree(tmp_path)
    ma = mi.parent.parent / "mafiles" / "goto_l10.ma"
    lines = ma.read_text().split("\n")
    i = next(k for k, ln in enumerate(lines) if ln.strip().startswith("713.000"))
    lines[i] = "713.000 8930.000"  # 89.5 deg: a valid DDMM latitude, beyond the local frame's 89
    ma.write_text("\n".join(lines))
    assert main(["run", str(mi), *QUIET, "--max-hours", "0.01"]) == 2
    err = capsys.readouterr().err
    assert f"goto_l10.ma:{i + 1}: first waypoint of goto_list (the run's start) latitude: expected" in err, err


@pytest.mark.parametrize("edit,words", [
    (lambda t: t.replace("members = 24", "members = 24\nwater_depth_m = 0.001"),
     "water_depth_m: expected a water depth >= 1 and <= 11000 m"),
    (lambda t: t.replace('simulator = "simple"', 'simulator = "glider"')
     + "\n[vehicle]\ndr_angle_of_attack_deg = { uniform = [0.0, 40.0] }\n",
     "[vehicle] dr_angle_of_attack_deg: expected -28.65 to 28.65 deg"),
])
def test_ensemble_specs_meet_the_same_ranges_at_their_line(tmp_path, edit, words):
    from simstack.ensemble.spec import SpecError, load_spec

    data = REPO / "tests" / "data" / "ensemble"
    text = edit((data / "short_simple.toml").read_text().replace(
        'scenario = "short_scenario.toml"', f'scenario = "{(data / "short_scenario.toml").as_posix()}"'))
    p = tmp_path / "bad.toml"
    p.write_text(text)
    with pytest.raises(SpecError) as e:
        load_spec(p)
    msg = str(e.value)
    line = int(msg.split(":")[1])
    assert msg.startswith(f"{p}:") and words in msg, msg
    assert words.split(": ")[0].split("] ")[-1] in text.splitlines()[line - 1]
