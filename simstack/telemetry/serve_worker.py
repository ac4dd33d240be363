"""One run of ``simstack serve``, in its own process.

Started by the service as ``python -m simstack.telemetry.serve_worker`` (a
fresh interpreter: no Zenoh session crosses a fork, and the caller's
``__main__`` is never re-imported). Reads one JSON line -- the validated
submission: mission text, .ma texts, options, glider name, where to publish
and log -- flies it with telemetry, and prints JSON lines: ``progress``
(at most twice a second) and a final ``result``. A line ``cancel`` on stdin,
or stdin closing (the service died), cancels the run. Two lines tell the
service the worker is responsive, so that on a loaded machine a slow run is
never mistaken for a hung one: ``hello`` once it reads stdin, and
``cancelling`` the moment it has read a cancel (the run then stops within a
cycle and closes its logs).

Nothing here opens a file named by the network: the mission comes as text,
the log path is chosen by the service.
"""

from __future__ import annotations

import json
import math
import os
import sys
import threading
import time
import traceback
from typing import Any, Mapping

from ..errors import UserError
from ..observer import NullObserver


_EMIT_LOCK = threading.Lock()  # whole lines: the stdin watcher and the flight both emit


def _emit(obj: Mapping[str, Any]) -> None:
    from .schema import jsonable

    line = json.dumps(jsonable(dict(obj))) + "\n"
    with _EMIT_LOCK:
        try:
            sys.stdout.write(line)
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


def settings_of(opts: Mapping[str, Any]) -> list[tuple[str, float, str]]:
    """The flight-software settings a submission's options make (as ``simstack run --cycle``)."""
    if opts.get("cycle_s") is None:
        return []
    return [("u_cycle_time", float(opts["cycle_s"]), "options.cycle_s (--cycle)")]


def build_run(spec: Mapping[str, Any]) -> dict[str, Any]:
    """Mission, vehicle, environment, start from a submission, checked as ``simstack run`` checks.

    The service calls this at submit (so a submission is accepted only if the
    command line would accept it) and the worker again before flying. Raises
    UserError or ValueError (MissionFileError) naming what is wrong.
    """
    from drivers.environment import Environment
    from drivers.state import StartState
    from drivers.vehicle import comet, paper_glider
    from simstack import limits
    from simstack.control.mission_file import parse_mission_text
    from simstack.control.sensor_ranges import check_settings
    from simstack.control.sim_settings import simulator_settings
    from simstack.control.vocabulary import sensor_vocabulary
    from simstack.geo import PAPER_ORIGIN, LocalFrame

    opts = spec.get("options") or {}
    # every sensor a real glider knows, units checked; an unknown one refused at file:line -- as the CLI does
    mission = parse_mission_text(spec["mission"], spec.get("mafiles") or {}, name=spec["name"],
                                 known_sensors=sensor_vocabulary())
    sim = simulator_settings(mission)  # the shoebox simulator's s_ settings; the options override them
    # as simstack run: the option, s_ini_lat / s_ini_lon, the first waypoint of the first goto_list
    start = limits.run_origin(opts.get("origin"), "options.origin (--origin)", sim, mission)
    if start is None:
        start = (PAPER_ORIGIN.lat0_deg, PAPER_ORIGIN.lon0_deg, "the default start", "the default start")
    limits.check_run({k: opts.get(k) for k in limits.RUN_OPTIONS}, label=limits.service_label)
    check_settings(settings_of(opts), mission)  # as simstack run: each sensor: line at file:line
    limits.check_run({}, start)
    origin = start[:2]
    frame = LocalFrame(float(origin[0]), float(origin[1]))
    field_spec = opts.get("field")
    if field_spec is None and sim.current_east_north() is not None:
        from simstack.ocean import UniformCurrent

        field = UniformCurrent(*sim.current_east_north())
    elif field_spec in (None, "none"):
        from simstack.ocean import UniformCurrent

        field = UniformCurrent(0.0, 0.0)
    else:
        from simstack.ocean.factory import make_field

        field = make_field(field_spec, allow_files=False)  # a field named over the network never opens a path
    depth = opts.get("water_depth_m")
    depth = float(depth) if depth is not None else (sim.water_depth() or 1000.0)
    env = Environment(field, frame, field_t0_s=float(opts.get("field_t0_days", 0.0)) * 86400.0,
                      water_depth_m=depth)
    vehicle = {"comet": comet, "paper": paper_glider}[opts.get("vehicle", "comet")]()
    return {"mission": mission, "vehicle": vehicle, "environment": env, "start": StartState(x_m=0.0, y_m=0.0)}


#: the smallest submission build_run takes (a mission of one sensor: line, every option at its default)
_PRELOAD = {"mission": "sensor: u_cycle_time(s) 4\n", "name": "preload", "options": {}}


def preload() -> None:
    """Check a minimal submission once: loads the flight software the submission check needs.

    The service calls this at start, so a broken install fails there and not
    at the first submission, and the service's memory at start is its
    working set (numpy, drivers, the parser: ~16 MB that the first check
    would otherwise add).
    """
    build_run(_PRELOAD)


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
                _emit({"cancelling": True})  # heard: the service must not take a slow close for a hang
        cancel.set()  # the service is gone: stop flying

    threading.Thread(target=watch_stdin, daemon=True).start()
    _emit({"hello": {"pid": os.getpid()}})  # reading stdin from now on: a cancel is heard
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
            mcap_claimed=True,  # the service created it exclusively at submit
            usrpwd=tuple(spec["usrpwd"]) if spec.get("usrpwd") else None,  # the service's own credentials
        )
        settings = settings_of(opts)
        _emit({"started": {"glider": spec["glider"]}})
        with tel:
            res = fly(run["mission"], vehicle=run["vehicle"], environment=run["environment"], start=run["start"],
                      observers=[*tel, _Progress()], speed=speed, record=False, settings=settings,
                      max_mission_s=float(max_h) * 3600.0 if max_h else None, cancel=cancel,
                      cycle_overrun_s=(float(opts["cycle_overrun_ms"]) / 1000.0
                                       if opts.get("cycle_overrun_ms") is not None else None),
                      command_latency_s=opts.get("command_latency_s"))
        summary = res.summary()
        from simstack.logtargets import log_failures

        summary["log_failures"] = log_failures(list(tel), summary)
        # the flight's own end reason, not the cancel flag: a cancel that came as the mission
        # ended (or after) leaves a completed run done
        state = ("failed" if summary["log_failures"] else
                 "cancelled" if summary.get("end_reason") == "cancelled" else "done")
        _emit({"result": {"state": state, "summary": summary, "telemetry": tel.report,
                          "error": "; ".join(summary["log_failures"]) or None}})
        return 0
    except (UserError, ValueError) as e:  # worded for the pilot (file:line, the option and its range)
        _emit({"result": {"state": "failed", "error": str(e)}})
        return 1
    except Exception as e:  # never raw exception text to the network: the service's own log has it
        traceback.print_exc(limit=5, file=sys.stderr)
        _emit({"result": {"state": "failed", "error": f"internal error in the run ({type(e).__name__}); "
                                                      "the service log has the details"}})
        return 1


if __name__ == "__main__":
    sys.exit(main())
