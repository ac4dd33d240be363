"""Issue 16, line reading: only \\n, \\r\\n and \\r end a line in any simstack text format; a BOM is dropped.

Each test is a finding of the issue-16 fuzz run and failed on main before the
fix (``str.splitlines()`` broke lines at form feed, NEL, U+2028 ...; a UTF-8
BOM from Notepad was refused, for CSVs with the wrong reason).
"""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest

from simstack.control.mission_file import load_mission, parse_mission_text
from simstack.dinkum.sensor_list import parse_cac
from simstack.guidance.lists import read_dr_list, read_heading_list, sniff_list_kind
from simstack.path import PathFileError, PlannedPath
from simstack.planner.scenario import ScenarioError, load_scenario

REPO = Path(__file__).resolve().parents[1]
COMET = REPO / "missions" / "comet"
BOM = "\ufeff"

DR = """# simstack dr list v1
# start_time_s: 0
# v_dr_mps: 0.342
x_m,y_m,t_s,heading_deg,climb_to_m,dive_to_m
0.0,0.0,0.0,,,
1000.0,0.0,2924.0,90.0,5.0,100.0
"""
HL = """# simstack heading list v1
# start_time_s: 0
# end_t_s: 3600
# start_x_m: 0
# start_y_m: 0
t_s,heading_deg
0.0,90.0
"""
PATH = "x_m,y_m,t_s\n0,0,0\n1000,0,2900\n"


@pytest.mark.parametrize("sep", ["\f", "\v", "\x1c", "\x1d", "\x1e", "\x85", "\u2028", "\u2029"])
def test_a_comment_stays_a_comment_in_a_mi(tmp_path, sep):
    """'# overdepth test, disabled<FF>b_arg: overdepth(m) 20' aborted nsb3 at 0.12 h: the b_arg came alive.

    (This passes once simstack/control/mission_file.py reads with simstack.textio -- the
    missions helper's file; the trust branch carries the two-line change.)"""
    tree = tmp_path / "comet"
    shutil.copytree(COMET, tree)
    mi = tree / "missions" / "nsb3.mi"
    text = mi.read_text()
    text = text.replace("behavior: abend\n", f"behavior: abend\n# overdepth test, disabled{sep}b_arg: overdepth(m) 20\n", 1)
    mi.write_text(text, encoding="utf-8")
    m = load_mission(mi)
    abend = next(b for b in m.behaviors if b.name == "abend")
    assert not abend.args["overdepth"].given
    m2 = parse_mission_text(text, {p.name: p.read_text() for p in (tree / "mafiles").glob("*.ma")}, name="nsb3")
    assert not next(b for b in m2.behaviors if b.name == "abend").args["overdepth"].given


def test_a_mi_with_a_bom_and_cr_line_ends_parses_like_the_original(tmp_path):
    tree = tmp_path / "comet"
    shutil.copytree(COMET, tree)
    mi = tree / "missions" / "nsb3.mi"
    ref = load_mission(mi)
    mi.write_bytes((BOM + mi.read_text().replace("\n", "\r")).encode("utf-8"))
    m = load_mission(mi)
    assert [b.name for b in m.behaviors] == [b.name for b in ref.behaviors]
    assert [b.line for b in m.behaviors] == [b.line for b in ref.behaviors]


@pytest.mark.parametrize("eol", ["\n", "\r\n", "\r"])
def test_csv_lists_with_a_bom_read_as_without(tmp_path, eol):
    p = tmp_path / "dr.csv"
    p.write_bytes((BOM + DR.replace("\n", eol)).encode())
    assert sniff_list_kind(p) == "dr"
    dr = read_dr_list(p)
    assert dr.v_dr_mps == 0.342 and dr.xy_dr[1, 0] == 1000.0
    h = tmp_path / "hl.csv"
    h.write_bytes((BOM + HL.replace("\n", eol)).encode())
    assert sniff_list_kind(h) == "heading"
    assert read_heading_list(h).end_t_s == 3600.0
    q = tmp_path / "path.csv"
    q.write_bytes((BOM + PATH.replace("\n", eol)).encode())
    assert PlannedPath.read(q).t_s[-1] == 2900.0


def test_a_form_feed_in_a_csv_comment_does_not_start_a_row(tmp_path):
    p = tmp_path / "dr.csv"
    p.write_text(DR.replace("# v_dr_mps: 0.342", "# v_dr_mps: 0.342\n# note\f0,0,0"), encoding="utf-8")
    assert read_dr_list(p).xy_dr.shape == (2, 2)
    q = tmp_path / "path.csv"
    q.write_text("# planned\x85999,999,999\n" + PATH, encoding="utf-8")
    assert PlannedPath.read(q).xy_m.shape == (2, 2)


def test_csv_errors_name_the_line_counted_at_real_line_ends(tmp_path):
    q = tmp_path / "path.csv"
    q.write_text("# a\u2028b\nx_m,y_m,t_s\n0,0,0\n1,zz,2\n", encoding="utf-8")
    with pytest.raises(PathFileError, match=r"path\.csv:4:"):
        PlannedPath.read(q)
    q.write_bytes(b"x_m,y_m,t_s\n0,0,0\n\xff1,1,1\n")
    with pytest.raises(PathFileError, match=r"path\.csv:3: not UTF-8"):
        PlannedPath.read(q)


def test_scenario_toml_with_a_bom_loads_and_errors_count_real_lines(tmp_path):
    src = (REPO / "missions" / "table11.toml").read_text()
    p = tmp_path / "s.toml"
    p.write_bytes((BOM + src).encode())
    assert load_scenario(p).name == load_scenario(REPO / "missions" / "table11.toml").name
    # a line separator (U+2028) inside a comment must not shift the line an error names
    lines = src.split("\n")
    i = next(k for k, ln in enumerate(lines) if ln.strip().startswith("["))
    bad = "\n".join(["# note\u2028more"] + lines[:i] + ["unknown_key_xyz = 1"] + lines[i:])
    p.write_text(bad, encoding="utf-8")
    with pytest.raises(ScenarioError, match=rf"s\.toml:{i + 2}\b"):
        load_scenario(p)


def test_cac_line_numbers_count_real_line_ends():
    good = "s: T    0    0 4 m_depth m\x1c\n"
    with pytest.raises(ValueError, match=r"<cac>:2:"):
        parse_cac(good + "s: X bad\n")
