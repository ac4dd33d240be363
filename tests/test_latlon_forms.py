"""Positions as pilots type them (issue 25): southern/western LAT,LON on the command line, DD MM.mmm.

``--start -38.5,30.0`` was read by argparse as an unknown option; the Agulhas extract (a real CMEMS
field at southern latitudes) is planned on from such a start, given in both forms.
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from simstack.cli import main, negative_values_attached
from simstack.errors import UserError
from simstack.geo import parse_coordinate, parse_latlon

AGULHAS = Path(__file__).parent / "data" / "currents" / "cmems_glo12_anfc_2024-01_coarsened1deg_5day_global_agulhas_extract.nc"


@pytest.mark.parametrize("text, axis, deg", [
    ("-38.5", "lat", -38.5), ("38.5S", "lat", -38.5), ("S38.5", "lat", -38.5), ("-38 30.0", "lat", -38.5),
    ("38 30.000 S", "lat", -38.5), ("38°30.0'S", "lat", -38.5), ("38 30 36", "lat", 38 + 30 / 60 + 36 / 3600),
    ("74 12.3W", "lon", -(74 + 12.3 / 60)), ("W074 12.300", "lon", -(74 + 12.3 / 60)), ("+7 24.588", "lon", 7.4098),
    ("54 18.966N", "lat", 54.3161),
])
def test_a_coordinate_in_each_form_is_its_decimal_degrees(text, axis, deg):
    assert parse_coordinate(text, axis) == pytest.approx(deg, abs=1e-12)


@pytest.mark.parametrize("text, why", [
    ("38 60.0,30", "below 60"), ("38.5 30,30", "fraction"), ("-38 30S,30", "sign and a hemisphere"),
    ("38E,30", "hemisphere E"), ("38,30,1", "3 part"), ("north,30", "not a latitude"),
])
def test_a_malformed_position_is_one_line_naming_the_option(text, why):
    with pytest.raises(UserError, match=r"^--start must be LAT,LON in decimal degrees .*got") as e:
        parse_latlon(text, "--start")
    assert why in str(e.value) and "\n" not in str(e.value)


def test_argv_attaches_a_negative_pair_to_its_option_only():
    assert negative_values_attached(["plan", "--start", "-38.5,30.0", "--goal", "-36 30.0,28"]) == \
        ["plan", "--start=-38.5,30.0", "--goal=-36 30.0,28"]
    # a plain negative number and an option after an option are left to argparse
    assert negative_values_attached(["run", "--field-t0", "-1", "--json", "-x"]) == ["run", "--field-t0", "-1", "--json", "-x"]


def test_plan_from_a_southern_start_typed_both_ways(tmp_path, capsys):
    common = ["--field", str(AGULHAS), "--start-time", "2024-01-05T00:00:00Z", "--grid-km", "20", "--no-write",
              "--no-smooth", "--json"]
    out = []
    for start, goal in (("-38.5,30.0", "-36.5,28.0"), ("38 30.0S,30 00.0E", "-36 30.000,28 00.000")):
        rc = main(["plan", "--start", start, "--goal", goal, *common])
        assert rc == 0, capsys.readouterr().err
        out.append(json.loads(capsys.readouterr().out))
    assert out[0]["start"] == [-38.5, 30.0] and out[0]["goal"] == [-36.5, 28.0]
    assert out[1]["start"] == out[0]["start"] and out[1]["goal"] == out[0]["goal"]
    assert out[1]["unsmoothed"]["travel_time_s"] == out[0]["unsmoothed"]["travel_time_s"] > 0
