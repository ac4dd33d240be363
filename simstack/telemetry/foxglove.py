"""Live view in the Foxglove app: ``--foxglove [HOST:]PORT`` on ``simstack run``, ``replay`` and ``campaign``.

Starts a Foxglove WebSocket server (the ``foxglove-sdk`` package; default
``127.0.0.1:8765``, loopback only) with typed channels, so the app's Map
panel draws both tracks and the plan with no layout work:

- ``simstack/<glider>/fix/true`` and ``.../fix/dr``: ``foxglove.LocationFix``,
  the true position (the simulation's ``xs_lat/xs_lon``) and where the glider
  thinks it is (``m_lat/m_lon``), every ``fix_every_s`` of mission time;
- ``simstack/<glider>/plan``: ``foxglove.GeoJSON``, the mission's
  ``goto_list`` waypoints as a line and numbered points (sent again every
  couple of wall seconds, so an app that connects late still gets it);
- ``simstack/<glider>/state``: the cycle's state as JSON (the glider's
  sensor names and units), at the same pace as the fixes.

In the app: *Open connection* -> *Foxglove WebSocket* -> ``ws://127.0.0.1:8765``.
The MCAP log and Zenoh are untouched: this is one more observer.
"""

from __future__ import annotations

import json
import math
import time
from typing import Any, Mapping, Sequence

from simstack.observer import NullObserver

__all__ = ["DEFAULT_HOST", "DEFAULT_PORT", "parse_address", "FoxgloveView", "plan_geojson"]

DEFAULT_HOST = "127.0.0.1"
DEFAULT_PORT = 8765
_STATE_SCHEMA = {"type": "object", "title": "simstack cycle state (glider sensor names and units)"}


def parse_address(text: str | None) -> tuple[str, int]:
    """``[HOST:]PORT`` -> (host, port); None or '' -> the loopback default. ValueError names what was expected."""
    if text is None or not str(text).strip():
        return DEFAULT_HOST, DEFAULT_PORT
    s = str(text).strip()
    host, sep, port = s.rpartition(":")
    if not sep:
        host, port = DEFAULT_HOST, s
    try:
        p = int(port)
    except ValueError:
        raise ValueError(f"--foxglove {text!r}: expected [HOST:]PORT, e.g. 8765 or 127.0.0.1:8765") from None
    if not 0 <= p <= 65535 or not host or any(c.isspace() for c in host):
        raise ValueError(f"--foxglove {text!r}: expected [HOST:]PORT with a port in 0..65535")
    return host.strip("[]"), p


def plan_geojson(waypoints_latlon: Sequence[tuple[float, float]], name: str = "plan") -> str:
    """The waypoints (lat, lon, decimal degrees) as a GeoJSON FeatureCollection: the line and each point."""
    coords = [[float(lon), float(lat)] for lat, lon in waypoints_latlon]
    feats: list[dict[str, Any]] = []
    if len(coords) >= 2:
        feats.append({"type": "Feature", "geometry": {"type": "LineString", "coordinates": coords},
                      "properties": {"name": name}})
    feats += [{"type": "Feature", "geometry": {"type": "Point", "coordinates": c},
               "properties": {"name": f"waypoint {i}"}} for i, c in enumerate(coords)]
    return json.dumps({"type": "FeatureCollection", "features": feats})


def mission_waypoints(mission: Any) -> list[tuple[float, float]]:
    """Every ``goto_list`` waypoint of a parsed mission as (lat, lon) decimal degrees, in order."""
    from simstack.geo import ddmm_to_deg

    out: list[tuple[float, float]] = []
    for b in getattr(mission, "behaviors", ()):
        if getattr(b, "name", "") == "goto_list":
            for lon, lat in b.blocks.get("waypoints", ()):
                out.append((float(ddmm_to_deg(lat)), float(ddmm_to_deg(lon))))
    return out


def _ddmm(v: Any) -> float:
    from simstack.geo import ddmm_to_deg

    return float(ddmm_to_deg(float(v)))


class FoxgloveView(NullObserver):
    """A run observer serving the run live to the Foxglove app (see the module docstring).

    ``waypoints``: (lat, lon) of the plan; ``fix_every_s``: mission seconds
    between track points (0: every cycle). :meth:`close` stops the server.
    """

    def __init__(self, glider: str, host: str = DEFAULT_HOST, port: int = DEFAULT_PORT, *,
                 waypoints: Sequence[tuple[float, float]] = (), fix_every_s: float = 20.0,
                 plan_every_wall_s: float = 2.0, close_at_end: bool = True) -> None:
        import foxglove
        from foxglove.channels import GeoJsonChannel, LocationFixChannel

        self.glider = glider
        self.fix_every_s = float(fix_every_s)
        self.plan_every_wall_s = float(plan_every_wall_s)
        self.ctx = foxglove.Context()
        try:
            self.server = foxglove.start_server(name=f"simstack {glider}", host=host, port=port, context=self.ctx)
        except Exception as e:  # port in use, bad host
            msg = str(e).strip().splitlines()[0] if str(e).strip() else type(e).__name__
            raise ValueError(f"--foxglove {host}:{port}: cannot start the WebSocket server: {msg}") from None
        self.port = self.server.port
        self.host = host
        self.close_at_end = bool(close_at_end)
        self._channels: dict[str, tuple] = {}
        self.use_glider(glider)
        self._plan_text = plan_geojson(waypoints, name=f"{glider} plan") if waypoints else None
        self._t_next = -math.inf
        self._plan_wall = -math.inf
        self.sent_fixes = 0

    def use_glider(self, glider: str) -> None:
        """Publish on ``simstack/<glider>/...`` from now on (channels made once per name, on the same server).

        Why: a campaign flies several strategies, one after another, through
        one live view; each gets its own tracks and plan in the app."""
        if glider not in self._channels:
            import foxglove
            from foxglove.channels import GeoJsonChannel, LocationFixChannel

            root = f"simstack/{glider}"
            self._channels[glider] = (
                LocationFixChannel(f"{root}/fix/true", context=self.ctx),
                LocationFixChannel(f"{root}/fix/dr", context=self.ctx),
                GeoJsonChannel(f"{root}/plan", context=self.ctx),
                foxglove.Channel(f"{root}/state", schema=_STATE_SCHEMA, message_encoding="json", context=self.ctx))
        self.glider = glider
        self.fix_true, self.fix_dr, self.plan, self.state = self._channels[glider]
        self._t_next = -math.inf

    @property
    def url(self) -> str:
        return f"ws://{self.host}:{self.port}"

    def set_waypoints(self, waypoints: Sequence[tuple[float, float]]) -> None:
        self._plan_text = plan_geojson(waypoints, name=f"{self.glider} plan") if waypoints else None
        self._plan_wall = -math.inf

    def _send_plan(self, log_ns: int | None) -> None:
        from foxglove.messages import GeoJson

        now = time.monotonic()
        if self._plan_text is not None and now - self._plan_wall >= self.plan_every_wall_s:
            self._plan_wall = now
            self.plan.log(GeoJson(geojson=self._plan_text), log_time=log_ns)

    def fix(self, which: str, lat_deg: float, lon_deg: float, log_ns: int, heading_rad: float | None = None) -> None:
        """One track point (decimal degrees) on ``fix/true`` or ``fix/dr``."""
        from foxglove.messages import LocationFix, Timestamp

        if not (math.isfinite(lat_deg) and math.isfinite(lon_deg)):
            return
        ts = Timestamp(sec=log_ns // 1_000_000_000, nsec=log_ns % 1_000_000_000)
        kw = {"heading": float(heading_rad)} if heading_rad is not None and math.isfinite(heading_rad) else {}
        ch = self.fix_true if which == "true" else self.fix_dr
        ch.log(LocationFix(timestamp=ts, frame_id=f"{self.glider}/{which}", latitude=float(lat_deg),
                           longitude=float(lon_deg), altitude=0.0, **kw), log_time=log_ns)
        self.sent_fixes += 1

    # -- RunObserver -----------------------------------------------------------
    def on_start(self, meta: Mapping[str, Any]) -> None:
        self._send_plan(None)

    def on_cycle(self, t_s: float, state: Mapping[str, Any]) -> None:
        if t_s < self._t_next:
            return
        self._t_next = t_s + self.fix_every_s
        pt = state.get("m_present_time", t_s)
        ns = int(round(float(pt if pt == pt else t_s) * 1e9))
        self.fix("true", _ddmm(state["xs_lat"]), _ddmm(state["xs_lon"]), ns, state.get("xs_heading"))
        self.fix("dr", _ddmm(state["m_lat"]), _ddmm(state["m_lon"]), ns, state.get("m_heading"))
        d = {k: (v if not isinstance(v, float) or math.isfinite(v) else None) for k, v in dict(state).items()}
        self.state.log(d, log_time=ns)
        self._send_plan(ns)

    def on_end(self, summary: Mapping[str, Any]) -> None:
        """The run is over: the last messages leave, then the server stops (the app shows it disconnected)."""
        self._plan_wall = -math.inf
        self._send_plan(None)
        if self.close_at_end:  # a campaign's view stays up across its legs; the campaign closes it
            time.sleep(0.2)
            self.close()

    def close(self) -> None:
        try:
            self.server.stop()
        except Exception:  # already stopped
            pass


# ---------------------------------------------------------------------------- simstack run hook

def add_arguments(parser: Any) -> None:
    parser.add_argument("--foxglove", nargs="?", const="", default=None, metavar="[HOST:]PORT",
                        help=f"serve the run live to the Foxglove app over WebSocket (default {DEFAULT_HOST}:"
                             f"{DEFAULT_PORT}; open ws://HOST:PORT in the app)")


def make_observers(args: Any) -> list[Any]:
    """The live view ``simstack run --foxglove`` asks for (none without the option)."""
    if getattr(args, "foxglove", None) is None:
        return []
    from simstack.errors import UserError

    try:
        host, port = parse_address(args.foxglove)
        glider = _glider(args)
        view = FoxgloveView(glider, host, port, waypoints=_waypoints_of(args),
                            fix_every_s=getattr(args, "fix_every", 20.0) or 0.0)
    except ValueError as e:
        raise UserError(str(e)) from None
    import sys

    print(f"simstack: Foxglove live view on {view.url} (app: Open connection -> Foxglove WebSocket)",
          file=sys.stderr, flush=True)
    return [view]


def _glider(args: Any) -> str:
    try:
        from .schema import glider_name

        return glider_name(getattr(args, "glider", None), getattr(args, "mission", None))
    except (ImportError, ValueError):
        return "glider"


def _waypoints_of(args: Any) -> list[tuple[float, float]]:
    """The plan of the mission the user named: a .mi's goto_list waypoints, a DR list's waypoints."""
    from pathlib import Path

    p = Path(str(getattr(args, "mission", "")))
    try:
        if p.suffix.lower() == ".mi" and p.is_file():
            from simstack.control.mission_file import load_mission

            return mission_waypoints(load_mission(p))
        if p.suffix.lower() == ".csv" and p.is_file():
            from simstack.geo import PAPER_ORIGIN
            from simstack.guidance.lists import read_dr_list, sniff_list_kind

            if sniff_list_kind(p) == "dr":
                dr = read_dr_list(p)
                frame = dr.origin or PAPER_ORIGIN
                lat, lon = frame.to_latlon(dr.xy_dr[:, 0], dr.xy_dr[:, 1])
                return list(zip(map(float, lat), map(float, lon)))
    except Exception:  # a bad file is reported by the run itself, with its line
        return []
    return []
