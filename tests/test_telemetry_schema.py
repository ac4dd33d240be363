"""The state/event/fix encoders against json's own encoder and the documented schema."""

from __future__ import annotations

import json
import math

import pytest

from simstack.telemetry import schema as S
from simstack.telemetry.synthetic import synthetic_state


def _row(state, names):
    return [float(state[n]) for n in names]


def test_state_payload_is_the_json_of_the_state():
    enc = S.StateEncoder("g1", S.NUMERIC_FIELDS, S.STRING_FIELDS)
    for k in (0, 5, 901, 12345):
        t, st = synthetic_state(k)
        enc.set_strings([st[n] for n in S.STRING_FIELDS])
        d = json.loads(enc.encode(k, t, _row(st, S.NUMERIC_FIELDS)))
        assert d["glider"] == "g1" and d["cycle"] == k and abs(d["t_s"] - t) <= 1e-12 * max(1.0, t)
        for f in S.STATE_FIELDS:
            want = st[f.name]
            if f.json_type == "number":  # 12 significant digits (13 for the clock)
                assert abs(d[f.name] - want) <= 5e-12 * abs(want), f.name
            else:
                assert d[f.name] == want, f.name
            if f.json_type == "integer":
                assert isinstance(d[f.name], int), f.name
    # the clock to the millisecond, positions to well under a millimetre
    enc2 = S.StateEncoder("g", ["m_present_time", "m_lat", "m_x_lmc"])
    d = json.loads(enc2.encode(0, 1e6, [1_767_225_600.0012, 5419.026217366, 123456.7891]))
    assert abs(d["m_present_time"] - 1_767_225_600.0012) < 1e-3
    assert abs(d["m_lat"] - 5419.026217366) * 1852 / 60 * 60 < 1e-4  # DDMM: 1 minute = 1852 m
    assert abs(d["m_x_lmc"] - 123456.7891) < 1e-4


def test_field_order_of_rows_does_not_matter_and_missing_fields_are_null():
    t, st = synthetic_state(7)
    names = ["xs_depth", "m_depth", "x_wpt_index", "m_present_time"]
    d = json.loads(S.StateEncoder("g", names).encode(3, t, _row(st, names)))
    assert [d[n] for n in names] == pytest.approx([st[n] for n in names], rel=1e-12)
    assert d["m_lat"] is None and d["x_behavior"] is None
    assert list(d) == ["glider", "cycle", "t_s", *S.FIELD_NAMES]  # documented order, every field present


def test_non_finite_numbers_become_null_not_NaN():
    t, st = synthetic_state(1)
    row = _row(st, S.NUMERIC_FIELDS)
    row[S.NUMERIC_FIELDS.index("m_altitude")] = math.nan
    row[S.NUMERIC_FIELDS.index("x_wpt_index")] = math.inf
    enc = S.StateEncoder("g", S.NUMERIC_FIELDS, S.STRING_FIELDS)
    text = enc.encode(1, t, row).decode()
    d = json.loads(text)  # strict JSON: no NaN / Infinity tokens
    assert "NaN" not in text and "Infinity" not in text
    assert d["m_altitude"] is None and d["x_wpt_index"] is None and d["m_depth"] == pytest.approx(st["m_depth"], rel=1e-12)
    # the slow path writes the finite numbers exactly as the fast one
    row[S.NUMERIC_FIELDS.index("m_altitude")] = row[S.NUMERIC_FIELDS.index("x_wpt_index")] = 1.0
    assert enc.encode(1, t, row, finite=False) == enc.encode(1, t, row)


def test_strings_with_quotes_and_percent_are_escaped():
    enc = S.StateEncoder("g", ["m_depth"], ["x_behavior"])
    enc.set_strings(['yo "100%" %d %.12g'])
    assert json.loads(enc.encode(0, 0.0, [1.0]))["x_behavior"] == 'yo "100%" %d %.12g'
    assert json.loads(enc.encode_slow(0, 0.0, [float("nan")]))["x_behavior"] == 'yo "100%" %d %.12g'


def test_schema_covers_payload_and_names_units():
    sch = S.state_schema()
    t, st = synthetic_state(3)
    enc = S.StateEncoder("g", S.NUMERIC_FIELDS, S.STRING_FIELDS)
    d = json.loads(enc.encode(0, t, _row(st, S.NUMERIC_FIELDS)))
    assert set(d) == set(sch["properties"]) == set(sch["required"])
    assert "rad" in sch["properties"]["m_heading"]["description"]
    for k, v in d.items():  # types as documented
        types = sch["properties"][k]["type"]
        types = [types] if isinstance(types, str) else types
        py = {"number": (int, float), "integer": int, "string": str, "null": type(None)}
        assert any(isinstance(v, py[ty]) for ty in types), k


def test_event_payload_sanitises_detail():
    b = S.encode_event("g", 12.0, 1.7e9, "waypoint", {"index": 3, "dist": float("nan"), "xy": (1.0, 2.0)})
    d = json.loads(b)
    assert d == {"glider": "g", "t_s": 12.0, "m_present_time": 1.7e9, "kind": "waypoint",
                 "detail": {"index": 3, "dist": None, "xy": [1.0, 2.0]}}


def test_location_fix_has_foxglove_required_fields():
    d = json.loads(S.FixEncoder("g", "true").encode(1_767_225_600_123_456_789, 36.5, -70.25, -42.0))
    assert set(S.LOCATION_FIX_SCHEMA["required"]) <= set(d)
    assert d["timestamp"] == {"sec": 1_767_225_600, "nsec": 123_456_789}
    assert (d["latitude"], d["longitude"], d["altitude"]) == (36.5, -70.25, -42.0)
    assert len(d["position_covariance"]) == 9


@pytest.mark.parametrize("bad", ["", "a/b", "*", "x" * 65, "ü"])
def test_bad_glider_names_are_refused(bad):
    with pytest.raises(ValueError, match="glider name"):
        S.check_glider_name(bad)


def test_docs_list_every_field_and_key():
    from pathlib import Path

    doc = (Path(__file__).resolve().parents[1] / "docs" / "telemetry.md").read_text()
    for f in S.STATE_FIELDS:
        assert f"| `{f.name}` | {f.json_type} |" in doc, f.name
    for key in S.glider_keys("<glider>") + (S.alive_key("<glider>"),):
        assert f"`{key}`" in doc, key
    for kind in S.EVENT_KINDS:
        assert f"`{kind}`" in doc, kind


def test_batch_encoder_writes_the_bytes_of_the_row_encoder():
    """The sidecar's per-batch path (constant fields baked into a batch template) against the
    row-by-row encoder: held values, NaN/inf, string changes mid-batch, one-row batches."""
    import numpy as np

    names = list(S.NUMERIC_FIELDS)
    rng = np.random.default_rng(5)
    n = 300
    t = 4.0 * np.arange(n, dtype=float)
    rows = np.array([_row(synthetic_state(k)[1], names) for k in range(n)])
    rows[:, names.index("m_pitch")] = np.repeat(rng.normal(size=n // 30), 30)  # runs of held values
    rows[17, names.index("m_depth")] = math.nan
    rows[40:60, names.index("m_altitude")] = math.nan  # a held NaN
    rows[90, names.index("x_wpt_index")] = math.inf
    rows[:, names.index("m_roll")] = 1e-7  # constant, exponent notation
    t[123] = math.nan
    changes = [(0, ("goto_list",)), (50, ("surface",)), (51, ("surface",)), (200, ('yo "100%"',))]
    ref = S.StateEncoder("b1", names, S.STRING_FIELDS)
    want = []
    ch = dict(changes)
    for k in range(n):
        if k in ch:
            ref.set_strings(ch[k])
        want.append(ref.encode(1000 + k, float(t[k]), rows[k].tolist()))
    enc = S.StateEncoder("b1", names, S.STRING_FIELDS)
    got = []
    for a, b in ((0, 1), (1, 50), (50, 51), (51, 300)):  # batches of 1, 49, 1 and 249 rows
        sub = [(r - a, v) for r, v in changes if a <= r < b]
        got += enc.encode_batch(1000 + a, t[a:b], rows[a:b], sub)
    assert got == want
    for k in (17, 45, 90, 123):
        json.loads(got[k])  # strict JSON: the non-finite numbers are null
    assert json.loads(got[17])["m_depth"] is None and json.loads(got[123])["t_s"] is None
    assert json.loads(got[250])["x_behavior"] == 'yo "100%"'
    with pytest.raises(ValueError, match="rows: expected shape"):
        enc.encode_batch(0, t[:3], rows[:2])


def test_the_glider_name_comes_from_the_option_or_the_mission_file():
    assert S.glider_name(None, "/some/where/nsb3.mi") == "nsb3"
    assert S.glider_name(None, "my mission (2).mi") == "my_mission__2_"
    assert S.glider_name(None, "--.mi") == "glider" and S.glider_name(None, None) == "glider"
    assert S.glider_name("comet", "nsb3.mi") == "comet"
    with pytest.raises(ValueError, match="glider name"):
        S.glider_name("no spaces", None)
