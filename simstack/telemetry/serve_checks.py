"""What ``simstack serve`` checks before it takes a submission: its fields and options (the limits
``simstack run`` has, worded alike), the mission itself (built as a run would be, no file access),
and the rate a client and the whole service may submit at.
"""

from __future__ import annotations

import json
import re
import sys
import threading
import time
from typing import Any

from . import schema as S


#: options a submission may carry, with their checks
_OPTIONS = {
    "speed": "None/'max' (as fast as possible) or a factor x real time > 0",
    "max_hours": "mission hours > 0 (capped by the service's --max-hours)",
    "origin": "[lat, lon] decimal degrees: start position and LMC origin",
    "water_depth_m": "water depth > 0 m",
    "field": "current field: none, uniform:U,V, paper_3d_jet, dimensional_jet",
    "field_t0_days": "field time at mission start >= 0 days",
    "vehicle": "comet or paper",
    "cycle_s": "u_cycle_time > 0 s",
    "cycle_overrun_ms": "how long each cycle runs past u_cycle_time, ms",
    "command_latency_s": "seconds from sensor reading to motors",
    "fix_every_s": "s of mission time between LocationFix points >= 0",
    "mcap": "true (default) or false: write the MCAP log",
}
_SUBMIT_FIELDS = ("mission", "mafiles", "name", "glider", "options")


class SubmissionError(ValueError):
    """A submission the service refuses; the message goes back to the sender."""


def validate_options(opts: Any, max_hours: float) -> dict[str, Any]:
    """Checked copy of a submission's options (raises SubmissionError naming the option)."""
    if opts is None:
        opts = {}
    if not isinstance(opts, dict):
        raise SubmissionError(f"options: expected an object, got {type(opts).__name__}")
    unknown = sorted(set(opts) - set(_OPTIONS))
    if unknown:
        raise SubmissionError(f"options: unknown {', '.join(unknown)} (known: {', '.join(_OPTIONS)})")
    out = dict(opts)
    if out.get("speed") in ("max", None):
        out["speed"] = None
    from simstack import limits
    from simstack.errors import UserError

    try:  # the limits simstack run checks, worded as it words them (with the option's name)
        limits.check_run({k: out.get(k) for k in limits.RUN_OPTIONS}, label=limits.service_label)
    except UserError as e:
        raise SubmissionError(str(e)) from None
    out["max_hours"] = min(float(out.get("max_hours") or max_hours), max_hours)
    if "origin" in out:
        o = out["origin"]
        if not (isinstance(o, (list, tuple)) and len(o) == 2 and all(isinstance(x, (int, float)) and not isinstance(x, bool) for x in o)
                and -90 < o[0] < 90 and -180 <= o[1] <= 180):
            raise SubmissionError(f"options.origin: expected {_OPTIONS['origin']}, got {o!r}")
    if out.get("vehicle", "comet") not in ("comet", "paper"):
        raise SubmissionError(f"options.vehicle: expected comet or paper, got {out['vehicle']!r}")
    f = out.get("field", "none")
    if not isinstance(f, str) or not re.match(r"^(none|paper_3d_jet|dimensional_jet|uniform:[-+0-9.eE]+,[-+0-9.eE]+)$", f):
        raise SubmissionError(f"options.field: expected {_OPTIONS['field']}, got {f!r}")
    if not isinstance(out.get("mcap", True), bool):
        raise SubmissionError(f"options.mcap: expected true or false, got {out['mcap']!r}")
    return out


def validate_submission(payload: bytes | None, max_bytes: int, max_hours: float) -> dict[str, Any]:
    """Parse and check a submission; the mission is parsed from its text (no file access)."""
    if payload is None or not len(payload):
        raise SubmissionError("empty submission: expected a JSON object with 'mission' (the .mi text)")
    if len(payload) > max_bytes:
        raise SubmissionError(f"submission of {len(payload)} bytes is larger than the service's limit of {max_bytes} bytes")
    try:
        sub = json.loads(payload)
    except (ValueError, UnicodeDecodeError) as e:
        raise SubmissionError(f"submission is not JSON: {e}") from None
    if not isinstance(sub, dict):
        raise SubmissionError(f"submission: expected a JSON object, got {type(sub).__name__}")
    unknown = sorted(set(sub) - set(_SUBMIT_FIELDS))
    if unknown:
        raise SubmissionError(f"submission: unknown field {', '.join(unknown)} (known: {', '.join(_SUBMIT_FIELDS)})")
    text = sub.get("mission")
    if not isinstance(text, str) or not text.strip():
        raise SubmissionError("submission.mission: expected the .mi text as a non-empty string")
    ma = sub.get("mafiles") or {}
    if not isinstance(ma, dict) or not all(isinstance(k, str) and isinstance(v, str) for k, v in ma.items()):
        raise SubmissionError("submission.mafiles: expected an object mapping .ma file names to their text")
    for k in ma:
        if "/" in k.replace("\\", "/").removeprefix("mafiles/") or k.startswith(".") or ".." in k:
            raise SubmissionError(f"submission.mafiles: {k!r} is not a plain .ma file name")
    name = sub.get("name", "mission")
    if not isinstance(name, str) or not re.match(r"^[A-Za-z0-9_\-]{1,64}$", name):
        raise SubmissionError(f"submission.name: expected 1-64 letters, digits, '_' or '-', got {name!r}")
    glider = sub.get("glider")
    if glider is not None:
        try:
            S.check_glider_name(glider)
        except ValueError as e:
            raise SubmissionError(f"submission.glider: {e}") from None
        if glider == "serve":
            raise SubmissionError("submission.glider: 'serve' is the service's own key chunk")
    opts = validate_options(sub.get("options"), max_hours)
    spec = {"mission": text, "mafiles": ma, "name": name, "glider": glider, "options": opts}
    from simstack.errors import UserError

    from .serve_worker import build_run

    try:  # everything simstack run checks before flying: mission at file:line, sensors, limits, field, origin
        build_run(spec)
    except (UserError, ValueError) as e:  # MissionFileError is a ValueError; each names what is wrong
        raise SubmissionError(f"mission refused: {e}") from None
    except Exception as e:  # never raw exception text to the network; the service log has it
        print(f"simstack serve: submission check failed: {type(e).__name__}: {e}", file=sys.stderr, flush=True)
        raise SubmissionError("mission refused: it could not be checked (the service log says why)") from None
    return spec


class _RateLimit:
    """Token buckets: per client (best effort: keyed by the id a client declares) and for the service as a whole.

    The whole-service bucket is the hard guarantee -- a client that lies about
    its id still cannot submit faster than ``total_per_min``. A client's
    bucket is per-session state: once it has refilled to its burst it says
    nothing a missing bucket would not, so it is dropped (every fresh session
    has a new id; without this the table grows with every session ever seen).
    """

    #: client buckets kept before the full ones are first swept out (then: twice what a sweep left)
    SWEEP_AT = 256
    #: hard cap: a flood of distinct ids that are all still draining resets the client buckets
    MAX_CLIENTS = 10_000

    def __init__(self, client_per_min: float, total_per_min: float):
        self.client_rate, self.total_rate = client_per_min / 60.0, total_per_min / 60.0
        self.client_burst, self.total_burst = max(1.0, client_per_min), max(1.0, total_per_min)  # a minute's worth
        self._total = (self.total_burst, time.monotonic())
        self._buckets: dict[str, tuple[float, float]] = {}
        self._sweep_at = self.SWEEP_AT
        self._lock = threading.Lock()

    @staticmethod
    def _level(bucket: tuple[float, float], rate: float, burst: float, now: float) -> float:
        level, t = bucket
        return min(burst, level + max(0.0, now - t) * rate)

    def _sweep(self, now: float) -> None:
        self._buckets = {k: b for k, b in self._buckets.items()
                         if self._level(b, self.client_rate, self.client_burst, now) < self.client_burst}
        if len(self._buckets) > self.MAX_CLIENTS:
            self._buckets.clear()
        self._sweep_at = max(self.SWEEP_AT, 2 * len(self._buckets))  # many draining clients: sweep less often

    def clients(self) -> int:
        """Client buckets held now (the per-session state of the rate limit)."""
        return len(self._buckets)

    def take(self, client: str, now: float | None = None) -> None:
        """One submission from ``client``; SubmissionError 'busy' when a bucket is empty. ``now``: monotonic s."""
        now = time.monotonic() if now is None else now
        with self._lock:
            if len(self._buckets) >= self._sweep_at:
                self._sweep(now)
            total = self._level(self._total, self.total_rate, self.total_burst, now)
            if total < 1.0:
                self._total = (total, now)
                raise SubmissionError("busy: the service takes at most "
                                      f"{self.total_rate * 60:g} submissions a minute; try again shortly")
            level = self._level(self._buckets.get(client, (self.client_burst, now)), self.client_rate,
                                self.client_burst, now)
            if level < 1.0:
                self._total = (total, now)
                self._buckets[client] = (level, now)
                raise SubmissionError(f"busy: at most {self.client_rate * 60:g} submissions a minute "
                                      "from one client; try again shortly")
            self._total = (total - 1.0, now)
            self._buckets[client] = (level - 1.0, now)
