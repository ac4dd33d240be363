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
