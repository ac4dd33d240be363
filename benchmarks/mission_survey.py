"""Survey: every real mission in tests/data/missions/ flown as a user would fly it.

Each ``.mi`` (``autoexec.mi`` files are glider configuration, not missions:
listed, not flown) is run with ``simstack run FILE --json --max-hours H`` in
a fresh process -- the user's own path through the command line, nothing
wired specially -- and the table says what happened: the exit code and the
end reason (or the one-line error), the mission hours flown, the behaviours
the file uses and the sensors it sets that the simulator keeps but does not
model.

Run: ``python benchmarks/mission_survey.py [--max-hours 24] [--out docs/missions.md]``
(prints the table; ``--out`` also writes it as Markdown).
"""

from __future__ import annotations

import argparse
import json
import re
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
DATA = ROOT / "tests" / "data" / "missions"
_BEH = re.compile(r"^\s*behavior\s*:\s*(\S+)", re.IGNORECASE | re.MULTILINE)


def missions(root: Path = DATA) -> list[Path]:
    """Every .mi under ``root`` (case-insensitive suffix), sorted by path."""
    return sorted(p for p in root.rglob("*") if p.is_file() and p.suffix.lower() == ".mi")


def behaviours(path: Path) -> list[str]:
    """The ``behavior:`` names the file uses, in order, each once (lower case)."""
    text = path.read_bytes().decode("latin-1")
    return list(dict.fromkeys(m.group(1).lower() for m in _BEH.finditer(text)))


def fly(path: Path, max_hours: float) -> dict:
    """Run one mission through the CLI; returns exit code, summary or error, wall time."""
    t0 = time.perf_counter()
    p = subprocess.run([sys.executable, "-m", "simstack", "run", str(path), "--json", "--max-hours", str(max_hours)],
                       capture_output=True, text=True, cwd=ROOT)
    out: dict = {"rc": p.returncode, "wall_s": time.perf_counter() - t0}
    if p.returncode == 0:
        try:
            out["summary"] = json.loads(p.stdout.strip().splitlines()[-1])
        except (ValueError, IndexError):
            out["error"] = "no JSON summary: " + p.stdout[-200:]
    else:
        lines = [ln for ln in p.stderr.strip().split("\n") if ln.strip()]
        out["error"] = lines[-1] if lines else f"exit {p.returncode}"
    return out


def row(path: Path, max_hours: float) -> dict:
    rel = path.relative_to(DATA).as_posix()
    r = {"mission": rel, "behaviours": behaviours(path)}
    if path.name.lower() == "autoexec.mi" or path.name.lower().endswith("_autoexec.mi"):
        r.update(outcome="autoexec (glider configuration; use --autoexec)", hours=None, not_modelled=[], rc=None)
        return r
    res = fly(path, max_hours)
    r["rc"] = res["rc"]
    if "summary" in res:
        s = res["summary"]
        reason = s.get("end_reason") or ""
        if s.get("abort") and s["abort"] != reason:
            reason = f"abort {s['abort']}, then {reason}"
        r.update(outcome=f"exit 0: {reason}", hours=s.get("mission_hours"), not_modelled=s.get("not_modelled", []))
    else:
        msg = res.get("error", "")
        msg = msg.replace(str(DATA) + "/", "")
        r.update(outcome=f"exit {res['rc']}: {msg}", hours=None, not_modelled=[])
    return r


NOTES = """## Reading the outcomes

- **exit 0: max_mission_s reached**: the mission flies on, as on a glider, for the whole survey window
  (its surfacings, waypoints and yos run their course).
- **exit 0: MS_ABORT_...**: the mission's own `abend` ends it, as it would on the glider; the glider
  climbs and the run ends at the surface after a fix. Where the abort is followed by *max_mission_s
  reached*, the glider is on the seafloor of the default 1000 m of water (missions written for 1000 m
  gliders, or MIT-LL's backseat yos whose depths are 1e6 m until a backseat driver sets them) and
  comet's +-233 cc pump cannot lift it from there: a real glider would drop its ballast weight, which
  the vehicle model has no way to do. `--water-depth` gives such a mission the water it was written for.
- **no behaviour to fly**: a mission that only sets sensors (MIT-LL's `initbuzz.mi`, `bsdinit.mi`):
  the glider applies the settings and the mission is done at once.
- **exit 2: args_from_file ... found no such file**: the repository never held that mafile; the mission
  cannot run on any glider and is refused at its `args_from_file` line.
- `autoexec.mi` files are a glider's configuration, not missions: `simstack run MISSION --autoexec FILE`.
- *Sensors set, not modelled*: names a real glider knows (in `simstack/control/data/sensors_seen.csv`)
  that simstack keeps, logs in the Dinkum files holding their value, and lists once in the summary
  (`"not_modelled"` in `--json`).
"""


def markdown(rows: list[dict], max_hours: float) -> str:
    ok = sum(1 for r in rows if r["rc"] == 0)
    flown = sum(1 for r in rows if r["rc"] is not None)
    lines = [
        "# Real missions in the Glider Simulator",
        "",
        f"Every `.mi` in `tests/data/missions/` (four public repositories, licences in its README) flown with "
        f"`simstack run FILE --json --max-hours {max_hours:g}`; made by `python benchmarks/mission_survey.py "
        f"--out docs/missions.md`. **{ok} of {flown} missions run** (exit 0); the others are refused with the "
        f"file and line of what cannot be flown.",
        "",
        "| mission | outcome | hours | behaviours | sensors set, not modelled |",
        "|---|---|---:|---|---|",
    ]
    for r in rows:
        h = "" if r["hours"] is None else f"{r['hours']:.2f}"
        nm = ", ".join(r["not_modelled"]) if r["not_modelled"] else ""
        out = r["outcome"].replace("|", "\\|")
        lines.append(f"| `{r['mission']}` | {out} | {h} | {', '.join(r['behaviours'])} | {nm} |")
    return "\n".join(lines) + "\n\n" + NOTES


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--max-hours", type=float, default=24.0)
    ap.add_argument("--out", default=None, help="also write the Markdown table here")
    ap.add_argument("--only", default=None, help="substring: fly only missions whose path contains it")
    a = ap.parse_args()
    rows = []
    for p in missions():
        if a.only and a.only not in p.as_posix():
            continue
        r = row(p, a.max_hours)
        rows.append(r)
        h = "" if r["hours"] is None else f"{r['hours']:.2f} h"
        print(f"{r['mission']:<95} {h:>8}  {r['outcome'][:160]}", flush=True)
    md = markdown(rows, a.max_hours)
    if a.out:
        Path(a.out).write_text(md, encoding="utf-8")
        print(f"wrote {a.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
