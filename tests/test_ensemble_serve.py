"""``simstack serve --scheduler``: the service hands its runs to a real Dask cluster (the ensembles' engine)."""

from __future__ import annotations

import logging
import signal
import subprocess
import sys

import pytest

from simstack.telemetry import serve
from simstack.telemetry.mcaplog import read_log
from test_telemetry_support import REPO, env, free_port, wait_for

MISSION = REPO / "missions" / "comet" / "missions" / "nsb3.mi"
MAFILES = REPO / "missions" / "comet" / "mafiles"


@pytest.fixture(scope="module")
def dask_service(tmp_path_factory):
    from distributed import Client, LocalCluster

    tmp = tmp_path_factory.mktemp("serve_dask")
    cluster = LocalCluster(n_workers=1, threads_per_worker=2, processes=True, dashboard_address=":0",
                           silence_logs=logging.ERROR)
    client = Client(cluster)
    ep = f"tcp/127.0.0.1:{free_port()}"
    proc = subprocess.Popen(
        [sys.executable, "-m", "simstack", "serve", "--listen", ep, "--logs", str(tmp / "logs"),
         "--scheduler", cluster.scheduler_address],
        stderr=subprocess.PIPE, env=env(), cwd=tmp,
    )
    try:
        line = proc.stderr.readline().decode()
        assert "listening on" in line, line
        yield ep, client
    finally:
        proc.send_signal(signal.SIGTERM)
        try:
            assert proc.wait(timeout=300) == 0  # a ceiling: the service gives a closing run up to 120 s
        finally:
            if proc.poll() is None:
                proc.kill()
            client.close()
            cluster.close()


def _mission():
    return MISSION.read_text(), {p.name: p.read_text() for p in MAFILES.glob("*.ma")}


def _scheduler_keys(client) -> list[str]:
    return client.run_on_scheduler(lambda dask_scheduler: [str(k) for k in dask_scheduler.tasks])


def test_a_run_flies_as_a_task_on_the_dask_cluster(dask_service):
    ep, client = dask_service
    mi, ma = _mission()
    r = serve.submit(mi, ma, "nsb3", glider="dask1", connect=[ep],
                     options={"max_hours": 0.5, "water_depth_m": 45, "origin": [54.3161, 7.4098]})
    assert r["ok"], r
    run = wait_for(lambda: (lambda s: s if s["runs"][0]["state"] not in ("queued", "running") else None)(
        serve.status(r["run"], connect=[ep])), timeout=120, step=0.2)["runs"][0]
    assert run["state"] == "done", run
    assert run["summary"]["mission"] == "nsb3" and abs(run["summary"]["mission_hours"] - 0.5) < 0.01
    assert read_log(run["mcap"]).complete
    assert any(k.startswith("serve-dask1-") for k in _scheduler_keys(client))  # it was the cluster's task


def test_cancel_reaches_the_task_on_the_cluster(dask_service):
    ep, _ = dask_service
    mi, ma = _mission()
    r = serve.submit(mi, ma, "nsb3", glider="dask2", connect=[ep],
                     options={"max_hours": 200, "speed": 500, "water_depth_m": 45})
    assert r["ok"], r
    wait_for(lambda: (serve.status(r["run"], connect=[ep])["runs"][0]["progress"] or {}).get("cycles", 0) > 5,
             timeout=120, step=0.2)
    assert serve.cancel(r["run"], connect=[ep])["ok"]
    s = wait_for(lambda: (lambda s: s if s["runs"][0]["state"] != "running" else None)(
        serve.status(r["run"], connect=[ep])), timeout=120, step=0.2)["runs"][0]
    assert s["state"] == "cancelled" and s["summary"]["end_reason"] == "cancelled"
    assert s["summary"]["mission_hours"] < 200
