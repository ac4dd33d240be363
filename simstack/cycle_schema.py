"""The one per-cycle schema: every field the Glider Simulator records or publishes each cycle.

Why one table: the record arrays (:data:`RECORD_FIELDS`), the observers'
view (:class:`simstack.glidersim.runner.CycleState`), the telemetry JSON
schema (:data:`simstack.telemetry.schema.STATE_FIELDS`), the Dinkum sensor
list of the truth (:func:`truth_dinkum_sensors`) and the tests' key lists
are all derived from :data:`CYCLE_FIELDS`, so they cannot drift apart; the
runner builds each cycle's row by *name* from each field's ``source`` (no
positional row to misalign).

Each field says who may see it: ``flight-software`` (what the glider itself
knows: its sensors, commands and estimates) or ``truth`` (the simulation
only; the ``xs_`` names are defined by the driver, :data:`drivers.sensing.TRUTH_FIELDS`,
and no code under ``simstack/control`` may read them -- a test holds that).

``source`` says where the runner reads the value: ``run.<name>`` (the
runner computes it), ``sensor.<key>`` (the driver's ``sense()`` reading),
``fs.<attribute>`` (the flight software), ``dr.<attribute>`` (its dead
reckoning), ``truth.<name>`` (the driver's ``truth_row()``), or ``""`` (not
recorded by this runner; published as null).
"""

from __future__ import annotations

from dataclasses import dataclass

FLIGHT_SOFTWARE = "flight-software"
TRUTH = "truth"

#: dtype -> (JSON type, Dinkum bytes per value)
_DTYPES = {"f8": ("number", 8), "f4": ("number", 4), "i1": ("integer", 1), "i2": ("integer", 2),
           "str": ("string", 0)}


@dataclass(frozen=True)
class CycleField:
    """One per-cycle field.

    ``name`` (the glider's own: ``m_`` measured, ``c_`` commanded, ``x_`` derived, ``xs_`` truth),
    ``unit`` (the Slocum sensor-list unit: m, rad, lat, ...), ``dtype`` (f8, f4, i1, i2, str:
    the JSON type and Dinkum byte size follow), ``visibility`` (:data:`FLIGHT_SOFTWARE` or
    :data:`TRUTH`), ``source`` (see the module docstring), ``doc``, ``unit_doc`` (the unit as
    the telemetry documents it), ``published`` (in the telemetry state payload).
    """

    name: str
    unit: str
    dtype: str
    visibility: str
    source: str
    doc: str
    unit_doc: str = ""
    published: bool = True

    def __post_init__(self) -> None:
        if self.dtype not in _DTYPES:
            raise ValueError(f"cycle field {self.name}: dtype {self.dtype!r}, expected one of {sorted(_DTYPES)}")
        if self.visibility not in (FLIGHT_SOFTWARE, TRUTH):
            raise ValueError(f"cycle field {self.name}: visibility {self.visibility!r}")
        if (self.visibility == TRUTH) != (self.name.startswith("xs_") or self.name == "x_dr_error_m"):
            raise ValueError(f"cycle field {self.name}: only xs_ names and x_dr_error_m are truth")

    @property
    def json_type(self) -> str:
        return _DTYPES[self.dtype][0]

    @property
    def nbytes(self) -> int:
        return _DTYPES[self.dtype][1]

    @property
    def kind(self) -> str:
        """The source's kind: run, sensor, fs, dr, truth ('' when not recorded)."""
        return self.source.split(".", 1)[0] if self.source else ""

    @property
    def attribute(self) -> str:
        """The attribute / key / name read from the source."""
        return self.source.split(".", 1)[1] if self.source else ""


_F, _T = FLIGHT_SOFTWARE, TRUTH
_LMC_E, _LMC_N = "m east of LMC origin", "m north of LMC origin"

#: Every per-cycle field, in the telemetry payload's (documented) order.
CYCLE_FIELDS: tuple[CycleField, ...] = (
    CycleField("t_s", "s", "f8", _F, "run.t_s", "mission time, s since the mission started", "s", False),
    CycleField("m_present_time", "timestamp", "f8", _F, "sensor.m_present_time", "simulation clock of this cycle",
               "s since 1970-01-01 UTC"),
    CycleField("m_lat", "lat", "f8", _F, "run.m_lat", "dead-reckoned latitude", "DDMM.mmm"),
    CycleField("m_lon", "lon", "f8", _F, "run.m_lon", "dead-reckoned longitude", "DDMM.mmm"),
    CycleField("m_x_lmc", "m", "f4", _F, "dr.x", "dead-reckoned position", _LMC_E),
    CycleField("m_y_lmc", "m", "f4", _F, "dr.y", "dead-reckoned position", _LMC_N),
    CycleField("m_depth", "m", "f4", _F, "fs.m_depth", "measured depth", "m, + down"),
    CycleField("m_altitude", "m", "f4", _F, "fs.m_altitude", "altimeter range to the seafloor, -1 when invalid",
               "m"),
    CycleField("m_water_depth", "m", "f4", _F, "", "water depth estimate", "m"),
    CycleField("m_pitch", "rad", "f4", _F, "fs.m_pitch", "measured pitch", "rad, + nose up"),
    CycleField("m_roll", "rad", "f4", _F, "fs.m_roll", "measured roll", "rad"),
    CycleField("m_heading", "rad", "f4", _F, "fs.m_heading", "measured heading",
               "rad compass (0 = north, clockwise)"),
    CycleField("c_heading", "rad", "f4", _F, "fs.c_heading", "commanded heading", "rad compass"),
    CycleField("m_fin", "rad", "f4", _F, "fs.m_fin", "measured fin (rudder) angle", "rad"),
    CycleField("c_fin", "rad", "f4", _F, "fs.c_fin", "commanded fin angle", "rad"),
    CycleField("m_battpos", "in", "f4", _F, "fs.m_battpos", "pitch battery position", "in, + forward"),
    CycleField("c_battpos", "in", "f4", _F, "fs.c_battpos", "commanded pitch battery position", "in, + forward"),
    CycleField("m_de_oil_vol", "cc", "f4", _F, "fs.m_oil", "buoyancy pump oil volume", "cc, + buoyant"),
    CycleField("c_de_oil_vol", "cc", "f4", _F, "fs.c_de_oil_vol", "commanded buoyancy pump oil volume",
               "cc, + buoyant"),
    CycleField("m_ballast_pumped", "cc", "f4", _F, "sensor.m_ballast_pumped", "ballast pumped", "cc, + buoyant"),
    CycleField("m_battery", "volts", "f4", _F, "sensor.m_battery", "battery voltage (sags under load)", "V"),
    CycleField("m_coulomb_amphr_total", "amp-hrs", "f4", _F, "sensor.m_coulomb_amphr_total",
               "charge drawn from the pack (the coulomb counter)", "Ah"),
    CycleField("m_lithium_battery_relative_charge", "%", "f4", _F, "sensor.m_lithium_battery_relative_charge",
               "charge left in the pack (the fuel gauge)", "%"),
    CycleField("m_water_vx", "m/s", "f4", _F, "dr.water_vx", "the glider's own depth-averaged current estimate",
               "m/s east"),
    CycleField("m_water_vy", "m/s", "f4", _F, "dr.water_vy", "the glider's own depth-averaged current estimate",
               "m/s north"),
    CycleField("m_gps_lat", "lat", "f8", _F, "fs.m_gps_lat", "last GPS latitude", "DDMM.mmm"),
    CycleField("m_gps_lon", "lon", "f8", _F, "fs.m_gps_lon", "last GPS longitude", "DDMM.mmm"),
    CycleField("m_gps_status", "enum", "i1", _F, "sensor.m_gps_status", "0 = valid fix this cycle"),
    CycleField("x_dr_state", "enum", "i1", _F, "run.x_dr_state",
               "dead-reckoning state (mission start, underwater, awaiting fix, ...)"),
    CycleField("x_behavior", "str", "str", _F, "fs.x_behavior", "name of the active behaviour"),
    CycleField("x_wpt_index", "nodim", "i2", _F, "run.x_wpt_index", "index of the target waypoint"),
    CycleField("c_wpt_lat", "lat", "f8", _F, "fs.c_wpt_lat", "target waypoint latitude", "DDMM.mmm"),
    CycleField("c_wpt_lon", "lon", "f8", _F, "fs.c_wpt_lon", "target waypoint longitude", "DDMM.mmm"),
    CycleField("c_wpt_x_lmc", "m", "f4", _F, "fs.c_wpt_x", "target waypoint", _LMC_E),
    CycleField("c_wpt_y_lmc", "m", "f4", _F, "fs.c_wpt_y", "target waypoint", _LMC_N),
    CycleField("m_dist_to_wpt", "m", "f4", _F, "fs.m_dist_to_wpt", "dead-reckoned distance to the target waypoint",
               "m"),
    CycleField("m_speed", "m/s", "f4", _F, "dr.speed",
               "the glider's own horizontal speed estimate (from depth rate and pitch)", "m/s"),
    CycleField("m_avg_speed", "m/s", "f4", _F, "dr.avg_speed", "running mean of m_speed", "m/s", False),
    CycleField("c_pitch", "rad", "f4", _F, "fs.c_pitch", "commanded pitch", "rad", False),
    CycleField("x_inflecting", "bool", "i1", _F, "run.x_inflecting", "the yo is between dive and climb", "", False),
    CycleField("x_cycle_time", "sec", "f4", _F, "run.x_cycle_time", "length of the last cycle", "s", False),
    CycleField("m_tot_num_inflections", "nodim", "i2", _F, "run.m_tot_num_inflections",
               "inflections since the mission started", "", False),
    CycleField("xs_lat", "lat", "f8", _T, "truth.xs_lat", "TRUE latitude (simulation only)", "DDMM.mmm"),
    CycleField("xs_lon", "lon", "f8", _T, "truth.xs_lon", "TRUE longitude (simulation only)", "DDMM.mmm"),
    CycleField("xs_x_lmc", "m", "f4", _T, "truth.xs_x_lmc", "TRUE position (simulation only)", _LMC_E),
    CycleField("xs_y_lmc", "m", "f4", _T, "truth.xs_y_lmc", "TRUE position (simulation only)", _LMC_N),
    CycleField("xs_depth", "m", "f4", _T, "truth.xs_depth", "TRUE depth (simulation only)", "m, + down"),
    CycleField("xs_water_vx", "m/s", "f4", _T, "truth.xs_water_vx", "TRUE current at the glider (simulation only)",
               "m/s east"),
    CycleField("xs_water_vy", "m/s", "f4", _T, "truth.xs_water_vy", "TRUE current at the glider (simulation only)",
               "m/s north"),
    CycleField("xs_speed", "m/s", "f4", _T, "truth.xs_speed", "TRUE speed through water (simulation only)", "m/s"),
    CycleField("xs_heading", "rad", "f4", _T, "truth.xs_heading", "TRUE heading (simulation only)", "rad compass"),
    CycleField("xs_w", "m/s", "f4", _T, "truth.xs_w", "TRUE vertical speed (simulation only)", "m/s, + down"),
    CycleField("xs_glide_angle", "rad", "f4", _T, "truth.xs_glide_angle", "TRUE glide path angle (simulation only)",
               "rad", False),
    CycleField("xs_aoa", "rad", "f4", _T, "truth.xs_aoa", "TRUE angle of attack (simulation only)", "rad", False),
    CycleField("x_dr_error_m", "m", "f4", _T, "run.x_dr_error_m", "distance from dead-reckoned to true position",
               "m"),
)

FIELDS_BY_NAME: dict[str, CycleField] = {f.name: f for f in CYCLE_FIELDS}

#: The order in which the runner assembles a row: one name-keyed getter per source kind.
SOURCE_ORDER: tuple[str, ...] = ("run", "sensor", "fs", "dr", "truth")


def _recorded(kind: str) -> tuple[CycleField, ...]:
    return tuple(f for f in CYCLE_FIELDS if f.kind == kind and f.dtype != "str")


#: The numeric fields recorded per cycle, in row order (grouped by source; x_behavior is kept apart,
#: as a string array).
RECORD_FIELDS: tuple[str, ...] = tuple(f.name for k in SOURCE_ORDER for f in _recorded(k))

#: Fields the flight software may see; fields only the simulation knows.
FLIGHT_SOFTWARE_FIELDS: tuple[str, ...] = tuple(f.name for f in CYCLE_FIELDS if f.visibility == FLIGHT_SOFTWARE)
TRUTH_CYCLE_FIELDS: tuple[str, ...] = tuple(f.name for f in CYCLE_FIELDS if f.visibility == TRUTH)

#: The keys every observer's per-cycle state has (RECORD_FIELDS and x_behavior).
STATE_KEYS: tuple[str, ...] = (*RECORD_FIELDS, "x_behavior")


def source_attributes(kind: str) -> tuple[str, ...]:
    """The attributes / keys the runner reads from source ``kind``, in row order."""
    return tuple(f.attribute for f in _recorded(kind))


def truth_dinkum_sensors() -> tuple[tuple[str, str, int, str], ...]:
    """(name, unit, bytes, doc) of the truth the Dinkum files carry beside the glider's own sensors:
    the driver's :data:`drivers.sensing.TRUTH_FIELDS` and the DR error."""
    from drivers.sensing import TRUTH_FIELDS

    out = [(n, u, 8 if u in ("timestamp", "lat", "lon") else 4, doc) for n, (u, doc) in TRUTH_FIELDS.items()]
    f = FIELDS_BY_NAME["x_dr_error_m"]
    out.append((f.name, f.unit, f.nbytes, f.doc))
    return tuple(out)
