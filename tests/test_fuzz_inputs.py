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


# ---------------------------------------------------------------------------- current files (issue 23)

CURRENTS = REPO / "tests" / "data" / "currents"
#: the shared files the mutants start from (the small ones: a mutant is written and read in ~0.1 s)
CURRENT_SOURCES = [
    CURRENTS / "hycom_glby0.08_expt93.0_2019030712_t003_uv3z_capehatteras.nc",  # netCDF-3, int16 packed, 3-D
    CURRENTS / "hycom_gom_surface_hourly_20201101-05.nc4",  # 97 hourly times
    CURRENTS / "hfradar_maracoos_6km_oi_20220221T12.nc",  # u/v float with scale_factor
    CURRENTS / "hfradar_maracoos_6km_oi_20190101_hourly" / "RU_MARA_20190101T000000Z.nc",  # cm/s
    CURRENTS / "cmems_glo12_anfc_2024-01_coarsened1deg_5day_global_extract.nc",  # int64 time, 6 times
]
N_CURRENTS = int(os.environ.get("SIMSTACK_FUZZ_N_CURRENTS", "60"))
#: velocity / axis units and time units that read wrong or not at all
SPEED_UNITS = ["knots", "", "m s-1", "cm/s", "mm/s", "m/s/s", "degrees", "1"]
AXIS_UNITS = {"lat": ["degrees_west", "radians", "", "m"], "time": [
    "hours since", "fortnights since 2000-01-01", "hours since yesterday", "", "hours after 2000-01-01",
    "days since 1-1-1", "seconds since 9999-12-31", "hours since 2000-13-45", "days since 2000-01-01 00:00:00 +05:00"],
    "depth": ["feet", "km", "", "fathoms"]}


def _read_nc(path: Path) -> dict:
    """A NetCDF file as plain data, raw (packed ints, fill values and attributes as stored)."""
    import netCDF4
    import numpy as np

    with netCDF4.Dataset(path) as d:
        d.set_auto_maskandscale(False)
        return {"dims": {n: len(x) for n, x in d.dimensions.items()},
                "vars": {n: {"dtype": v.dtype, "dims": list(v.dimensions),
                             "attrs": {k: v.getncattr(k) for k in v.ncattrs()},
                             "data": np.array(v[...])} for n, v in d.variables.items()}}


def _write_nc(spec: dict, path: Path) -> None:
    """``spec`` as a NetCDF-4 file; a variable whose data is None (or no longer fits its dims) is left
    unwritten -- sparse, as a file declaring gigabytes in kilobytes is."""
    import netCDF4
    import numpy as np

    with netCDF4.Dataset(path, "w") as d:
        for n, size in spec["dims"].items():
            d.createDimension(n, size)
        for n, v in spec["vars"].items():
            attrs = dict(v["attrs"])
            fill = attrs.pop("_FillValue", None)
            try:
                out = d.createVariable(n, v["dtype"], tuple(v["dims"]), fill_value=fill)
            except (TypeError, ValueError, OverflowError):  # a fill value the dtype cannot hold: none
                out = d.createVariable(n, v["dtype"], tuple(v["dims"]))
            out.set_auto_maskandscale(False)
            for k, a in attrs.items():
                out.setncattr(k, a)
            data = v["data"]
            shape = tuple(spec["dims"][x] for x in v["dims"])
            if data is not None and np.shape(data) == shape:
                out[...] = data


def _roles(spec: dict) -> dict:
    """name of the lat, lon, time, depth and velocity variables of a spec (as the shared files spell them)."""
    names = spec["vars"]
    pick = lambda *c: next((n for n in c if n in names), None)  # noqa: E731
    return {"lat": pick("lat", "latitude"), "lon": pick("lon", "longitude"), "time": pick("time"),
            "depth": pick("depth", "z") if pick("depth", "z") and names[pick("depth", "z")]["dims"] else None,
            "u": pick("water_u", "uo", "u"), "v": pick("water_v", "vo", "v")}


def mutate_current(spec: dict, rng: random.Random) -> list[str]:
    """One to three edits of the kinds the issue-23 run found harmful; returns what was done (for a failure)."""
    import numpy as np

    done = []
    for _ in range(rng.randint(1, 3)):
        roles = _roles(spec)
        axes = [roles[k] for k in ("lat", "lon", "time", "depth") if roles[k] and roles[k] in spec["vars"]]
        vel = [roles[k] for k in ("u", "v") if roles[k] and roles[k] in spec["vars"]]
        op = rng.randrange(13)
        if op <= 3 and axes:  # an axis made constant, reversed, non-finite, shuffled or with a repeat
            n = rng.choice(axes)
            a = np.array(spec["vars"][n]["data"])
            if a.size < 2:
                continue
            how = rng.choice(["constant", "reversed", "nan", "shuffled", "repeat"])
            if how == "constant":
                a[:] = a.flat[0]
            elif how == "reversed":
                a = a[::-1].copy()
            elif how == "nan":
                a.flat[rng.randrange(a.size)] = np.nan if a.dtype.kind == "f" else np.iinfo(a.dtype).max
            elif how == "shuffled":
                np.random.default_rng(rng.randrange(2**32)).shuffle(a)
            else:
                k = rng.randrange(a.size - 1)
                a.flat[k + 1] = a.flat[k]
            spec["vars"][n]["data"] = a
            done.append(f"{n} {how}")
        elif op == 4 and vel:  # velocity units changed or removed
            n = rng.choice(vel)
            u = rng.choice(SPEED_UNITS + [None])
            spec["vars"][n]["attrs"].pop("units", None) if u is None else spec["vars"][n]["attrs"].update(units=u)
            done.append(f"{n} units {u!r}")
        elif op == 5 and axes:  # an axis's units changed or removed, a calendar we cannot do
            n = rng.choice(axes)
            kind = next(k for k in ("lat", "lon", "time", "depth") if roles[k] == n)
            choices = AXIS_UNITS.get(kind, AXIS_UNITS["lat"])
            u = rng.choice(choices + [None])
            attrs = spec["vars"][n]["attrs"]
            attrs.pop("units", None) if u is None else attrs.update(units=u)
            if kind == "time" and rng.random() < 0.3:
                attrs["calendar"] = rng.choice(["noleap", "360_day", "julian", "all_leap"])
            done.append(f"{n} units {u!r}")
        elif op == 6:  # a fill value that is also data (velocity), or an axis's own first value
            n = rng.choice(vel + axes) if vel + axes else None
            if n is None:
                continue
            a = np.asarray(spec["vars"][n]["data"])
            spec["vars"][n]["attrs"]["_FillValue"] = a.dtype.type(rng.choice(list(a.flat[:: max(a.size // 7, 1)])))
            done.append(f"{n} _FillValue")
        elif op == 7:  # declared sizes far over any budget (4 GiB and more), the data left unwritten
            if not vel:
                continue
            dims = spec["vars"][vel[0]]["dims"]
            d = rng.choice(dims)
            now = 16 * int(np.prod([spec["dims"][x] for x in dims]))
            grow = int(np.ceil(rng.choice([4, 40, 4000]) * 2**30 / now))
            spec["dims"][d] *= grow
            size = spec["dims"][d]
            for n, v in spec["vars"].items():  # the coordinate along it rewritten (plausibly) or left unwritten
                if v["dims"] == [d] and size <= 2_000_000 and rng.random() < 0.8:  # a file of at most 16 MB
                    a = np.asarray(v["data"], dtype=float)
                    a = a[np.isfinite(a)] if np.isfinite(a).any() else np.zeros(1)
                    lo, hi = float(np.min(a)), float(np.max(a))
                    with np.errstate(invalid="ignore"):  # a range an integer axis cannot hold: garbage, as wanted
                        v["data"] = np.linspace(lo, hi if hi > lo else lo + 1.0, size).astype(v["dtype"])
            done.append(f"dim {d} x {grow}")
        elif op == 8 and roles["time"] in spec["vars"]:  # times shuffled, duplicated, garbled, huge
            n = roles["time"]
            a = np.array(spec["vars"][n]["data"])
            how = rng.choice(["duplicated", "shuffled", "huge", "negative", "units"])
            if how == "duplicated" and a.size > 1:
                a[a.size // 2:] = a[: a.size - a.size // 2]
            elif how == "shuffled" and a.size > 2:
                a = a[np.random.default_rng(rng.randrange(2**32)).permutation(a.size)]
            elif how == "huge":
                a = (a * 1e17).astype(a.dtype) if a.dtype.kind == "f" else np.full_like(a, np.iinfo(a.dtype).max)
            elif how == "negative":
                a = -a
            else:
                spec["vars"][n]["attrs"]["units"] = rng.choice(AXIS_UNITS["time"])
            spec["vars"][n]["data"] = a
            done.append(f"{n} {how}")
        elif op == 9:  # a variable dropped
            n = rng.choice([x for x in (roles["lat"], roles["lon"], roles["time"], roles["depth"], *vel) if x])
            del spec["vars"][n]
            done.append(f"{n} dropped")
        elif op == 10:  # a variable renamed (its dimension keeps the old name)
            n = rng.choice([x for x in (roles["lat"], roles["lon"], roles["time"], *vel) if x])
            spec["vars"][n + "_" + rng.choice(["x", "old", "2"])] = spec["vars"].pop(n)
            done.append(f"{n} renamed")
        elif op == 11 and roles["lat"] and roles["lon"] and len(spec["vars"][roles["lat"]]["dims"]) == 1 \
                and len(spec["vars"][roles["lon"]]["dims"]) == 1 and \
                spec["vars"][roles["lat"]]["data"].size * spec["vars"][roles["lon"]]["data"].size <= 4000:
            # 1-D lat/lon as a 2-D grid, sheared or not (small grids only: the resampling's triangulation of
            # the 36,652 HF-radar nodes takes 20-90 s on a loaded machine)
            la, lo = spec["vars"].pop(roles["lat"]), spec["vars"].pop(roles["lon"])
            LO, LA = np.meshgrid(np.asarray(lo["data"], dtype=float), np.asarray(la["data"], dtype=float))
            shear = rng.choice([0.0, 0.0, 0.2, -0.5, 1e-9])
            LO = LO + shear * (LA - np.nanmean(LA))
            dims = la["dims"] + lo["dims"]
            for n, a, sn, units in (("nav_lat", LA, "latitude", "degrees_north"),
                                    ("nav_lon", LO, "longitude", "degrees_east")):
                spec["vars"][n] = {"dtype": np.dtype("f8"), "dims": list(dims), "data": a,
                                   "attrs": {"standard_name": sn, "units": units}}
            done.append(f"lat/lon as 2-D, shear {shear}")
        elif vel:  # packing and values: scale_factor garbled, a block of extreme values
            n = rng.choice(vel)
            v = spec["vars"][n]
            if rng.random() < 0.5:
                v["attrs"]["scale_factor"] = np.float32(rng.choice([1e30, 0.0, -1.0, float("nan"), 100.0]))
                done.append(f"{n} scale_factor {v['attrs']['scale_factor']}")
            else:
                a = np.array(v["data"])
                a.flat[: max(a.size // 5, 1)] = np.finfo(a.dtype).max if a.dtype.kind == "f" else np.iinfo(a.dtype).max
                v["data"] = a
                done.append(f"{n} extreme block")
    return done


def _plan_run_argv(src: Path) -> tuple[list[str], list[str]]:
    """``plan --field`` and ``run --field`` arguments that succeed (or find no path) on the unmutated file:
    a start and goal on water nodes near the middle, at the file's first time, on a ~40 x 40 grid."""
    import numpy as np

    from simstack.ocean import open_currents

    g = open_currents(src)
    jj, ii = np.nonzero(g.water)
    mid = np.argmin((jj - len(g.lat_deg) / 2) ** 2 + (ii - len(g.lon_deg) / 2) ** 2)
    j, i = int(jj[mid]), int(ii[mid])
    far = np.argmin(np.abs(jj - j - 3) + np.abs(ii - i - 3))
    x0, x1, y0, y1 = g.bounds_xy_m
    grid_km = max(x1 - x0, y1 - y0) / 40.0 / 1000.0
    when = str(g.datetime(g.t_s[0])) + "Z"
    plan = ["plan", "--start", f"{g.lat_deg[j]},{g.lon_deg[i]}", "--goal", f"{g.lat_deg[jj[far]]},{g.lon_deg[ii[far]]}",
            "--start-time", when, "--grid-km", repr(grid_km), "--sectors", "1", "--no-smooth", "--no-write", "--json"]
    run = ["run", str(COMET / "missions" / "nsb3.mi"), "--no-zenoh", "--no-mcap", "--max-hours", "0.01", "--json"]
    return plan, run


def _check_current(capsys, argv: list[str], what: str, name: str) -> tuple[int, str]:
    rc = main(argv)  # a traceback is an exception escaping here: the test fails with it
    cap = capsys.readouterr()
    assert "Traceback" not in cap.err, (what, cap.err[-2000:])
    assert rc in (0, 2) or (rc == 1 and "no path" in cap.err), (what, rc, cap.err[-500:])
    if rc == 0 and "--json" in argv:  # strict JSON: a NaN or Infinity number is refused (the text "NaN" is not)
        json.loads(cap.out, parse_constant=lambda c: pytest.fail(f"{what}: {c} in the JSON output"))
    if rc == 2:
        err = cap.err.strip()
        assert len(err.splitlines()) == 1 and name in err, (what, err)  # one line, naming the mutant file
    return rc, cap.err.strip()


def test_fuzz_current_files(tmp_path, capsys):
    """Seeded mutants of the shared current files (axes, units, fills, sizes, times, variables) through
    ``simstack currents``, and every fourth through ``plan --field`` and ``run --field``: exit 0 or 2
    (1 for no path), one error line naming the file, never a traceback -- under an address-space cap,
    so a declared size that got past the checks fails here as a MemoryError instead of swapping."""
    from test_current_file_checks import address_space_cap

    rng = random.Random(SEED + 3)
    sources = {p: _read_nc(p) for p in CURRENT_SOURCES}
    argvs = {p: _plan_run_argv(p) for p in CURRENT_SOURCES}
    results = []
    with address_space_cap():
        for k in range(N_CURRENTS):
            src = rng.choice(CURRENT_SOURCES)
            spec = {"dims": dict(sources[src]["dims"]),
                    "vars": {n: {**v, "attrs": dict(v["attrs"])} for n, v in sources[src]["vars"].items()}}
            done = mutate_current(spec, rng)
            path = tmp_path / f"m{k}{src.suffix}"
            _write_nc(spec, path)
            what = f"mutant {k} of {src.name}: {'; '.join(done)}"
            results.append(_check_current(capsys, ["currents", str(path), "--json"], what, path.name))
            if k % 4 == 0:
                plan, run = argvs[src]
                _check_current(capsys, plan + ["--field", str(path)], what + " (plan)", path.name)
                _check_current(capsys, run + ["--field", str(path)], what + " (run)", path.name)
            path.unlink()
    counts = _outcomes(results)
    assert counts.get(0, 0) >= 5 and counts.get(2, 0) >= N_CURRENTS // 3, counts  # both outcomes reached
