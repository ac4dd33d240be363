"""Run an ensemble's members as Dask tasks and gather them as they finish.

Why Dask distributed: the same code runs on this machine (a
``LocalCluster``: one single-threaded worker process per core, the flight
loop is pure Python and holds the GIL) and on a cluster of many (``--scheduler
tcp://HOST:8786``). The shared plan is scattered to the workers once; every
worker imports and exercises the simulators once when it starts
(:class:`WarmUp`), so a member costs what its flight costs. Results come back
with ``as_completed``: each is written to ``members/`` the moment it arrives
(``--resume`` skips them), a member that raised -- or whose worker died --
is recorded with its error, and the others go on.
"""

from __future__ import annotations

import contextlib
import logging
import os
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Iterator, Sequence, TextIO

from simstack.errors import UserError

from .members import RESULT_FIELDS, SharedPlan, run_one, warm_up
from .store import MemberStore, jsonable


@dataclass
class EnsembleRun:
    """What :func:`run_members` did: the records (inputs + result, by member), and its counts."""

    records: list[dict[str, Any]]
    computed: int
    reused: int
    wall_s: float
    workers: int
    scheduler: str
    failed_members: list[int] = field(default_factory=list)

    @property
    def completed(self) -> int:
        return sum(1 for r in self.records if r["result"].get("error") is None)

    @property
    def failed(self) -> int:
        return len(self.records) - self.completed


try:
    from distributed import WorkerPlugin as _WorkerPluginBase
except ImportError:  # pragma: no cover - distributed is a dependency
    _WorkerPluginBase = object


class WarmUp(_WorkerPluginBase):
    """A worker plugin: the simulators imported and flown for two minutes once per worker process."""

    name = "simstack-ensemble-warm-up"

    def setup(self, worker) -> None:
        worker.simstack_warm = warm_up()


def warm_workers(client: Any):
    """Register :class:`WarmUp` on every worker (present and future) without waiting: returns a future.

    ``.result()`` waits until the present workers are warm. Registering twice is harmless.
    """
    from concurrent.futures import Future, ThreadPoolExecutor

    if client.run_on_scheduler(_has_warm_up):  # already there: new workers get it as they join
        done: Future = Future()
        done.set_result(None)
        return done
    pool = ThreadPoolExecutor(max_workers=1)
    try:
        return pool.submit(client.register_plugin, WarmUp(), name=WarmUp.name)
    finally:
        pool.shutdown(wait=False)


def _has_warm_up(dask_scheduler=None) -> bool:
    return WarmUp.name in getattr(dask_scheduler, "worker_plugins", {})


@contextlib.contextmanager
def dask_client(scheduler: str | None = None, workers: int | None = None) -> Iterator[Any]:
    """A ``distributed.Client``: on ``scheduler`` (an address) if given, else on a fresh LocalCluster.

    LocalCluster: ``workers`` processes (default: the machine's cores), one
    thread each, no dashboard; closed when the block ends.
    """
    from distributed import Client, LocalCluster

    if scheduler:
        try:
            client = Client(scheduler, timeout="20s")
        except (OSError, TimeoutError) as e:
            raise UserError(f"--scheduler {scheduler}: cannot reach the Dask scheduler ({e})") from None
        try:
            yield client
        finally:
            client.close()
        return
    n = int(workers or os.cpu_count() or 1)
    if n < 1:
        raise UserError(f"--workers {workers}: expected a positive number of worker processes")
    cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True, dashboard_address=":0",
                           silence_logs=logging.ERROR)
    try:
        client = Client(cluster)
        try:
            yield client
        finally:
            client.close()
    finally:
        cluster.close()


class ProgressBar:
    """``ensemble [#####.....] 32/64 done, 1 failed, 41 s, ~40 s left`` on stderr (rewritten on a terminal)."""

    def __init__(self, total: int, done: int = 0, stream: TextIO | None = None, enabled: bool = True) -> None:
        self.total, self.done, self.failed = total, done, 0
        self.stream = stream or sys.stderr
        self.enabled = enabled
        self.t0 = time.monotonic()
        self.start_done = done
        self._tty = bool(getattr(self.stream, "isatty", lambda: False)())
        self._last = 0.0

    def update(self, failed: bool = False) -> None:
        self.done += 1
        self.failed += int(failed)
        now = time.monotonic()
        if self._tty or now - self._last >= 2.0 or self.done == self.total:
            self._last = now
            self._write()

    def _write(self) -> None:
        if not self.enabled:
            return
        el = time.monotonic() - self.t0
        new = self.done - self.start_done
        left = (self.total - self.done) * el / new if new else float("nan")
        w = 30
        k = int(w * self.done / max(self.total, 1))
        line = (f"ensemble [{'#' * k}{'.' * (w - k)}] {self.done}/{self.total} done, {self.failed} failed, "
                f"{el:.0f} s" + (f", ~{left:.0f} s left" if new and self.done < self.total else ""))
        self.stream.write(("\r" + line) if self._tty else (line + "\n"))
        if self._tty and self.done == self.total:
            self.stream.write("\n")
        self.stream.flush()


def run_members(client: Any, inputs: Sequence[dict[str, Any]], shared: SharedPlan, store: MemberStore, *,
                resume: bool = False, progress: bool = True, chunk: int = 1,
                task: Callable[..., list[dict[str, Any]]] = run_one,
                on_result: Callable[[dict[str, Any]], None] | None = None,
                say: Callable[[str], None] = lambda msg: None) -> EnsembleRun:
    """Fly every member not already in ``store`` (with ``resume``) on the cluster behind ``client``.

    Members go out in tasks of ``chunk`` (1 for the Glider Simulator; the
    vectorised Simple Simulator flies a chunk at once); ``task(members,
    shared) -> [result, ...]``. Each result is stored the moment its task
    finishes (a file that cannot be written raises
    :class:`simstack.outfiles.OutputWriteError`; the members stored before stay
    complete). Damaged member files are flown again, said in one line to ``say``.
    Returns the records of all members, in member order.
    """
    from distributed import as_completed

    t0 = time.perf_counter()
    records: dict[int, dict[str, Any]] = {}
    todo = []
    for m in inputs:
        rec = store.load(m) if resume else None
        if rec is not None:
            records[int(m["member"])] = rec
        else:
            todo.append(m)
    reused = len(records)
    if store.unusable:
        bad = store.unusable
        say(f"{len(bad)} damaged member file{'s' if len(bad) > 1 else ''} in {store.dir}, flown again: "
            + "; ".join(bad[:3]) + ("; ..." if len(bad) > 3 else ""))
    workers = len(client.scheduler_info().get("workers", {}))
    bar = ProgressBar(len(inputs), done=reused, enabled=progress)
    failed: list[int] = []

    def keep(m: dict[str, Any], res: dict[str, Any]) -> None:
        if res.get("error") is not None:
            failed.append(int(m["member"]))
        store.save(m, res)
        rec = {"inputs": m, "result": res}
        records[int(m["member"])] = rec
        if on_result is not None:
            on_result(rec)
        bar.update(failed=res.get("error") is not None)

    if todo:
        warm_workers(client).result()
        shared_f = client.scatter(shared, broadcast=True, hash=False)
        tag = f"{shared.name}-{os.getpid()}-{time.time_ns()}"
        chunk = max(1, int(chunk))
        groups = [todo[i:i + chunk] for i in range(0, len(todo), chunk)]
        futures = {client.submit(task, g, shared_f, key=f"members-{int(g[0]['member'])}-{tag}", pure=False,
                                 retries=0): g for g in groups}
        for fut in as_completed(futures):
            g = futures[fut]
            try:
                results = fut.result()
            except Exception as e:  # the task raised, or its worker died (KilledWorker)
                results = [{"member": int(m["member"]), **{k: float("nan") for k in RESULT_FIELDS},
                            "error": f"{type(e).__name__}: {e}"} for m in g]
            for m, res in zip(g, results):
                keep(m, res)
            fut.release()
    ordered = [records[k] for k in sorted(records)]
    return EnsembleRun(ordered, computed=len(todo), reused=reused, wall_s=time.perf_counter() - t0, workers=workers,
                       scheduler=str(client.scheduler.address) if getattr(client, "scheduler", None) else "",
                       failed_members=sorted(failed))


def _plan_sha(spec_text: str, shared: Any) -> str:
    import hashlib
    import json

    return hashlib.sha256(json.dumps([spec_text, shared], sort_keys=True, allow_nan=True).encode()).hexdigest()


def load_or_prepare(spec, store: MemberStore, resume: bool, say: Callable[[str], None]) -> SharedPlan:
    """The shared plan: reused from ``plan.json`` with ``resume`` (same spec text), else computed and saved.

    ``plan.json`` holds a checksum of what it says: a damaged or edited file (truncated, wrong types) is
    planned again -- and said so -- rather than flown (planning takes seconds and gives the same plan)."""
    from .members import prepare

    if resume and (store.out / "plan.json").exists():
        d = store.read_json("plan.json")
        ok = isinstance(d, dict) and d.get("sha256") == _plan_sha(d.get("spec_text"), d.get("shared"))
        if not ok:
            say(f"{store.out / 'plan.json'}: damaged (not the plan simstack wrote: truncated, edited or of "
                f"an older version); planned again")
        elif d["spec_text"] == spec.text:
            say(f"plan and DR list reused from {store.out / 'plan.json'}")
            return SharedPlan.from_json(d["shared"])
        else:
            say(f"{store.out / 'plan.json'}: made for another spec (the spec changed since); planned again, "
                f"and members whose inputs changed are flown again")
    shared = prepare(spec, say=say)
    body = jsonable(shared.to_json())  # the checksum is of what plan.json holds
    store.write_json("plan.json", {"spec_text": spec.text, "shared": body, "sha256": _plan_sha(spec.text, body)})
    return shared


def out_dir_for(spec, out: str | None) -> Path:
    return Path(out) if out else Path("logs") / "ensemble" / spec.name
