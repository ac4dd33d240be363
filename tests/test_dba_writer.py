"""Dinkum ASCII (.dba) files: the format's header and label lines, and the run's values back."""

from __future__ import annotations

import re
import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent))

from test_dinkum_synthetic import drive, expected_arrays, synthetic_states  # noqa: E402

from simstack.dinkum.dba import read_dba  # noqa: E402
from simstack.dinkum.observer import DinkumLogger, mark_updates, table_sensors  # noqa: E402


@pytest.fixture(scope="module")
def dba_run(tmp_path_factory):
    states, events = synthetic_states(n=320)
    out = tmp_path_factory.mktemp("dba")
    logger = DinkumLogger(dba_dir=out)
    drive(logger, states, events)
    return states, events, logger


def test_header_counts_and_label_lines(dba_run):
    _, _, logger = dba_run
    for path in logger.written_dba:
        lines = path.read_text().splitlines()
        n_tags = 0
        while re.match(r"^[a-z_0-9]+: \S", lines[n_tags]):  # key: value lines, counted independently
            n_tags += 1
        tags = dict(ln.split(": ", 1) for ln in lines[:n_tags])
        assert lines[0] == "dbd_label: DBD_ASC(dinkum_binary_data_ascii)file"
        assert int(tags["num_ascii_tags"]) == n_tags == 14
        assert tags["num_label_lines"] == "3"
        names, units, sizes = (lines[n_tags + k].split() for k in range(3))
        assert int(tags["sensors_per_cycle"]) == len(names) == len(units) == len(sizes)
        assert tags["filename_label"] == f"{tags['filename']}-dbd({tags['the8x3_filename']})"
        assert tags["segment_filename_0"] == tags["filename"]
        table = {d.name: d for d in table_sensors()[0]}  # the sensor table and the truth
        for name, unit, size in zip(names, units, sizes):
            assert table[name].unit == unit and table[name].nbytes == int(size)
        for row in lines[n_tags + 3 :]:
            assert len(row.split()) == len(names)  # one value per sensor per row
        assert "xs_lat" in names and "x_dr_error_m" in names and "x_behavior" not in names


def test_values_read_back_equal_the_run(dba_run):
    states, events, logger = dba_run
    expect = mark_updates(expected_arrays(states), {})
    bounds = [0] + [i for i, _ in events] + [len(states)]
    assert len(logger.written_dba) == len(bounds) - 1
    for seg, path in enumerate(logger.written_dba):
        f = read_dba(path)
        sl = slice(bounds[seg], bounds[seg + 1])
        for s in f.sensors:
            got = f.column(s.name)
            want = expect[s.name][sl]
            np.testing.assert_array_equal(np.isnan(got), np.isnan(want), err_msg=s.name)  # NaN: not updated
            ok = np.isfinite(want)
            if s.nbytes in (1, 2):
                np.testing.assert_array_equal(got[ok], want[ok], err_msg=s.name)
            elif s.nbytes == 8:  # 15 significant digits
                np.testing.assert_allclose(got[ok], want[ok], rtol=1e-14, atol=0, err_msg=s.name)
            else:  # 7 significant digits of a float32
                w32 = want[ok].astype(np.float32).astype(float)
                np.testing.assert_allclose(got[ok], w32, rtol=6e-7, atol=1e-30, err_msg=s.name)


def test_malformed_dba_names_file_and_line(dba_run, tmp_path):
    _, _, logger = dba_run
    lines = logger.written_dba[0].read_text().splitlines()
    lines[20] = " ".join(lines[20].split()[:-1])  # one value short
    bad = tmp_path / "bad.dba"
    bad.write_text("\n".join(lines) + "\n")
    with pytest.raises(ValueError, match=rf"bad.dba:21: \d+ values for \d+ sensors"):
        read_dba(bad)
    not_dba = tmp_path / "x.dba"
    not_dba.write_text("hello\n")
    with pytest.raises(ValueError, match="x.dba:1: not a dba file"):
        read_dba(not_dba)
