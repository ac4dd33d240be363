"""Floors and ceilings of every number a user (or the network) gives simstack, defined once.

Why: a value that is finite and positive can still be absurd -- ``--cycle
1e308`` overflows the driver, ``--speed 1e-300`` sleeps past the platform's
time_t, ``cycle_s: 1e-9`` spins at full CPU with mission time stuck at 0, a
50 m planning grid asks for 4.8 GB. The command line (``simstack run``,
``simple-sim``, ``plan``) and the service (``simstack serve``) check against
the same :class:`Limit` objects here, so the service accepts exactly what the
command line accepts and words its refusal the same way.

Each limit is a closed range ``[lo, hi]`` in the unit it states; ``lo_open``
makes the floor strict (``lo < v``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from simstack.errors import UserError

__all__ = ["Limit", "SPEED", "CYCLE_S", "CYCLE_OVERRUN_MS", "COMMAND_LATENCY_S", "MAX_HOURS", "WATER_DEPTH_M",
           "FIX_EVERY_S", "FIELD_T0_DAYS", "CURRENT_MPS", "VEHICLE_SPEED_MPS", "HEADING_DEG", "LATITUDE_DEG",
           "LONGITUDE_DEG", "POSITION_M", "GRID_VERTICES", "SECTORS", "RUN_OPTIONS", "check_heading",
           "check_uniform_spec", "check_origin", "check_run", "mission_start", "cli_label", "service_label", "ALL"]


@dataclass(frozen=True)
class Limit:
    """A named numeric range: ``check(v, label)`` returns ``float(v)`` or raises :class:`UserError`."""

    name: str          # what it is, as a pilot says it
    lo: float
    hi: float
    unit: str
    lo_open: bool = False
    why: str = ""      # one phrase: what goes wrong beyond the range

    def ok(self, v: object) -> bool:
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
            return False
        return (self.lo < v if self.lo_open else self.lo <= v) and v <= self.hi

    def describe(self) -> str:
        lo = f"> {self.lo:g}" if self.lo_open else f">= {self.lo:g}"
        return f"{self.name} {lo} and <= {self.hi:g} {self.unit}".rstrip()

    def check(self, v: object, label: str) -> float:
        """``float(v)`` if within the range; else UserError '<label>: expected <range>, got <v>'."""
        if not self.ok(v):
            why = f" ({self.why})" if self.why else ""
            number = not isinstance(v, bool) and isinstance(v, (int, float))
            if not number or not math.isfinite(v):
                raise UserError(f"{label}: expected a finite number, {self.describe()}{why}, got {v!r}")
            raise UserError(f"{label}: expected {self.describe()}{why}, got {v!r}")
        return float(v)


#: x real time; below the floor one 4 s cycle would last over 400 s of wall time
SPEED = Limit("a speed factor x real time", 0.01, 1e9, "", why="or 'max'; slower than 0.01 x real time "
              "would hold a worker for days")
#: u_cycle_time, s (the glider's own is 4 s; the driver advances at most 3600 s at once)
CYCLE_S = Limit("u_cycle_time", 0.1, 600.0, "s", why="the glider runs 4 s; shorter spins the CPU, longer "
                "skips the physics")
CYCLE_OVERRUN_MS = Limit("a cycle overrun", 0.0, 60_000.0, "ms")
COMMAND_LATENCY_S = Limit("a command latency", 0.0, 600.0, "s")
MAX_HOURS = Limit("mission hours", 0.0, 24.0 * 365, "h", lo_open=True)
WATER_DEPTH_M = Limit("a water depth", 0.0, 11_000.0, "m", lo_open=True)
FIX_EVERY_S = Limit("seconds of mission time between track points", 0.0, 86_400.0, "s")
FIELD_T0_DAYS = Limit("a field time", 0.0, 36_500.0, "days")
#: |u|, |v| of a uniform current; the strongest ocean currents are ~3 m/s
CURRENT_MPS = Limit("a current component", -10.0, 10.0, "m/s", why="the strongest ocean currents are ~3 m/s")
#: through-water speed of the vehicle (a glider makes 0.2-0.5 m/s; dimensionless fields use ~0.5)
VEHICLE_SPEED_MPS = Limit("a vehicle speed", 0.001, 5.0, "m/s", why="a glider makes 0.2-0.5 m/s")
#: compass heading as the glider takes it (c_heading is in [0, 2 pi))
HEADING_DEG = Limit("a compass heading", 0.0, 360.0, "deg", why="0 = north, clockwise; below 360")
LATITUDE_DEG = Limit("a latitude", -89.0, 89.0, "deg", why="the local mission frame has no east at a pole")
LONGITUDE_DEG = Limit("a longitude", -180.0, 180.0, "deg")
#: x or y in a local mission frame (half the Earth's circumference)
POSITION_M = Limit("a local position", -2.0e7, 2.0e7, "m", why="farther than half way round the Earth")
#: planner grid vertices: 120 x Table XI's 8385; a 50 m grid over Table XI's area is 82 million
GRID_VERTICES = Limit("grid vertices", 4, 1_000_000, "", why="a finer grid than this needs gigabytes; "
                      "use a coarser grid_m or a smaller area")
SECTORS = Limit("an n-sector structure", 1, 8, "")

#: every limit, for the docs and the fuzz test
ALL = {k: v for k, v in globals().items() if isinstance(v, Limit)}


def check_heading(v: float, label: str) -> float:
    """A compass heading in [0, 360) deg (360 itself refused: the glider never commands it)."""
    h = HEADING_DEG.check(v, label)
    if h >= 360.0:
        raise UserError(f"{label}: expected {HEADING_DEG.describe().replace('<= 360', '< 360')} "
                        f"({HEADING_DEG.why}), got {v!r}")
    return h


def check_uniform_spec(spec: str, label: str = "--field") -> None:
    """``uniform:U,V``: both components numbers within :data:`CURRENT_MPS` (other specs pass through)."""
    s = spec.strip()
    if not s.startswith("uniform:"):
        return
    try:
        u, v = (float(p) for p in s[len("uniform:"):].split(","))
    except ValueError:
        raise UserError(f"{label} {spec}: expected uniform:U,V with U, V in m/s (e.g. uniform:0.1,0)") from None
    for name, c in (("U", u), ("V", v)):
        CURRENT_MPS.check(c, f"{label} {spec}: {name}")


def check_origin(lat: float, lon: float, label: str) -> tuple[float, float]:
    """A start position / local frame origin within :data:`LATITUDE_DEG` and :data:`LONGITUDE_DEG`."""
    return LATITUDE_DEG.check(lat, f"{label} latitude"), LONGITUDE_DEG.check(lon, f"{label} longitude")


# ---------------------------------------------------------------------------- a Glider Simulator run

#: option of a run (the service's ``options`` key) -> (the ``simstack run`` flag, its limit)
RUN_OPTIONS: dict[str, tuple[str, Limit]] = {
    "speed": ("--speed", SPEED),
    "cycle_s": ("--cycle", CYCLE_S),
    "cycle_overrun_ms": ("--cycle-overrun-ms", CYCLE_OVERRUN_MS),
    "command_latency_s": ("--command-latency", COMMAND_LATENCY_S),
    "max_hours": ("--max-hours", MAX_HOURS),
    "water_depth_m": ("--water-depth", WATER_DEPTH_M),
    "field_t0_days": ("--field-t0", FIELD_T0_DAYS),
    "fix_every_s": ("--fix-every", FIX_EVERY_S),
}


def cli_label(key: str) -> str:
    """How ``simstack run`` names the option ``key`` in an error."""
    return RUN_OPTIONS[key][0]


def service_label(key: str) -> str:
    """How ``simstack serve`` names the option ``key`` in an error (the CLI flag beside it)."""
    return f"options.{key} ({RUN_OPTIONS[key][0]})"


def check_run(values: dict, mission=None, settings=(), origin=None, label=cli_label) -> None:
    """Every limit of one Glider Simulator run, for ``simstack run`` and ``simstack serve`` alike.

    ``values``: option key (:data:`RUN_OPTIONS`) -> number or None (not given).
    ``mission``: a parsed mission (its ``sensor: u_cycle_time`` line is checked
    at file:line). ``settings``: (sensor, value, where) as ``--set`` gives them.
    ``origin``: (lat, lon, where) of the start, if known. Raises UserError.
    """
    for key, v in values.items():
        if v is not None and key in RUN_OPTIONS:
            RUN_OPTIONS[key][1].check(v, label(key))
    for name, v, where in settings:
        if name == "u_cycle_time":
            CYCLE_S.check(v, where)
    if mission is not None:
        s = getattr(mission, "sensors", {}).get("u_cycle_time")
        if s is not None:
            CYCLE_S.check(s.value, f"{s.file}:{s.line}: sensor u_cycle_time")
    if origin is not None:
        lat, lon, where = origin
        check_origin(lat, lon, where)


def mission_start(mission) -> tuple[float, float, str] | None:
    """(lat, lon, 'file:line') of the first waypoint of the mission's first goto_list, where runs start."""
    from simstack.geo import ddmm_to_deg

    for b in getattr(mission, "behaviors", ()):
        if b.name == "goto_list" and b.blocks.get("waypoints"):
            lon, lat = b.blocks["waypoints"][0]
            f = (getattr(b, "source_files", None) or (b.file,))[-1]
            return (float(ddmm_to_deg(lat)), float(ddmm_to_deg(lon)),
                    f"{f}: first waypoint of goto_list (the run's start)")
    return None
