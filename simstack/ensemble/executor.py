"""Where ``simstack serve`` flies a run: a local worker process, or a task on a Dask cluster.

``simstack serve`` starts each run as ``python -m simstack.telemetry.serve_worker``
and talks to it through a pipe: one JSON job line in, JSON lines (progress,
result) out, ``cancel`` in. With ``--scheduler ADDRESS`` the same worker runs
as a task on the Dask cluster that also flies ensembles (one engine for one
machine and for many): :class:`DaskExecutor` submits the task, and the
:class:`DaskRun` it returns behaves like the ``subprocess.Popen`` the service
already handles -- ``stdout`` yields the worker's lines (carried back through
a ``distributed.Queue``), ``stdin.write(b"cancel\\n")`` sets a
``distributed.Event`` the task watches, ``wait`` and ``kill`` act on the
task. The task itself starts the unchanged worker in a fresh interpreter on
its Dask worker, so no Zenoh session ever lives in a long-lived Dask process.

The run's telemetry goes to the service's Zenoh endpoint: for Dask workers
on other machines the service must listen on an address they can reach
(``--listen tcp/0.0.0.0:7447``, and firewall rules that allow it).
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import threading
import uuid
from pathlib import Path
from typing import Any, Iterator

from simstack.errors import UserError

_END = "__simstack_run_end__"


def fly_serve_job(job: dict[str, Any], queue_name: str, cancel_name: str) -> int:
    """The Dask task: the serve worker in a fresh interpreter, its lines relayed, its cancel forwarded."""
    from distributed import Event, Queue

    q, cancel = Queue(queue_name), Event(cancel_name)
    env = dict(os.environ)
    pkg_root = str(Path(__file__).resolve().parents[2])
    env["PYTHONPATH"] = pkg_root + (os.pathsep + env["PYTHONPATH"] if env.get("PYTHONPATH") else "")
    p = subprocess.Popen([sys.executable, "-m", "simstack.telemetry.serve_worker"], stdin=subprocess.PIPE,
                         stdout=subprocess.PIPE, env=env)
    p.stdin.write((json.dumps(job) + "\n").encode())
    p.stdin.flush()

    def watch_cancel() -> None:
        while p.poll() is None:
            if cancel.wait(timeout=0.5):
                try:
                    p.stdin.write(b"cancel\n")
                    p.stdin.flush()
                except (OSError, ValueError):
                    pass
                return

    threading.Thread(target=watch_cancel, daemon=True).start()
    try:
        for line in p.stdout:
            q.put(line.decode("utf-8", "replace"))
    finally:
        rc = p.wait()
        q.put(_END)
    return rc


class _CancelPipe:
    """The run's "stdin": writing ``cancel`` sets the task's cancel Event; the rest is a no-op."""

    def __init__(self, event: Any) -> None:
        self.event = event

    def write(self, data: bytes) -> int:
        if b"cancel" in data:
            self.event.set()
        return len(data)

    def flush(self) -> None:
        pass

    def close(self) -> None:
        pass


class DaskRun:
    """A serve run on the Dask cluster, with the parts of ``subprocess.Popen`` the service uses."""

    def __init__(self, client: Any, job: dict[str, Any]) -> None:
        from distributed import Event, Queue

        tag = uuid.uuid4().hex
        self._queue = Queue(f"simstack-serve-{tag}", client=client)
        self.stdin = _CancelPipe(Event(f"simstack-serve-cancel-{tag}", client=client))
        self.future = client.submit(fly_serve_job, job, self._queue.name, self.stdin.event.name,
                                    key=f"serve-{job.get('glider', 'run')}-{tag}", pure=False, retries=0)

    @property
    def stdout(self) -> Iterator[bytes]:
        """The worker's lines as they come (ends when the task ends)."""
        while True:
            try:
                line = self._queue.get(timeout=1.0)
            except TimeoutError:
                if self.future.done() and self._queue.qsize() == 0:
                    return
                continue
            if line == _END:
                return
            yield line.encode()

    def wait(self, timeout: float | None = None) -> int:
        try:
            return int(self.future.result(timeout=timeout))
        except TimeoutError:
            raise subprocess.TimeoutExpired("dask task", timeout) from None
        except Exception:  # the task raised or its worker died: no result line came, the service says so
            return 1

    def poll(self) -> int | None:
        """None while the task runs, else its exit code (as ``Popen.poll``)."""
        return self.wait(0) if self.future.done() else None

    def kill(self) -> None:
        self.stdin.event.set()
        self.future.cancel()


class DaskExecutor:
    """Starts serve runs as tasks on the Dask scheduler at ``address``."""

    def __init__(self, address: str) -> None:
        from distributed import Client

        try:
            self.client = Client(address, timeout="20s")
        except (OSError, TimeoutError) as e:
            raise UserError(f"--scheduler {address}: cannot reach the Dask scheduler ({e})") from None
        self.address = address

    def start(self, job: dict[str, Any]) -> DaskRun:
        return DaskRun(self.client, job)

    def close(self) -> None:
        self.client.close()
