"""``simstack ensemble SPEC.toml``: many gliders flying one plan through many possible oceans.

The plan and the DR waypoint list are made once, on the forecast (the
scenario's current); every member then flies that list -- in the Glider
Simulator, or the Simple Simulator -- through its own truth: the forecast
perturbed by the member's seed, with its own departure time, start position,
vehicle parameters and current correction, as the spec says. Members run as
tasks on a Dask cluster (a LocalCluster of one process per core unless
``--scheduler`` names one); each result is kept under ``OUT/members/`` as it
arrives, so ``--resume`` after an interruption flies only what is missing
(a damaged member file or plan is made again, and said so). The output
folder is proved writable before the cluster starts (exit 2); a write that
fails later (a full disk) ends the run with exit 1, naming the file and how
many members are complete on disk.
The Dataset (``OUT/ensemble.nc``) holds per member the inputs, the true and
dead-reckoned end positions, arrival time, DR error, surfacings and any
error; ``OUT/arrival_map.png`` and ``OUT/spread.png`` show where they ended.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import sys
import time
from pathlib import Path

from simstack.errors import UserError


def register(sub) -> None:
    from simstack.limits import BATCH_MEMBERS, MEMBERS, PERTURBATION_SCALE, WORKERS, arg

    p = sub.add_parser(
        "ensemble",
        help="an ensemble / Monte Carlo of one plan on Dask: perturbed forecast, departure, start, vehicle",
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("spec", metavar="SPEC.toml", help="ensemble spec (e.g. missions/ensemble_table11.toml)")
    p.add_argument("--members", type=arg(MEMBERS, integer=True), metavar="N", help="number of members (default: the spec's)")
    p.add_argument("--workers", type=arg(WORKERS, integer=True), metavar="W", help="LocalCluster worker processes (default: the cores)")
    p.add_argument("--scheduler", metavar="ADDRESS", help="an existing Dask scheduler (tcp://HOST:8786) instead")
    p.add_argument("--out", metavar="DIR", help="output directory (default logs/ensemble/<name>)")
    p.add_argument("--resume", action="store_true", help="keep the members already in DIR/members, fly the rest")
    p.add_argument("--format", choices=("netcdf", "zarr"), default="netcdf", help="Dataset format (default netcdf)")
    p.add_argument("--vectorised", action="store_true",
                   help="Simple Simulator only: fly the members in numpy batches (for thousands of members)")
    p.add_argument("--batch", type=arg(BATCH_MEMBERS, integer=True), default=256, metavar="M", help="largest number of members per vectorised task (default 256; fewer so every worker gets one)")
    p.add_argument("--perturbation-scale", type=arg(PERTURBATION_SCALE), default=1.0, metavar="F",
                   help="multiply the spec's forecast perturbation by F (default 1)")
    p.add_argument("--no-figures", action="store_true", help="skip the PNG figures")
    p.add_argument("--json", action="store_true",
                   help='print {"members","completed","failed","wall_s","glider_hours","dataset"} as one JSON line')
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    import dataclasses

    from simstack.outfiles import OutputWriteError, check_output_dir, writing

    from .runner import out_dir_for
    from .spec import load_spec
    from .store import MemberStore

    def say(msg: str) -> None:
        print(f"ensemble: {msg}", file=sys.stderr if args.json else sys.stdout, flush=True)

    t0 = time.perf_counter()
    spec = load_spec(args.spec)
    if args.vectorised and spec.simulator != "simple":
        raise UserError(f"{args.spec}: --vectorised flies the Simple Simulator; the spec says simulator = "
                        f"\"{spec.simulator}\"")
    if args.perturbation_scale != 1.0:
        spec = dataclasses.replace(spec, forecast=spec.forecast.scaled(args.perturbation_scale),
                                   text=spec.text + f"\n# --perturbation-scale {args.perturbation_scale!r}\n")
    n = args.members or spec.members
    out = out_dir_for(spec, args.out)
    check_output_dir(out, "--out")  # before the cluster starts or anything flies: exit 2
    store = MemberStore(out)
    study = hashlib.sha1((spec.text + spec.scenario.read_text(encoding="utf-8")).encode()).hexdigest()[:12]
    inputs = [{**m, "study": study} for m in spec.member_inputs(n)]
    try:
        with writing(out / "spec.toml") as p:
            p.write_text(spec.text, encoding="utf-8")
        return _fly_and_write(args, spec, n, inputs, store, out, say, t0)
    except OutputWriteError as e:  # a full disk, a read-only file system: the members on disk stay usable
        kept = store.kept(inputs)
        print(f"simstack ensemble: {e}; kept in {store.dir}: {kept} of {n} members complete; once the folder "
              f"can be written, the same command with --resume flies only the other {n - kept} and writes the "
              f"Dataset", file=sys.stderr, flush=True)
        return 1


def _fly_and_write(args: argparse.Namespace, spec, n: int, inputs: list, store, out: Path, say, t0: float) -> int:
    """Fly the members not on disk, then write the Dataset and figures (OutputWriteError if a file cannot be)."""
    from simstack.outfiles import writing

    from .dataset import build_dataset, write_dataset
    from .members import run_batch, run_one
    from .runner import dask_client, load_or_prepare, run_members, warm_workers

    with dask_client(args.scheduler, args.workers) as client:
        warming = warm_workers(client)  # the workers warm up while this process plans
        shared = load_or_prepare(spec, store, args.resume, say)
        warming.result()
        nw = len(client.scheduler_info().get("workers", {}))
        say(f"{n} members ({spec.simulator} simulator{', vectorised' if args.vectorised else ''}) on "
            f"{nw} Dask workers" + (f" at {args.scheduler}" if args.scheduler else " (LocalCluster)"))
        run = run_members(client, inputs, shared, store, resume=args.resume, progress=True, say=say,
                          chunk=min(args.batch, -(-n // max(nw, 1))) if args.vectorised else 1, task=run_batch if args.vectorised else run_one)
    ds = build_dataset(run.records, shared, spec_text=spec.text, arrival_radius_m=spec.arrival_radius_m,
                       attrs={"workers": run.workers, "computed": run.computed, "reused": run.reused,
                              "wall_s": run.wall_s, "vectorised": int(args.vectorised)})
    path = out / ("ensemble.zarr" if args.format == "zarr" else "ensemble.nc")
    with writing(path):
        write_dataset(ds, path)
    figures = []
    if not args.no_figures:
        from .figures import plot_arrival_map, plot_spread

        for f, plot in (("arrival_map.png", plot_arrival_map), ("spread.png", plot_spread)):
            with writing(out / f, discard=(out / f,)):
                figures.append(str(plot(ds, out / f)))
    a = ds.attrs
    glider_hours = float(a.get("summary_glider_hours", 0.0))
    wall = time.perf_counter() - t0
    say(f"{run.completed} completed, {run.failed} failed ({run.computed} flown, {run.reused} reused); "
        f"{glider_hours:.1f} glider-hours in {run.wall_s:.1f} s on the cluster; Dataset {path}")
    if run.completed:
        say(f"end spread {a['summary_end_spread_m']:.0f} m rms, mean distance to the goal "
            f"{a['summary_goal_error_mean_m']:.0f} m, P(arrive within {spec.arrival_radius_m / 1000:g} km) "
            f"{a['summary_arrival_probability']:.2f}")
    for i in run.failed_members[:5]:
        say(f"member {i} failed: {run.records[[r['inputs']['member'] for r in run.records].index(i)]['result']['error']}")
    if args.json:
        print(json.dumps({"members": n, "completed": run.completed, "failed": run.failed, "wall_s": wall,
                          "glider_hours": glider_hours, "dataset": str(path), "computed": run.computed,
                          "reused": run.reused, "workers": run.workers, "figures": figures}))
    return 0 if run.completed else 1
