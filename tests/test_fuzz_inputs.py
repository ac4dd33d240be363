"""A seeded, bounded fuzz of the parsers and the commands behind them (issue 16).

~200 mutants each of comet's nsb3 mission (.mi and its .ma files), of a
scenario TOML and of a DR list CSV. Every mutant goes through the real
command in-process (``simstack run`` for 0.01 mission hours, ``simstack plan``
on a small grid, ``simstack simple-sim``) and must end with exit 0 or 2, no
traceback (an exception escaping ``main`` fails the test), no NaN or Infinity
in the JSON output, and -- when the message is about a line -- an error
naming ``file:line``. The seed is fixed: a failure reproduces with
``python -m pytest tests/test_fuzz_inputs.py``; set SIMSTACK_FUZZ_SEED to explore.
"""

from __future__ import annotations

import json
import os
import random
import re
import shutil
from pathlib import Path

import pytest

from simstack.cli import main

REPO = Path(__file__).resolve().parents[1]
COMET = REPO / "missions" / "comet"
SEED = int(os.environ.get("SIMSTACK_FUZZ_SEED", "16"))
N = int(os.environ.get("SIMSTACK_FUZZ_N", "200"))

#: characters that broke line splitting, encodings or numbers before issue 16
ODD = ["\f", "\v", "\x1c", "\x85", "\u2028", "\ufeff", "\x00", "\t", "\r", "\r\n", "é", "…", ",", "#", ":", "(", ")"]
NUMBERS = ["1e308", "-1e308", "1e-300", "nan", "inf", "-inf", "0", "-1", "720", "1e9", "9000", "-0", "1e6", "0.5", "99999999999"]


def mutate(text: str, rng: random.Random) -> str:
    """One to three random edits of the kinds the issue-16 run found harmful."""
    for _ in range(rng.randint(1, 3)):
        lines = text.split("\n")
        i = rng.randrange(len(lines)) if lines else 0
        op = rng.randrange(9)
        if op == 0 and lines:  # delete a line
            del lines[i]
        elif op == 1 and lines:  # duplicate a line
            lines.insert(i, lines[i])
        elif op == 2:  # truncate anywhere
            return text[: rng.randrange(len(text) + 1)]
        elif op == 3 and lines:  # an odd character inside a line (a comment, a number, a name)
            ln = lines[i]
            k = rng.randrange(len(ln) + 1)
            lines[i] = ln[:k] + rng.choice(ODD) + ln[k:]
        elif op == 4 and lines:  # a number replaced by an extreme one
            nums = list(re.finditer(r"-?\d+(\.\d+)?([eE][-+]?\d+)?", lines[i]))
            if nums:
                m = rng.choice(nums)
                lines[i] = lines[i][: m.start()] + rng.choice(NUMBERS) + lines[i][m.end():]
        elif op == 5 and len(lines) > 1:  # two lines swapped
            j = rng.randrange(len(lines))
            lines[i], lines[j] = lines[j], lines[i]
        elif op == 6 and lines:  # a word changed
            words = list(re.finditer(r"[A-Za-z_]+", lines[i]))
            if words:
                m = rng.choice(words)
                lines[i] = lines[i][: m.start()] + m.group(0)[::-1] + lines[i][m.end():]
        elif op == 7:  # a BOM / a CR line end for the whole file
            text = rng.choice(["\ufeff" + text, text.replace("\n", "\r\n"), text.replace("\n", "\r")])
            continue
        else:  # a comment that hides a live line behind a form feed
            lines.insert(i, "# disabled" + rng.choice(["\f", "\x85", "\u2028", "\v"]) + rng.choice(lines or [""]))
        text = "\n".join(lines)
    return text


#: whole-file refusals that have no line to name (everything else about a line must say file:line)
WHOLE_FILE = re.compile(
    r"no such file|is a folder|not UTF-8|needs the start and at least|no .* header|has no rows|missing '# |"
    r"expected a mission of at most|found no such file|neither a simstack DR list|a planned path, not a list|"
    r"expected --|--[a-z-]+: expected|--[a-z-]+ must|--origin|no path|first waypoint of goto_list|"
    r"the list does not say|needs at least 2|made for|no \[|origin out of range|missing table")


def _check(capsys, argv: list[str], what: str, files: tuple[str, ...]) -> tuple[int, str]:
    rc = main(argv)  # a traceback is an exception escaping here: the test fails with it
    cap = capsys.readouterr()
    assert rc in (0, 2) or (rc == 1 and "no path" in cap.err), (what, rc, cap.err[-500:])
    assert "Traceback" not in cap.err, (what, cap.err[-2000:])
    if rc == 0 and "--json" in argv:
        out = cap.out.strip()
        assert "NaN" not in out and "Infinity" not in out, (what, out[:500])
        json.loads(out)
    if rc == 2:
        err = cap.err.strip()
        assert len(err.splitlines()) == 1, (what, err)
        names_line = re.search(r"(" + "|".join(re.escape(f) for f in files) + r"):\d+", err)
        assert names_line or WHOLE_FILE.search(err), (what, err)
    return rc, cap.err.strip()


def _outcomes(results: list[tuple[int, str]]) -> dict[int, int]:
    out: dict[int, int] = {}
    for rc, _ in results:
        out[rc] = out.get(rc, 0) + 1
    return out


def test_fuzz_nsb3_mission(tmp_path, capsys):
    rng = random.Random(SEED)
    mi0 = (COMET / "missions" / "nsb3.mi").read_text()
    mas = {p.name: p.read_text() for p in (COMET / "mafiles").glob("*.ma")}
    results = []
    for k in range(N):
        tree = tmp_path / f"m{k}"
        shutil.copytree(COMET, tree)
        target = rng.choice(["nsb3.mi"] * 3 + ["goto_l10.ma", "yo10.ma", "surfac10.ma"])
        if target == "nsb3.mi":
            (tree / "missions" / "nsb3.mi").write_text(mutate(mi0, rng), encoding="utf-8", errors="surrogatepass")
        else:
            (tree / "mafiles" / target).write_text(mutate(mas[target], rng), encoding="utf-8", errors="surrogatepass")
        argv = ["run", str(tree / "missions" / "nsb3.mi"), "--no-zenoh", "--no-mcap", "--max-hours", "0.01", "--json"]
        results.append(_check(capsys, argv, f"mutant {k} of {target}", ("nsb3.mi", target, *mas)))
        shutil.rmtree(tree)
    counts = _outcomes(results)
    assert counts.get(0, 0) > 10 and counts.get(2, 0) > 10, counts  # the mutants reach both outcomes


SCENARIO = """format = "simstack-scenario-1"
name = "fuzz"
units = "m"
[area]
x_km = [-20.0, 20.0]
y_km = [-20.0, 20.0]
grid_km = 5.0
sectors = 2
[current]
model = "uniform"
u_mps = 0.1
v_mps = -0.05
[tactics]
v_sim_mps = 0.382
v_dr_mps = 0.342
climb_to_m = 2.52
dive_to_m = 102.48
[mission]
start_time_d = 0
start_km = [0.0, 0.0]
goal_km = [10.0, 15.0]
"""


def test_fuzz_scenario_toml(tmp_path, capsys):
    rng = random.Random(SEED + 1)
    results = []
    for k in range(N):
        p = tmp_path / f"s{k}.toml"
        p.write_text(mutate(SCENARIO, rng), encoding="utf-8", errors="surrogatepass")
        results.append(_check(capsys, ["plan", str(p), "--no-write", "--json"], f"mutant {k}", (p.name,)))
    counts = _outcomes(results)
    assert counts.get(0, 0) > 10 and counts.get(2, 0) > 10, counts


DR = """# simstack dr list v1
# start_time_s: 0
# v_dr_mps: 0.342
# v_sim_mps: 0.382
# field: uniform:0.1,0
x_m,y_m,t_s,heading_deg,climb_to_m,dive_to_m
0.0,0.0,0.0,,,
1000.0,0.0,2924.0,90.0,5.0,100.0
1000.0,1000.0,5848.0,0.0,5.0,100.0
"""


def test_fuzz_dr_list_csv(tmp_path, capsys):
    rng = random.Random(SEED + 2)
    results = []
    for k in range(N):
        p = tmp_path / f"dr{k}.csv"
        p.write_text(mutate(DR, rng), encoding="utf-8", errors="surrogatepass")
        results.append(_check(capsys, ["simple-sim", str(p), "--json"], f"mutant {k}", (p.name,)))
    counts = _outcomes(results)
    assert counts.get(0, 0) > 10 and counts.get(2, 0) > 10, counts
