"""The one line reader: only \\n, \\r\\n and \\r end a line; a BOM is dropped; errors name the file."""

from __future__ import annotations

import pytest

from simstack.textio import TextFileError, read_lines, split_lines


def test_only_real_line_ends_split():
    text = "# overdepth test, disabled\fb_arg: overdepth(m) 20\x85x\u2028y\x1cz\vw\nnext\r\nthird\rlast\n"
    lines = split_lines(text)
    assert lines == ["# overdepth test, disabled\fb_arg: overdepth(m) 20\x85x\u2028y\x1cz\vw", "next", "third", "last"]
    assert len(text.splitlines()) > len(lines)  # what str.splitlines would have done


def test_bom_dropped_and_no_trailing_empty_line(tmp_path):
    p = tmp_path / "a.mi"
    p.write_bytes(b"\xef\xbb\xbfbehavior: surface\r\n")
    assert read_lines(p) == ["behavior: surface"]


def test_bad_encoding_names_file_line_and_encoding(tmp_path):
    p = tmp_path / "b.csv"
    p.write_bytes(b"x,y\n1,2\n\xff,3\n")
    with pytest.raises(TextFileError, match=r"b\.csv:3: not UTF-8 text"):
        read_lines(p)
    with pytest.raises(TextFileError, match="no such file"):
        read_lines(tmp_path / "missing.csv")


def test_one_toml_loader_names_file_and_line_for_every_spec(tmp_path):
    """Scenario, campaign and ensemble files share one loader: a malformed line 3 is named as such."""
    from simstack.campaign.config import CampaignError, load_campaign
    from simstack.ensemble.spec import SpecError, load_spec
    from simstack.planner.scenario import ScenarioError, load_scenario

    bad = tmp_path / "bad.toml"
    bad.write_text('format = "x"\nname = "n"\nmembers = = 3\n[area]\n', encoding="utf-8")
    for load, error in ((load_scenario, ScenarioError), (load_campaign, CampaignError), (load_spec, SpecError)):
        with pytest.raises(error) as e:
            load(bad)
        assert str(e.value).startswith(f"{bad}:3: not valid TOML"), str(e.value)
        assert "\n" not in str(e.value)
    missing = tmp_path / "none.toml"
    with pytest.raises(ScenarioError, match=r"^cannot read scenario file: .*none\.toml: no such file$"):
        load_scenario(missing)


def test_toml_locator_names_the_nth_table_key(tmp_path):
    from simstack.textio import TomlLocator

    text = '[[strategy]]\nname = "a"\n\n[[strategy]]\nname = "b"\n'
    loc = TomlLocator(tmp_path / "c.toml", text, KeyError)
    assert loc.line_of("strategy", "name", 1) == 5
    err = loc.error("strategy", "name", "two alike", 1)
    assert isinstance(err, KeyError) and err.args[0] == f"{tmp_path / 'c.toml'}:5: [strategy] name: two alike"


def test_one_commented_csv_reader_for_paths_and_lists(tmp_path):
    """Path files and DR lists go through one reader: metadata before the header, comments skipped,
    a bad cell named by file:line and column in the format's own exception."""
    from simstack.guidance.common import GuidanceError
    from simstack.guidance.lists import _read_table
    from simstack.path import PathFileError, PlannedPath
    from simstack.textio import read_commented_csv

    f = tmp_path / "p.csv"
    f.write_text("# simstack path v1\n# origin: 1,2\nx_m,y_m,t_s\n0,0,0\n# a note: not metadata\n3,4,5\n",
                 encoding="utf-8")
    t = read_commented_csv(f, "path file", [["x_m", "y_m", "t_s"]], (), ValueError)
    assert t.header == ["x_m", "y_m", "t_s"] and t.rows == [(4, [0.0, 0.0, 0.0]), (6, [3.0, 4.0, 5.0])]
    assert t.meta == {"origin": ("1,2", 2)}
    p = PlannedPath.read(f)
    assert p.meta == {"origin": "1,2"} and p.t_s.tolist() == [0.0, 5.0]
    f.write_text("x_m,y_m,t_s\n0,0,0\n1,nan,2\n", encoding="utf-8")
    with pytest.raises(PathFileError, match=r"p\.csv:3: y_m must be finite"):
        PlannedPath.read(f)
    with pytest.raises(GuidanceError, match=r"p\.csv:1: expected DR list header x_m,y_m"):
        _read_table(f, "DR list", [["x_m", "y_m"]], set())


def test_guidance_cli_has_no_field_factory_of_its_own():
    import simstack.guidance.cli as gcli
    from simstack.ocean import factory

    assert gcli.make_field is factory.make_field
    import simstack.guidance.options as opts

    assert opts.make_field is factory.make_field
