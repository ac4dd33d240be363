"""One run of ``simstack serve``, in its own process.

Started by the service as ``python -m simstack.telemetry.serve_worker`` (a
fresh interpreter: no Zenoh session crosses a fork, and the caller's
``__main__`` is never re-imported). Reads one JSON line -- the validated
submission: mission text, .ma texts, options, glider name, where to publish
and log -- flies it with telemetry, and prints JSON lines: ``progress``
(at most twice a second) and a final ``result``. A line ``cancel`` on stdin,
or stdin closing (the service died), cancels the run.

Nothing here opens a file named by the network: the mission comes as text,
the log path is chosen by the service.
"""

from __future__ import annotations

import json
import math
import sys
import threading
import time
import traceback
from typing import Any, Mapping

from ..observer import NullObserver


def _emit(obj: Mapping[str, Any]) -> None:
    from .schema import jsonable

    try:
        sys.stdout.write(json.dumps(jsonable(dict(obj))) + "\n")
        sys.stdout.flush()
    except (BrokenPipeError, OSError):
        pass


class _Progress(NullObserver):
    """Tells the service how far the run is, at most every ``every_s`` wall seconds."""

    def __init__(self, every_s: float = 0.5):
        self.every_s = every_s
        self._t = 0.0
        self.cycles = 0

    def on_cycle(self, t_s: float, state: Mapping[str, Any]) -> None:
        self.cycles += 1
        now = time.monotonic()
        if now - self._t >= self.every_s:
            self._t = now
            _emit({"progress": {"t_s": t_s, "cycles": self.cycles,
                                "x_dr_error_m": state.get("x_dr_error_m"), "x_behavior": state.get("x_behavior")}})


def build_run(spec: Mapping[str, Any]) -> dict[str, Any]:
    """Mission, vehicle, environment, start from a validated submission (raises ValueError)."""
    from drivers.environment import Environment
    from drivers.state import StartState
    from drivers.vehicle import comet, paper_glider
    from simstack.control.mission_file import parse_mission_text
    from simstack.geo import PAPER_ORIGIN, LocalFrame, ddmm_to_deg

    opts = spec.get("options") or {}
    mission = parse_mission_text(spec["mission"], spec.get("mafiles") or {}, name=spec["name"])
    origin = opts.get("origin")
    if origin is None:
        for b in mission.behaviors:  # as simstack run: the first waypoint of the first goto_list
            if b.name == "goto_list" and b.blocks.get("waypoints"):
                lon, lat = b.blocks["waypoints"][0]
                origin = (float(ddmm_to_deg(lat)), float(ddmm_to_deg(lon)))
                break
    if origin is None:
        origin = (PAPER_ORIGIN.lat0_deg, PAPER_ORIGIN.lon0_deg)
    frame = LocalFrame(float(origin[0]), float(origin[1]))
    field_spec = opts.get("field", "none")
    if field_spec == "none":
        from simstack.ocean import UniformCurrent

        field = UniformCurrent(0.0, 0.0)
    else:
        from simstack.ocean.factory import make_field

        field = make_field(field_spec, allow_files=False)  # a field named over the network never opens a path
    env = Environment(field, frame, field_t0_s=float(opts.get("field_t0_days", 0.0)) * 86400.0,
                      water_depth_m=float(opts.get("water_depth_m", 1000.0)))
    vehicle = {"comet": comet, "paper": paper_glider}[opts.get("vehicle", "comet")]()
    return {"mission": mission, "vehicle": vehicle, "environment": env, "start": StartState(x_m=0.0, y_m=0.0)}


def main() -> int:
    line = sys.stdin.readline()
    try:
        spec = json.loads(line)
    except ValueError:
        _emit({"result": {"state": "failed", "error": "worker: malformed job line"}})
        return 2
    cancel = threading.Event()

    def watch_stdin() -> None:
        for ln in sys.stdin:
            if ln.strip() == "cancel":
                cancel.set()
        cancel.set()  # the service is gone: stop flying

    threading.Thread(target=watch_stdin, daemon=True).start()
    opts = spec.get("options") or {}
    try:
        from simstack.glidersim.runner import fly

        from .observer import telemetry_observers

        run = build_run(spec)
        speed = opts.get("speed")
        max_h = opts.get("max_hours")
        tel = telemetry_observers(
            glider=spec["glider"], mcap_path=spec.get("mcap_path") or False, zenoh=True,
            connect=spec["connect"], listen=(), zenoh_mode="client",
            fix_every_s=float(opts.get("fix_every_s", 20.0)),
            files={f"{spec['name']}.mi": spec["mission"], **{f"mafiles/{k}": v for k, v in (spec.get("mafiles") or {}).items()}},
        )
        settings = []
        if opts.get("cycle_s") is not None:
            settings.append(("u_cycle_time", float(opts["cycle_s"]), "options.cycle_s"))
        _emit({"started": {"glider": spec["glider"]}})
        with tel:
            res = fly(run["mission"], vehicle=run["vehicle"], environment=run["environment"], start=run["start"],
                      observers=[*tel, _Progress()], speed=speed, record=False, settings=settings,
                      max_mission_s=float(max_h) * 3600.0 if max_h else None, cancel=cancel)
        summary = res.summary()
        state = "cancelled" if cancel.is_set() else "done"
        _emit({"result": {"state": state, "summary": summary, "telemetry": tel.report}})
        return 0
    except Exception as e:  # reported to whoever asks the service for status
        _emit({"result": {"state": "failed", "error": f"{type(e).__name__}: {e}",
                          "trace": traceback.format_exc(limit=3)}})
        return 1


if __name__ == "__main__":
    sys.exit(main())
