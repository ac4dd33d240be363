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
           "LONGITUDE_DEG", "POSITION_M", "GRID_VERTICES", "SECTORS", "DEPTH_M", "GRID_KM", "WPT_DIST_M",
           "XTOL_RAD", "N_SEGMENTS", "STEP_FRACTION", "STEP_EPS", "STEP_TAU", "PITCH_DEG", "SAMPLE_COUNT",
           "LISTEN_S", "STATUS_PERIOD_S", "SUBSCRIBER_WAIT_S", "WORKERS", "SUBMISSION_BYTES", "QUEUED_RUNS", "KEPT_RUNS",
           "SUBMISSIONS_PER_MIN", "GRACE_S", "MEMBERS", "BATCH_MEMBERS", "PERTURBATION_SCALE", "Bounded", "arg",
           "RUN_OPTIONS", "check_heading", "check_uniform_spec", "check_origin", "check_run", "mission_start",
           "run_origin", "cli_label", "service_label", "ALL"]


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

    def expected(self, v: object) -> str | None:
        """None if ``v`` is within the range, else 'expected <range> (<why>), got <v>'."""
        if self.ok(v):
            return None
        why = f" ({self.why})" if self.why else ""
        got = repr(v)
        number = not isinstance(v, bool) and isinstance(v, (int, float))
        if not number or not math.isfinite(v):
            return f"expected a finite number, {self.describe()}{why}, got {got}"
        return f"expected {self.describe()}{why}, got {got}"

    def check(self, v: object, label: str) -> float:
        """``float(v)`` if within the range; else UserError '<label>: expected <range>, got <v>'."""
        msg = self.expected(v)
        if msg is not None:
            raise UserError(f"{label}: {msg}")
        return float(v)


@dataclass(frozen=True)
class Bounded:
    """An argparse ``type=``: an option's text as a number within ``limit`` (or one of ``words``).

    Why a type rather than a check in each handler: argparse then refuses the value before any work is
    done, exit 2, naming the option (``argument --water-depth: expected a water depth >= 1 ...``), and
    a test can walk the real parser tree and see that every numeric option declares its range
    (tests/test_option_ranges.py). Build one with :func:`arg`.
    """

    limit: Limit
    integer: bool = False
    words: tuple[tuple[str, object], ...] = ()  # ('max', None): a word that stands for a value

    @property
    def __name__(self) -> str:  # argparse names the type in its own messages
        return "integer" if self.integer else "number"

    def __call__(self, text: str) -> float | int | object:
        from argparse import ArgumentTypeError

        s = str(text).strip()
        for word, value in self.words:
            if s.lower() == word:
                return value
        try:
            v: float | int = int(s) if self.integer else float(s)
        except ValueError:
            either = " or ".join([*(repr(w) for w, _ in self.words), "an integer" if self.integer else "a number"])
            why = f" ({self.limit.why})" if self.limit.why else ""
            raise ArgumentTypeError(f"expected {either}: {self.limit.describe()}{why}, got {s!r}") from None
        msg = self.limit.expected(v)  # worded as the service words the same value (tests/test_trust_serve.py)
        if msg is not None:
            raise ArgumentTypeError(msg)
        return v


def arg(limit: Limit, integer: bool = False, words: dict[str, object] | None = None) -> Bounded:
    """``type=arg(WATER_DEPTH_M)``: the option's value parsed and checked against ``limit``."""
    return Bounded(limit, integer, tuple((words or {}).items()))


#: x real time; below the floor one 4 s cycle would last over 400 s of wall time
SPEED = Limit("a speed factor x real time", 0.01, 1e9, "", why="or 'max'; slower than 0.01 x real time "
              "would hold a worker for days")
#: u_cycle_time, s (the glider's own is 4 s; the driver advances at most 3600 s at once)
CYCLE_S = Limit("u_cycle_time", 0.1, 600.0, "s", why="the glider runs 4 s; shorter spins the CPU, longer "
                "skips the physics")
CYCLE_OVERRUN_MS = Limit("a cycle overrun", 0.0, 60_000.0, "ms")
COMMAND_LATENCY_S = Limit("a command latency", 0.0, 600.0, "s")
MAX_HOURS = Limit("mission hours", 0.0, 24.0 * 365, "h", lo_open=True)
#: water under the glider (the shoebox bathymetry of control.sim_settings keeps at least the floor)
WATER_DEPTH_M = Limit("a water depth", 1.0, 11_000.0, "m", why="a glider needs 1 m of water to float; "
                      "the deepest ocean is ~11 km")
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

# ---------------------------------------------------------------------------- the other command-line numbers
# (each option's flag -> limit is in its parser: ``type=arg(LIMIT)``; tests/test_option_ranges.py walks them)

#: a commanded or turning depth (climb-to, dive-to), or the shallowest water a plan may cross
DEPTH_M = Limit("a depth", 0.0, 11_000.0, "m", why="positive down; the deepest ocean is ~11 km")
#: plan --field's grid spacing: a plausibility range only (the planner's vertex cap bounds the memory)
GRID_KM = Limit("a grid spacing", 0.01, 1000.0, "km", why="finer than 10 m resolves nothing a current "
                "file holds; coarser than 1000 km leaves no grid")
#: goto_list's list_when_wpt_dist of a written .ma (the behaviour's own argument has no ceiling)
WPT_DIST_M = Limit("list_when_wpt_dist", 1.0, 100_000.0, "m", why="beyond 100 km every waypoint counts "
                   "as reached at once")
#: OPT's heading tolerance (guidance.headings.XTOL_RAD = 1e-5)
XTOL_RAD = Limit("a heading tolerance", 1e-12, 0.1, "rad", why="finer than 1e-12 rad is below a double's "
                 "step near 2 pi; coarser than 0.1 rad (6 deg) is no optimum")
#: dives per leg of the travel-time / SIM simulation (guidance.headings.N_SEGMENTS = 10)
N_SEGMENTS = Limit("dives per leg", 1, 10_000, "", why="the cost grows with it; 10 is the paper's")
#: Simple Simulator steps (Table III / eq 5): h0, h_min, h_max as fractions of a dive interval
STEP_FRACTION = Limit("a step, as a fraction of a dive interval,", 1e-6, 1.0, "", why="smaller steps "
                      "than 1e-6 of an interval take millions per dive")
STEP_EPS = Limit("a velocity error tolerance", 1e-9, 10.0, "m/s", why="in the field's velocity unit")
STEP_TAU = Limit("a step safety factor", 0.01, 1.0, "")
#: tactical's servo pitch of dives and climbs
PITCH_DEG = Limit("a servo pitch", 5.0, 60.0, "deg", why="a Slocum dives and climbs at 15-35 deg")
#: listen / replay
SAMPLE_COUNT = Limit("a number of samples", 1, 10**12, "")
LISTEN_S = Limit("a listening time", 0.0, 366 * 86_400.0, "s", lo_open=True, why="a year at most")
STATUS_PERIOD_S = Limit("a status period", 0.01, 86_400.0, "s")
SUBSCRIBER_WAIT_S = Limit("a wait for a subscriber", 0.0, 3600.0, "s")
#: serve / ensemble
WORKERS = Limit("worker processes", 1, 1024, "", why="beyond the machine's cores they only queue")
SUBMISSION_BYTES = Limit("a submission size", 100, 100_000_000, "bytes", why="a mission with its .ma "
                         "files is ~10 kB; the parser reads at most 2 MB of text")
QUEUED_RUNS = Limit("queued runs", 0, 100_000, "")
KEPT_RUNS = Limit("finished runs kept", 1, 1_000_000, "", why="each keeps a record of a few kB")
SUBMISSIONS_PER_MIN = Limit("submissions a minute", 0.01, 1_000_000.0, "")
GRACE_S = Limit("a grace period", 0.1, 3600.0, "s", why="a cancelled run's time to end before it is killed")
MEMBERS = Limit("ensemble members", 1, 1_000_000, "", why="a million members is years of core time")
BATCH_MEMBERS = Limit("members per task", 1, 1_000_000, "")
PERTURBATION_SCALE = Limit("a perturbation scale", 0.0, 100.0, "", why="x the spec's forecast error")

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


def check_origin(lat: float, lon: float, label: str, lon_label: str | None = None) -> tuple[float, float]:
    """A start position / local frame origin within :data:`LATITUDE_DEG` and :data:`LONGITUDE_DEG`
    (``lon_label``: where the longitude comes from, if not where the latitude does)."""
    return (LATITUDE_DEG.check(lat, f"{label} latitude"),
            LONGITUDE_DEG.check(lon, f"{lon_label or label} longitude"))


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


def check_run(values: dict, origin=None, label=cli_label) -> None:
    """Every limit of one Glider Simulator run, for ``simstack run`` and ``simstack serve`` alike.

    ``values``: option key (:data:`RUN_OPTIONS`) -> number or None (not given).
    ``origin``: (lat, lon, where[, where of the longitude]) of the start, if known
    (:func:`run_origin`). Raises UserError. The mission's ``sensor:`` lines and the
    ``--set`` settings meet their sensors' ranges in the flight software's layer
    (:func:`simstack.control.sensor_ranges.check_settings`), which both callers call too.
    """
    for key, v in values.items():
        if v is not None and key in RUN_OPTIONS:
            RUN_OPTIONS[key][1].check(v, label(key))
    if origin is not None:
        lat, lon, where, *lon_where = origin
        check_origin(lat, lon, where, *lon_where)


def mission_start(mission) -> tuple[float, float, str] | None:
    """(lat, lon, 'file:line') of the first waypoint of the mission's first goto_list, where runs start."""
    from simstack.geo import ddmm_to_deg

    for b in getattr(mission, "behaviors", ()):
        if b.name == "goto_list" and b.blocks.get("waypoints"):
            lon, lat = b.blocks["waypoints"][0]
            f = (getattr(b, "source_files", None) or (b.file,))[-1]
            line = getattr(b, "first_row_lines", {}).get("waypoints")
            return (float(ddmm_to_deg(lat)), float(ddmm_to_deg(lon)),
                    f"{f}{f':{line}' if line else ''}: first waypoint of goto_list (the run's start)")
    return None


def run_origin(given: tuple[float, float] | None, given_where: str, sim, mission,
               list_origin: tuple[float, float, str] | None = None, first_waypoint: bool = True
               ) -> tuple[float, float, str, str] | None:
    """(lat, lon, where the latitude is set, where the longitude is) of a run's start, in the order
    ``simstack run`` and ``simstack serve`` both take it: the option (``given``), the mission's
    ``s_ini_lat`` / ``s_ini_lon`` (``sim``: :func:`simstack.control.sim_settings.simulator_settings`;
    named at their file:line), a list's own origin, the first waypoint of the first goto_list
    (:func:`mission_start`; not with ``first_waypoint=False``: a bare .ma's list starts after the start).
    None if nothing sets it. Why one function: an error must name the
    option or file line the start really came from, not the next one in the order."""
    if given is not None:
        return float(given[0]), float(given[1]), given_where, given_where
    if sim.start is not None:
        lat_where, lon_where = sim.start_where or ("s_ini_lat", "s_ini_lon")
        return (float(sim.start[0]), float(sim.start[1]), f"{lat_where} (the run's start)",
                f"{lon_where} (the run's start)")
    start = list_origin or (mission_start(mission) if first_waypoint else None)
    return None if start is None else (float(start[0]), float(start[1]), start[2], start[2])


def check_step_control(what: str, per: str, error: type[Exception], h0: float, h_min: float, h_max: float,
                       eps: float, tau: float) -> None:
    """The adaptive step control both simulators of the paper share (h0, h_min, h_max as fractions of
    a ``per``, the error tolerance ``eps``, the safety factor ``tau``): one check, ``error`` on the first
    value out of range, named as ``what`` names the settings."""
    for name, val in (("h0", h0), ("h_min", h_min), ("h_max", h_max), ("eps", eps), ("tau", tau)):
        if not (isinstance(val, (int, float)) and math.isfinite(val) and val > 0):
            raise error(f"{what} {name} must be a positive finite number, got {val!r}")
    if not h_min <= h0 <= h_max <= 1.0:
        raise error(f"{what} needs h_min <= h0 <= h_max <= 1 (fractions of a {per}), got h_min={h_min}, "
                    f"h0={h0}, h_max={h_max}")
    if tau > 1.0:
        raise error(f"{what} safety factor tau must be in (0, 1], got {tau}")
