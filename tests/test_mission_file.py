"""The mission parser on comet's real mission files, and every error it must report."""

from __future__ import annotations

import re
import shutil
import sys
from pathlib import Path

import numpy as np
import pytest

from simstack.control.behavior_args import BEHAVIORS, ma_file_name
from simstack.control.mission_file import MissionFileError, load_mission, parse_mission_text
from simstack.geo import ddmm_to_deg

COMET = Path(__file__).resolve().parents[1] / "missions" / "comet"
NSB3 = COMET / "missions" / "nsb3.mi"


# ----------------------------------------------------------------------------
# independent readings of the raw text (no code under test)
# ----------------------------------------------------------------------------


def _raw_behaviors(text: str) -> list[str]:
    return [m.group(1) for m in re.finditer(r"^\s*behavior:\s*(\w+)", text, re.MULTILINE)]


def _raw_b_arg(text: str, name: str) -> float:
    m = re.search(rf"^\s*b_arg:\s*{name}\([^)]*\)\s+(\S+)", text, re.MULTILINE)
    assert m, name
    return float(m.group(1))


def _raw_waypoints(text: str) -> list[tuple[str, str]]:
    body = text.split("<start:waypoints>")[1].split("<end:waypoints>")[0]
    rows = []
    for line in body.splitlines():
        line = line.strip()
        if line and not line.startswith("#"):
            lon, lat = line.split()[:2]
            rows.append((lon, lat))
    return rows


def _ddmm_by_hand(s: str) -> float:
    """'5418.00' -> 54 + 18.00/60, by string surgery (independent of geo.ddmm_to_deg)."""
    neg = s.startswith("-")
    whole, _, frac = s.lstrip("+-").partition(".")
    deg = int(whole[:-2] or "0")
    minutes = float(whole[-2:] + "." + (frac or "0"))
    v = deg + minutes / 60.0
    return -v if neg else v


# ----------------------------------------------------------------------------
# comet
# ----------------------------------------------------------------------------


def test_comet_behaviours_in_file_order():
    text = NSB3.read_text()
    m = load_mission(NSB3)
    assert m.name == "nsb3"
    assert [b.name for b in m.behaviors] == _raw_behaviors(text)  # the commented-out surface is not there
    assert [b.index for b in m.behaviors] == list(range(12))
    names = [b.name for b in m.behaviors]
    assert names.count("surface") == 3 and names.count("sample") == 4
    assert names[0] == "abend" and names[-1] == "sensors_in"


def test_comet_sensors():
    m = load_mission(NSB3)
    assert set(m.sensors) == set(re.findall(r"^sensor:\s*(\w+)\(", NSB3.read_text(), re.MULTILINE))
    cc = m.sensors["u_use_current_correction"]
    assert (cc.value, cc.unit, cc.line) == (1.0, "nodim", 10)
    assert m.sensors["c_science_all_on_enabled"].value == 0.0


def test_comet_waypoints_match_the_file_text():
    ma_text = (COMET / "mafiles" / "goto_l10.ma").read_text()
    raw = _raw_waypoints(ma_text)
    assert len(raw) == 2  # the six commented-out rows are not waypoints
    goto = load_mission(NSB3).find("goto_list")[0]
    assert goto.blocks["waypoints"] == [(float(a), float(b)) for a, b in raw]
    deg = goto.waypoints_lonlat_deg()
    expected = np.array([[_ddmm_by_hand(a), _ddmm_by_hand(b)] for a, b in raw])
    np.testing.assert_allclose(deg, expected, rtol=0, atol=1e-12)
    np.testing.assert_allclose(ddmm_to_deg(np.array(goto.blocks["waypoints"])), expected, atol=1e-12)
    assert goto["num_waypoints"] == _raw_b_arg(ma_text, "num_waypoints")
    assert goto["list_when_wpt_dist"] == _raw_b_arg(ma_text, "list_when_wpt_dist")


def test_comet_yo_arguments_come_from_yo10():
    yo_text = (COMET / "mafiles" / "yo10.ma").read_text()
    yo = load_mission(NSB3).find("yo")[0]
    assert yo["d_target_depth"] == 50 == _raw_b_arg(yo_text, "d_target_depth")
    assert yo["c_target_depth"] == 3 == _raw_b_arg(yo_text, "c_target_depth")
    assert yo["d_target_altitude"] == 4 == _raw_b_arg(yo_text, "d_target_altitude")
    assert yo["start_when"] == 2 and yo["end_action"] == 2
    a = yo.args["d_target_depth"]
    assert a.given and a.file.endswith("yo10.ma") and a.line == 6 and a.unit == "m"
    # not in yo10.ma: the schema default, marked as such
    d = yo.args["start_diving"]
    assert not d.given and d.value == BEHAVIORS["yo"]["start_diving"].default and d.where == "default"


def test_mi_and_ma_arguments_combine_ma_wins():
    m = load_mission(NSB3)
    s_first, s_idle, s_every = m.find("surface")
    # .mi-only behaviour
    assert s_first["start_when"] == 12 and s_first["when_secs"] == 43200
    # start_when in the .mi, the rest in surfac10.ma
    assert s_every["start_when"] == 9 and s_every.args["start_when"].file.endswith("nsb3.mi")
    assert s_every["when_secs"] == _raw_b_arg((COMET / "mafiles" / "surfac10.ma").read_text(), "when_secs")
    assert s_every.args["when_secs"].file.endswith("surfac10.ma")
    assert s_idle["start_when"] == 1
    assert s_every.source_files[-1].endswith("surfac10.ma")


def test_ma_overrides_mi_and_says_so(tmp_path):
    mi = _tree(tmp_path)
    _edit(mi, "    b_arg: args_from_file(enum)     10   # read from mafiles/yo10.ma",
          "    b_arg: d_target_depth(m) 20\n    b_arg: args_from_file(enum)     10")
    m = load_mission(mi)
    yo = m.find("yo")[0]
    assert yo["d_target_depth"] == 50  # yo10.ma wins
    assert any("d_target_depth" in n and "overrides 20" in n for n in m.notes)


def test_comet_reads_only_its_own_files():
    opened: list[str] = []
    active = [True]

    def hook(event, args):
        if active[0] and event == "open" and isinstance(args[0], (str, bytes, Path)):
            opened.append(str(Path(str(args[0])).resolve()))

    sys.addaudithook(hook)
    try:
        m = load_mission(NSB3)
    finally:
        active[0] = False
    expected = {str(NSB3.resolve())} | {
        str((COMET / "mafiles" / n).resolve())
        for n in ["goto_l10.ma", "yo10.ma", "surfac10.ma", "surfac11.ma",
                  "sample10.ma", "sample11.ma", "sample13.ma", "sample14.ma"]
    }
    assert set(opened) == expected
    assert {str(Path(f).resolve()) for f in m.source_files} == expected


def test_text_mission_opens_no_file_and_equals_the_file_one():
    mafiles = {p.name: p.read_text() for p in (COMET / "mafiles").glob("*.ma")}
    text = NSB3.read_text()
    opened: list[str] = []
    active = [True]
    sys.addaudithook(lambda e, a: opened.append(e) if active[0] and e == "open" else None)
    try:
        t = parse_mission_text(text, mafiles, name="nsb3")
    finally:
        active[0] = False
    assert opened == []
    f = load_mission(NSB3)
    assert [b.name for b in t.behaviors] == [b.name for b in f.behaviors]
    for bt, bf in zip(t.behaviors, f.behaviors):
        assert {k: v.value for k, v in bt.args.items()} == {k: v.value for k, v in bf.args.items()}
        assert bt.blocks == bf.blocks
    assert t.find("yo")[0].args["d_target_depth"].file == "mafiles/yo10.ma"


def test_mafiles_beside_the_mi_and_upper_case_names(tmp_path):
    d = tmp_path / "flat"
    (d / "mafiles").mkdir(parents=True)
    shutil.copy(NSB3, d / "nsb3.mi")
    for p in (COMET / "mafiles").glob("*.ma"):
        shutil.copy(p, d / "mafiles" / p.name.upper())
    m = load_mission(d / "nsb3.mi")
    assert m.find("goto_list")[0].source_files[-1].endswith("GOTO_L10.MA")


def test_ma_file_name_is_first_six_letters_and_two_digits():
    assert ma_file_name("goto_list", 10) == "goto_l10.ma"
    assert ma_file_name("surface", 1) == "surfac01.ma"
    assert ma_file_name("yo", 10) == "yo10.ma"


# ----------------------------------------------------------------------------
# errors: file and line
# ----------------------------------------------------------------------------


def _tree(tmp_path: Path) -> Path:
    """A copy of comet's mission tree (missions/ + mafiles/) to break."""
    shutil.copytree(COMET / "missions", tmp_path / "missions")
    shutil.copytree(COMET / "mafiles", tmp_path / "mafiles")
    return tmp_path / "missions" / "nsb3.mi"


def _edit(path: Path, old: str, new: str) -> int:
    """Replace the line ``old`` (exactly) and return its 1-based line number."""
    lines = path.read_text().split("\n")
    i = lines.index(old)
    lines[i] = new
    path.write_text("\n".join(lines))
    return i + 1


def _raises(path: Path, line: int, *fragments: str, **kw) -> str:
    with pytest.raises(MissionFileError) as ei:
        load_mission(path.parent.parent / "missions" / "nsb3.mi", **kw)
    msg = str(ei.value)
    assert msg.startswith(f"{path}:{line}: "), msg
    for f in fragments:
        assert f in msg, msg
    return msg


def test_unknown_behaviour(tmp_path):
    mi = _tree(tmp_path)
    n = _edit(mi, "behavior: prepare_to_dive", "behavior: prepare_to_div")
    _raises(mi, n, "unknown behavior 'prepare_to_div'", "did you mean 'prepare_to_dive'")


def test_unknown_b_arg_in_mi_and_ma(tmp_path):
    mi = _tree(tmp_path)
    n = _edit(mi, "    b_arg: wait_time(s)            300   # 5 minutes, how long to wait for gps",
              "    b_arg: wait_tme(s) 300")
    _raises(mi, n, "prepare_to_dive", "unknown b_arg 'wait_tme'", "did you mean 'wait_time'")


def test_unknown_b_arg_in_ma(tmp_path):
    mi = _tree(tmp_path)
    ma = tmp_path / "mafiles" / "yo10.ma"
    n = _edit(ma, "\tb_arg: d_target_depth(m) 50", "\tb_arg: d_target_dept(m) 50")
    _raises(ma, n, "yo", "unknown b_arg 'd_target_dept'")


def test_unit_mismatch(tmp_path):
    mi = _tree(tmp_path)
    n = _edit(mi, "    b_arg: overtime(s)                      -1   # < 0 disables", "    b_arg: overtime(m) -1")
    _raises(mi, n, "overtime", "expected unit (s)", "found (m)")


def test_unit_unparseable(tmp_path):
    mi = _tree(tmp_path)
    n = _edit(mi, "    b_arg: overtime(s)                      -1   # < 0 disables", "    b_arg: overtime() -1")
    _raises(mi, n, "expected a unit")


def test_malformed_line(tmp_path):
    mi = _tree(tmp_path)
    n = _edit(mi, "behavior: sensors_in       ", "behaviour sensors_in")
    _raises(mi, n, "expected 'sensor:', 'behavior:' or 'b_arg:'", "behaviour sensors_in")


def test_b_arg_without_value(tmp_path):
    mi = _tree(tmp_path)
    n = _edit(mi, "    b_arg: u_battery_time(sec)      60", "    b_arg: u_battery_time(sec)")
    _raises(mi, n, "expected 'b_arg: name(unit) value'")


def test_value_not_a_number(tmp_path):
    mi = _tree(tmp_path)
    ma = tmp_path / "mafiles" / "goto_l10.ma"
    n = _edit(ma, "\tb_arg: list_when_wpt_dist(m) 500", "\tb_arg: list_when_wpt_dist(m) 5OO")
    _raises(ma, n, "list_when_wpt_dist", "expected a number", "'5OO'")


def test_value_nan_rejected(tmp_path):
    mi = _tree(tmp_path)
    n = _edit(mi, "    b_arg: u_battery_time(sec)      60", "    b_arg: u_battery_time(sec) nan")
    _raises(mi, n, "finite")


def test_enum_out_of_range(tmp_path):
    mi = _tree(tmp_path)
    n = _edit(mi, "    b_arg: start_when(enum)          12  # ", "    b_arg: start_when(enum) 17")
    _raises(mi, n, "start_when", "found 17")


def test_missing_ma_names_expected_path_and_line(tmp_path):
    mi = _tree(tmp_path)
    (tmp_path / "mafiles" / "surfac11.ma").unlink()
    line = next(i for i, l in enumerate(mi.read_text().splitlines(), 1) if "args_from_file(enum)     11" in l)
    _raises(mi, line, "args_from_file of surface", str(tmp_path / "mafiles" / "surfac11.ma"))


def test_relative_mi_path_finds_the_sibling_mafiles(monkeypatch):
    monkeypatch.chdir(NSB3.parent)
    m = load_mission("nsb3.mi")
    assert m.path == "nsb3.mi" and len(m.behaviors) == 12


@pytest.mark.parametrize("value", ["1.5", "../../etc/passwd", "-2", "100"])
def test_args_from_file_must_be_a_small_integer(tmp_path, value):
    mi = _tree(tmp_path)
    n = _edit(mi, "    b_arg: args_from_file(enum)     10   # read from mafiles/yo10.ma",
              f"    b_arg: args_from_file(enum) {value}")
    _raises(mi, n, "args_from_file")


def test_unclosed_block(tmp_path):
    mi = _tree(tmp_path)
    ma = tmp_path / "mafiles" / "goto_l10.ma"
    _edit(ma, "<end:waypoints>", "")
    line = ma.read_text().splitlines().index("<start:waypoints>") + 1
    _raises(ma, line, "<start:waypoints> is never closed")


def test_end_without_start(tmp_path):
    mi = _tree(tmp_path)
    ma = tmp_path / "mafiles" / "yo10.ma"
    _edit(ma, "<start:b_arg>", "")
    _raises(ma, 3, "b_arg lines inside <start:b_arg>")
    ma.write_text(ma.read_text().replace("\tb_arg", "#b_arg"))
    _raises(ma, 20, "matching <end:...>", "no open block")


def test_nested_and_mismatched_blocks(tmp_path):
    mi = _tree(tmp_path)
    ma = tmp_path / "mafiles" / "goto_l10.ma"
    n = _edit(ma, "<end:b_arg>", "<start:waypoints>")
    _raises(ma, n, "expected <end:b_arg>")
    shutil.copy(COMET / "mafiles" / "goto_l10.ma", ma)
    n = _edit(ma, "<end:waypoints>", "<end:b_arg>")
    _raises(ma, n, "matching <end:...>", "<start:waypoints>")


def test_unknown_block(tmp_path):
    mi = _tree(tmp_path)
    ma = tmp_path / "mafiles" / "yo10.ma"
    ma.write_text(ma.read_text() + "<start:waypoints>\n713.0 5433.5\n<end:waypoints>\n")
    n = ma.read_text().splitlines().index("<start:waypoints>") + 1
    _raises(ma, n, "unknown block <start:waypoints>")


def test_waypoint_without_two_numbers(tmp_path):
    mi = _tree(tmp_path)
    ma = tmp_path / "mafiles" / "goto_l10.ma"
    n = _edit(ma, "725.800 5418.00", "725.800")
    _raises(ma, n, "expected 2 numbers (lon_ddmm lat_ddmm)")
    n = _edit(ma, "725.800", "725.800 54l8.00")
    _raises(ma, n, "expected a number")


@pytest.mark.parametrize("row, what", [("725.800 5468.00", "latitude"), ("760.000 5418.00", "longitude"),
                                       ("725.800 9100.00", "latitude"), ("-18100.0 5418.00", "longitude")])
def test_waypoint_out_of_range(tmp_path, row, what):
    mi = _tree(tmp_path)
    ma = tmp_path / "mafiles" / "goto_l10.ma"
    n = _edit(ma, "725.800 5418.00", row)
    _raises(ma, n, f"waypoint {what}")


def test_num_waypoints_must_match_the_list(tmp_path):
    mi = _tree(tmp_path)
    ma = tmp_path / "mafiles" / "goto_l10.ma"
    _edit(ma, "#639.200 5434.250", "639.200 5434.250")
    # more rows than num_waypoints: the glider reads the first num_waypoints (NOC's files keep spares)
    m = load_mission(mi)
    (g,) = m.find("goto_list")
    assert len(g.blocks["waypoints"]) == 2 and g["num_waypoints"] == 2
    n = _edit(ma, "\tb_arg: num_waypoints(nodim) 2", "\tb_arg: num_waypoints(nodim) 4")
    _raises(ma, n, "num_waypoints", "3 rows", "found 4")


def test_behavior_name_mismatch(tmp_path):
    mi = _tree(tmp_path)
    ma = tmp_path / "mafiles" / "yo10.ma"
    _edit(ma, "behavior_name=Yo", "behavior_name=goto_list")
    _raises(ma, 1, "expected behavior_name=yo", "found behavior_name=goto_list")
    _edit(ma, "behavior_name=goto_list", "# no header")
    _raises(ma, 2, "expected 'behavior_name=yo'")


def test_unknown_sensor_only_with_a_table(tmp_path):
    mi = _tree(tmp_path)
    load_mission(mi)  # no table: accepted
    known = {"u_use_current_correction", "u_dbd_sensor_list_xmit_control",
             "u_sci_dbd_sensor_list_xmit_control", "c_ctd41cp_num_fields_to_send"}
    _raises(mi, 16, "unknown sensor 'c_science_all_on_enabled'", known_sensors=known)
    units = {k: "enum" for k in known} | {"c_science_all_on_enabled": "bool", "u_use_current_correction": "m"}
    _raises(mi, 10, "sensor u_use_current_correction: expected unit (m), found (nodim)", known_sensors=units)


def test_comet_sensors_against_the_flight_software_table():
    import simstack.control.sensors as sensors
    m = load_mission(NSB3, known_sensors=sensors.SENSORS)
    assert all(sensors.SENSORS[n].unit for n in m.sensors)


def test_b_arg_before_any_behaviour(tmp_path):
    mi = _tree(tmp_path)
    n = _edit(mi, "#", "b_arg: overtime(s) -1")
    _raises(mi, n, "before the first b_arg")


def test_duplicate_b_arg(tmp_path):
    mi = _tree(tmp_path)
    n = _edit(mi, "    b_arg: u_vacuum_time(sec)       60", "    b_arg: u_battery_time(sec) 30")
    _raises(mi, n, "u_battery_time", "found it again")


def test_text_errors_are_labelled(tmp_path):
    with pytest.raises(MissionFileError, match=r"^m\.mi:2: args_from_file of yo: expected a file yo10\.ma"):
        parse_mission_text("behavior: yo\n  b_arg: args_from_file(enum) 10\n", {}, name="m")
    with pytest.raises(MissionFileError, match=r"^mafiles/yo10\.ma:1: expected behavior_name=yo"):
        parse_mission_text("behavior: yo\n  b_arg: args_from_file(enum) 10\n",
                           {"YO10.MA": "behavior_name=surface\n"}, name="m")
    with pytest.raises(MissionFileError, match="plain .ma file names"):
        parse_mission_text("behavior: yo\n", {"../yo10.ma": ""}, name="m")


def test_text_mission_size_limit():
    with pytest.raises(MissionFileError, match="at most 100 characters"):
        parse_mission_text("#" * 101, {}, name="big", max_chars=100)


def test_goto_list_without_waypoints(tmp_path):
    with pytest.raises(MissionFileError, match=r"^m\.mi:1: behavior goto_list: expected a <start:waypoints>"):
        parse_mission_text("behavior: goto_list\n b_arg: list_when_wpt_dist(m) 10\n", {}, name="m")


def test_missing_mission_file(tmp_path):
    with pytest.raises(MissionFileError, match="cannot read the mission file"):
        load_mission(tmp_path / "nope.mi")
