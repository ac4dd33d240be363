"""``simstack experiments``: the paper's section VI in one command, with a report.

    simstack experiments all                 # Tables IX-XII, figures, logs/experiments/report.md
    simstack experiments table12 --json      # Table XII rows as JSON on stdout
    simstack experiments all --quick         # reduced run (CI): fewer start points, coarser tolerances

Progress goes to stderr, one line per step; tables (or JSON) to stdout; the
report and the PNG figures to ``--out`` (default ``logs/experiments/``).
"""

from __future__ import annotations

import argparse
import json
import math
import shlex
import sys
import time
from pathlib import Path
from typing import Any

from simstack.errors import UserError
from simstack.experiments.progress import Progress
from simstack.experiments.report import write_report
from simstack.experiments.tables import TableResult, render_text

TABLES = ("table9", "table10", "table11", "table12")
CHOICES = TABLES + ("all",)


def _jsonable(v: Any) -> Any:
    """Records as strict JSON: non-finite floats become null."""
    if isinstance(v, float):
        return v if math.isfinite(v) else None
    if isinstance(v, dict):
        return {k: _jsonable(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [_jsonable(x) for x in v]
    if hasattr(v, "item"):  # numpy scalar
        return _jsonable(v.item())
    return v


def run_experiments(which: str, *, out_dir: Path, missions_dir: Path, quick: bool, progress: Progress,
                    figures: bool = True) -> list[TableResult]:
    """Compute the chosen tables (Tables IX and X share one run), draw the figures."""
    wanted = TABLES if which == "all" else (which,)
    results: list[TableResult] = []
    if {"table9", "table10"} & set(wanted):
        from simstack.experiments import table9 as t9

        cfg = t9.Table9Config.quick() if quick else t9.Table9Config()
        t = time.perf_counter()
        runs = t9.run(missions_dir, cfg, progress)
        el = time.perf_counter() - t
        fig = t9.figure(runs, out_dir) if figures else None
        if "table9" in wanted:
            r = t9.table9(runs, cfg)
            r.elapsed_s = el
            if fig:
                r.figures.append(fig)
            results.append(r)
        if "table10" in wanted:
            r = t9.table10(runs, cfg)
            r.elapsed_s = el
            results.append(r)
    if {"table11", "table12"} & set(wanted):
        from simstack.experiments import table12 as t12, table12_report as t12r

        cfg12 = t12.Table12Config.quick() if quick else t12.Table12Config()
        t = time.perf_counter()
        run12 = t12.run(missions_dir, out_dir, cfg12, progress, only_plan="table12" not in wanted)
        el = time.perf_counter() - t
        if "table11" in wanted:
            r = t12r.table11(run12)
            r.elapsed_s = run12.plan_elapsed_s
            results.append(r)
        if "table12" in wanted:
            r = t12r.table12(run12, cfg12)
            r.elapsed_s = el
            if figures:
                r.figures.extend(t12r.figures(run12, out_dir))
            results.append(r)
    order = {k: i for i, k in enumerate(TABLES)}
    results.sort(key=lambda r: order.get(r.key, 99))
    return results


def _count_steps(which: str, quick: bool) -> int:
    """Progress steps of a run: one per start point, plan, list, tactical measurement and glider run."""
    from simstack.experiments import table9 as t9
    from simstack.experiments import table12 as t12

    wanted = set(TABLES if which == "all" else (which,))
    n = 0
    if wanted & {"table9", "table10"}:
        n += len((t9.Table9Config.quick() if quick else t9.Table9Config()).start_points)
    if wanted & {"table11", "table12"}:
        n += 1
    if "table12" in wanted:
        c = t12.Table12Config.quick() if quick else t12.Table12Config()
        n += len(c.paths) * len(c.methods) + 1 + len(c.glider_runs) + int(c.diagnostics)
    return n


def _handler(args: argparse.Namespace) -> int:
    out_dir = Path(args.out)
    from simstack.experiments.scenarios import default_missions_dir  # loads the planner: not for --help

    missions_dir = Path(args.missions) if args.missions else default_missions_dir()
    if not missions_dir.is_dir():
        raise UserError(f"missions folder {missions_dir} not found (pass --missions DIR with table9_sp*.toml)")
    try:
        out_dir.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        raise UserError(f"cannot create output folder {out_dir}: {e.strerror}") from None
    steps = _count_steps(args.table, args.quick)
    progress = Progress(steps, enabled=not args.no_progress)
    results = run_experiments(args.table, out_dir=out_dir, missions_dir=missions_dir, quick=args.quick,
                              progress=progress, figures=not args.no_figures)
    progress.close()
    command = "simstack experiments " + " ".join(shlex.quote(a) for a in sys.argv[2:]) \
        if len(sys.argv) > 1 and sys.argv[1] == "experiments" else f"simstack experiments {args.table}"
    report = write_report(results, out_dir, command=command, quick=args.quick)
    if args.json:
        if args.table == "all":
            payload: Any = {r.key: r.records for r in results}
        else:
            payload = results[0].records if results else []
        print(json.dumps(_jsonable(payload), indent=2))
    else:
        for r in results:
            print(render_text(r))
            print()
        print(f"report: {report}")
    print(f"experiments: report written to {report}", file=sys.stderr)
    failed = [m for r in results for m in r.missing]
    return 1 if failed else 0


def register(sub) -> None:
    p = sub.add_parser(
        "experiments",
        help="reproduce the paper's section VI (Tables IX-XII, Figs 4-8) with a report",
        description="Reproduce Tables IX, X, XI and XII of Eichhorn, Woithe & Kremer next to the paper's "
                    "values, draw the figures and write a Markdown report.",
    )
    p.add_argument("table", nargs="?", default="all", choices=CHOICES,
                   help="which table (table9 and table10 share one run; table12 includes the plan of table11)")
    p.add_argument("--json", action="store_true", help="print the rows as JSON instead of tables")
    p.add_argument("--out", default="logs/experiments", metavar="DIR",
                   help="folder for report.md, figures and mission files (default logs/experiments)")
    p.add_argument("--quick", action="store_true",
                   help="reduced run: fewer start points, coarser tolerances, shorter glider run (for CI)")
    p.add_argument("--missions", metavar="DIR", help="folder with the scenario files (default: the repository's missions/)")
    p.add_argument("--no-figures", action="store_true", help="skip the PNG figures")
    p.add_argument("--no-progress", action="store_true", help="no progress lines on stderr")
    p.set_defaults(func=_handler)
