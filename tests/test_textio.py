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
