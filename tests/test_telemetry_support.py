"""Helpers for the telemetry tests (no tests here): free ports, a listener subprocess."""

from __future__ import annotations

import json
import os
import socket
import subprocess
import sys
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]


def free_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def env() -> dict:
    e = dict(os.environ)
    e["PYTHONPATH"] = str(REPO) + (os.pathsep + e["PYTHONPATH"] if e.get("PYTHONPATH") else "")
    return e


class Listener:
    """``simstack listen`` in a subprocess, listening on a fixed loopback port."""

    def __init__(self, tmp: Path, *args: str, port: int | None = None, name: str = "listen"):
        self.port = port or free_port()
        self.endpoint = f"tcp/127.0.0.1:{self.port}"
        self.jsonl = tmp / f"{name}.jsonl"
        self.proc = subprocess.Popen(
            [sys.executable, "-m", "simstack", "listen", *args, "--listen", self.endpoint,
             "--jsonl", str(self.jsonl), "--quiet"],
            stdout=subprocess.PIPE, stderr=subprocess.PIPE, env=env(), cwd=tmp,
        )
        line = self.proc.stderr.readline().decode()
        assert "subscribed" in line, line + self.proc.stderr.read().decode()

    def wait(self, timeout: float = 300) -> tuple[int, str]:
        _, err = self.proc.communicate(timeout=timeout)
        return self.proc.returncode, err.decode()

    def samples(self) -> list[dict]:
        with open(self.jsonl, encoding="utf-8") as f:
            return [json.loads(line) for line in f if line.strip()]

    def kill(self) -> None:
        if self.proc.poll() is None:
            self.proc.kill()
            self.proc.wait()


def wait_for(pred, timeout: float = 120.0, step: float = 0.05):
    """Poll ``pred`` until true (its value) or fail after ``timeout`` s: a ceiling, generous for a
    loaded machine (2 cores, load 16) -- it returns as soon as the event happens."""
    t_end = time.monotonic() + timeout
    while time.monotonic() < t_end:
        v = pred()
        if v:
            return v
        time.sleep(step)
    raise AssertionError("condition not met in time")
