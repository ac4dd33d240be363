"""The vehicle model's configuration: hull, wings, motors, sensors; presets.

Everything here is a physical or instrument parameter in SI or glider units
(the unit is in the name or the docstring). ``comet()`` is the shallow
(200 m) Slocum "comet" calibrated on its own data (``data/comet``);
``paper_glider()`` is the glider of Eichhorn, Woithe & Kremer's Glider
Simulator runs. How each value was chosen is written next to it.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass, replace

from drivers.flight import G, GlideTable, induced_drag_coefficient, wing_lift_slope
from drivers.motors import MotorConfig

INCH_M = 0.0254  #: metres per inch


@dataclass(frozen=True)
class VehicleConfig:
    """A Slocum glider's physics and instruments.

    Flight (Merckelbach et al. 2019, see :mod:`drivers.flight`):
    ``mass_kg`` m_g, ``volume_m3`` V_g (at the surface, pump at 0 cc),
    ``compressibility_per_pa`` epsilon (hull volume shrinks by V_g epsilon p),
    ``thermal_expansion_per_k`` alpha_T about ``reference_temperature_c``,
    ``cd0`` parasitic drag, ``cd1`` induced drag (1/rad^2; None = a_w^2/(pi e AR)
    + ``cd1_hull``), ``ah`` hull lift slope (1/rad), wing ``aspect_ratio`` and
    ``sweep_rad`` (give a_w), ``oswald`` e, ``area_m2`` S (wing reference
    area), ``broadside_cd_area_m2`` C_dv S_v for stalled vertical motion (hull
    1.5 m x 0.22 m broadside, C_d ~ 1.2, plus wings: ~0.6 m^2), ``stall_aoa_rad``
    the largest angle of attack of the linear lift law.

    Pitch (glidertrim relation; ``T1`` per m^3 of pumped volume, ``T2`` per m
    of battery position, ``T3`` = tan(pitch at 0, 0)):
    tan(pitch) = T1 V_bp + T2 battpos + T3 (pitch + nose up, battpos + forward).

    Pitch dynamics: the pitch follows the static trim pitch like a damped
    pendulum (restoring moment of the shifted centre of gravity, inertia with
    added mass, hydrodynamic damping): pitch'' = w_n^2 (pitch_static - pitch)
    - 2 zeta w_n pitch', ``pitch_wn_rad_s`` w_n, ``pitch_zeta`` zeta (0 = the
    pitch jumps to the static value).

    Turning: heading rate (rad/s, + clockwise) = U (``turn_gain_per_m`` fin +
    ``roll_turn_gain_per_m`` sin(roll) sign(gamma)): a fin deflection turns the
    glider faster the faster water flows past it, and a heeled glider turns
    because its lift is tilted, one way on dives and the other on climbs (as
    comet's logs show). roll = ``roll_offset_rad`` + ``roll_per_fin`` fin.

    Instruments: ``altimeter_range_m`` (beyond it m_altitude = -1),
    ``altimeter_min_depth_m`` (the altimeter is off above it), ``gps_max_depth_m``
    (antenna above water), ``vacuum_inhg``. The battery (``m_battery``,
    the coulomb counter) is :mod:`drivers.energy`'s pack, charged by the driver.

    Flight model: ``flight_model`` "steady" (default: the steady glide at
    every instant, the cheap one: the simulator's speed budget) or "dynamic"
    (Merckelbach et al. 2019: the glide's velocity has inertia, with added
    mass ``added_mass_k1`` m_g along and ``added_mass_k2`` m_g across the
    body, their values; integrated while the motors move or the pitch
    settles, then continued as the steady glide plus its measured lag; it
    carries the glider further through inflections, closer to comet's logs,
    and costs ~3x more CPU during inflections).

    ``cycle_overrun_s``: how long the glider's computer runs past u_cycle_time
    each cycle (the runner reads it; comet: median cycle 4.466 s at 4 s).
    ``command_latency_s``: how long after a cycle's sensor reading its
    commands act (the runner reads it; may exceed a cycle; comet: 7.5 s, see
    :func:`comet`).
    """

    name: str
    mass_kg: float
    volume_m3: float
    compressibility_per_pa: float
    cd0: float
    pump: MotorConfig
    battpos: MotorConfig
    fin: MotorConfig
    T1: float
    T2: float
    T3: float
    thermal_expansion_per_k: float = 0.0
    reference_temperature_c: float = 10.0
    cd1: float | None = None
    ah: float = 3.8
    aspect_ratio: float = 7.0
    sweep_rad: float = math.radians(43.0)
    oswald: float = 0.8
    cd1_hull: float = 9.7
    area_m2: float = 0.1
    broadside_cd_area_m2: float = 0.6
    stall_aoa_rad: float = math.radians(15.0)
    turn_gain_per_m: float = 0.26
    roll_turn_gain_per_m: float = 0.0
    roll_offset_rad: float = 0.0
    roll_per_fin: float = 0.0
    pitch_wn_rad_s: float = 0.217
    pitch_zeta: float = 0.447
    altimeter_range_m: float = 30.0
    altimeter_min_depth_m: float = 2.0
    gps_max_depth_m: float = 0.5
    vacuum_inhg: float = 7.0
    max_depth_m: float = 200.0
    cycle_overrun_s: float = 0.0
    command_latency_s: float = 0.0
    flight_model: str = "steady"
    added_mass_k1: float = 0.2
    added_mass_k2: float = 0.92
    #: the glider's own u_/f_ settings for this vehicle (its autoexec.mi): e.g. u_angle_of_attack as its
    #: firmware estimates it (drivers.aoa); the mission's sensor: lines come after and win
    flight_settings: tuple[tuple[str, float], ...] = ()

    def __post_init__(self) -> None:
        for k in ("mass_kg", "volume_m3", "cd0", "area_m2", "broadside_cd_area_m2", "aspect_ratio", "oswald"):
            v = getattr(self, k)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                raise ValueError(f"VehicleConfig {self.name}: {k} must be a positive number, got {v!r}")
        for k in ("compressibility_per_pa", "T1", "T2", "T3", "thermal_expansion_per_k", "ah", "cd1_hull",
                  "turn_gain_per_m", "roll_per_fin", "altimeter_range_m", "gps_max_depth_m",
                  "roll_turn_gain_per_m", "roll_offset_rad", "pitch_wn_rad_s", "pitch_zeta"):
            v = getattr(self, k)
            if not (isinstance(v, (int, float)) and math.isfinite(v)):
                raise ValueError(f"VehicleConfig {self.name}: {k} must be a finite number, got {v!r}")
        if self.flight_model not in ("steady", "dynamic"):
            raise ValueError(f"VehicleConfig {self.name}: flight_model must be 'steady' or 'dynamic', "
                             f"got {self.flight_model!r}")
        if not (self.added_mass_k1 >= 0 and self.added_mass_k2 >= 0):
            raise ValueError(f"VehicleConfig {self.name}: added mass fractions must be >= 0")
        if self.pitch_wn_rad_s < 0 or self.pitch_zeta < 0 or (self.pitch_wn_rad_s > 0 and not 0 < self.pitch_zeta < 1):
            raise ValueError(f"VehicleConfig {self.name}: pitch_wn_rad_s must be >= 0 and pitch_zeta in (0, 1) "
                             f"(underdamped), got {self.pitch_wn_rad_s}, {self.pitch_zeta}")

    @property
    def aw(self) -> float:
        """Wing lift slope a_w (1/rad)."""
        return wing_lift_slope(self.aspect_ratio, self.sweep_rad)

    @property
    def cd1_value(self) -> float:
        """Induced drag coefficient C_d1 (1/rad^2) actually used."""
        if self.cd1 is not None:
            return self.cd1
        return induced_drag_coefficient(self.aw, self.oswald, self.aspect_ratio, self.cd1_hull)

    def glide_table(self) -> GlideTable:
        """The angle-of-attack table for this hull (solve once, reuse).

        Solved once per distinct (Cd0, Cd1, a_w + a_h, stall angle) and shared: solving takes
        ~16 ms, a driver is made per flight (ensembles, campaigns, tests fly hundreds) and the
        table is a pure function of those four numbers, read-only but for
        :func:`drivers.flight.glide_tuple`'s memo of its last lookup (itself exact)."""
        return _solved_glide_table(tuple(float(x).hex() for x in (self.cd0, self.cd1_value, self.aw + self.ah,
                                                                  self.stall_aoa_rad)))

    def pitch_rad(self, pumped_cc: float, battpos_in: float) -> float:
        """Pitch from the trim relation (rad, + nose up)."""
        return math.atan(self.T1 * pumped_cc * 1e-6 + self.T2 * battpos_in * INCH_M + self.T3)

    def with_(self, **changes) -> "VehicleConfig":
        """A copy with some parameters changed (dataclasses.replace)."""
        return replace(self, **changes)


@functools.lru_cache(maxsize=64)
def _solved_glide_table(key: tuple[str, str, str, str]) -> GlideTable:
    """The GlideTable of (Cd0, Cd1, lift slope, stall angle), each as float.hex() (the key is the
    numbers bit for bit, the sign of a zero included)."""
    cd0, cd1, lift_slope, stall = (float.fromhex(k) for k in key)
    return GlideTable(cd0, cd1, lift_slope, stall_aoa_rad=stall)


# ---------------------------------------------------------------- presets

def shallow_pump(limit_cc: float = 233.0, rate_out_cc_s: float = 35.0, rate_in_cc_s: float = 44.0,
                 deadband_cc: float = 5.0, stop_distance_cc: float = 2.5) -> MotorConfig:
    """A 200 m ("shallow") buoyancy pump: a piston, as fast at depth as at the surface (comet's figures)."""
    return MotorConfig("pump", -limit_cc, limit_cc, rate_out_cc_s, deadband_cc, rate_minus=rate_in_cc_s,
                       stop_distance=stop_distance_cc)


def deep_pump(limit_cc: float = 345.0, rate_out_cc_s: float = 24.0, rate_in_cc_s: float = 25.0,
              deadband_cc: float = 5.0, rate_halving_pressure_bar: float = 100.0) -> MotorConfig:
    """A deep oil pump: pumping out slows with pressure (rate / (1 + p / p_half)), bleeding in does not.

    Defaults: the paper glider's (:func:`paper_glider`).
    """
    return MotorConfig("pump", -limit_cc, limit_cc, rate_out_cc_s, deadband_cc, rate_minus=rate_in_cc_s,
                       rate_halving_pressure_bar=rate_halving_pressure_bar)


def comet() -> VehicleConfig:
    """The shallow Slocum "comet" (data/comet), 200 m pump.

    From ``data/comet/spiral/trim/trim_results.txt`` (glidertrim on 15 spiral
    dives of 2019-203): V_g = 0.071556 m^3, compressibility 5e-10 /Pa,
    T1 = 2013.03 /m^3, T2 = -24.2598 /m, T3 = 0.252928 (T4 = 0); glider
    density 1024.373 kg/m^3 there, i.e. m_g = 73.300 kg, Cd0 = 0.169913.
    Lift/induced drag: gliderflight's defaults (AR 7, sweep 43 deg, S 0.1 m^2,
    a_h 3.8, e 0.8, C_d1,hull 9.7).

    Re-fitted on comet's own 2019-222 mission logs (the mission we compare
    with; two physical parameters, two data: the median depth rates of dives,
    +0.160 m/s, and climbs, -0.128 m/s, between 5 and 38 m, at the logged
    median pump volumes -230.5 / +229.3 cc and battery 0.424 / 0.410 in, in
    1025 kg/m^3 water): m_g = 73.382 kg (81.6 g heavier than the spiral trim,
    which itself advised +44.8 g for 1025 kg/m^3: the asymmetry dive faster
    than climb says the glider was heavy) and Cd0 = 0.196 (15 % more drag than
    in the spiral: this mission carried more science payload, a DVL and
    others, in its logs).

    Motors from the logs: pump out (+, buoyant) 35 cc/s at 40 m, in 44 cc/s
    (m_ballast_pumped_vel); the flight software commands +-233 cc and the pump
    stops ~2.5 cc short (m_ballast_pumped +-230.5); battery 0.183 in/s
    (m_battpos_vel). Pitch oscillator w_n = 0.217 rad/s, zeta = 0.447 (fitted
    to m_pitch driven by the trim pitch of the logged pump and battery: rms
    1.95 deg against 4.8 deg for an instantaneous pitch). Heading: comet heels
    -10.3 deg (m_roll median) and turns +0.0079 rad/s on dives, -0.0103 on
    climbs at its median fin; regressing the heading rate on U fin and the
    heel gives K_fin ~ 0.26 /m and K_roll ~ 0.138 /m.

    Inflections are transients: with ``flight_model="dynamic"``
    (Merckelbach's added masses k1 = 0.2, k2 = 0.92) the glide's velocity has
    inertia and carries the glider on through a turn while the pump crosses
    neutral, as comet's does; the preset keeps the steady model, 2.2x faster
    (1340 against 600 mission-h/min on nsb3), and ``benchmarks/fidelity_comet.py``
    flies the dynamic one.

    Command latency 7.5 s: from the reading that decides a turn to comet's
    buoyancy changing, i.e. ~3 s into the next cycle. Fitted on comet's
    median dive and climb inflection depths (``fidelity_comet.py
    --fit-latency``: 6.75-8.0 s keep both within 10 %) and checked twice
    independently: the time between inflections then matches (263.5 vs
    263.7 s), and gliderflight's dynamic model fed comet's own logged pitch
    and pump matches its CTD vertical speed through the bottom turns best
    with the pump 4 s later than logged (``--pump-lag-study``), i.e. 3.45 s
    (the logged pump's own delay at the bottom) + 4 s = 7.45 s. The logged
    m_ballast_pumped thus runs ~4 s ahead of the water the glider displaces
    (read late in the cycle, or stamped early). The steady model with the
    logged-pump delay alone (3.88 s) turned at 1.8 / 37.7 m (comet 0.8 /
    39.9 m).
    """
    return VehicleConfig(
        name="comet",
        mass_kg=73.382,
        volume_m3=0.071556,
        compressibility_per_pa=5.0e-10,
        cd0=0.196,
        T1=2013.0317025316328,
        T2=-24.259794005453706,
        T3=0.25292807019452335,
        pump=shallow_pump(),
        battpos=MotorConfig("battpos", -1.0, 1.5, 0.183, deadband=0.03),
        fin=MotorConfig("fin", -0.47, 0.47, 0.1, deadband=0.002),
        turn_gain_per_m=0.26,
        roll_turn_gain_per_m=0.138,
        roll_offset_rad=math.radians(-10.3),
        pitch_wn_rad_s=0.217,
        pitch_zeta=0.447,
        max_depth_m=200.0,
        cycle_overrun_s=0.466,
        command_latency_s=7.5,
        flight_settings=_firmware_settings("comet"),
    )


def _firmware_settings(name: str) -> tuple[tuple[str, float], ...]:
    """The preset's firmware settings: its DR angle of attack (drivers.aoa, fitted on comet's logs)."""
    from drivers.aoa import flight_settings

    return tuple(sorted(flight_settings(name).items()))


def paper_glider() -> VehicleConfig:
    """The Glider Simulator vehicle of Eichhorn, Woithe & Kremer (section VI.C).

    The paper gives only what its glider did: commanded yos [5, 100] m turned
    at [2.52, 102.48] m (overshoot 2.5 m "in the depth control"), true speed
    0.382 m/s and dead-reckoned speed 0.342 m/s, ~4 s cycles. The hull is
    comet's (:func:`comet`: trim relation, lift, pitch dynamics) with
    gliderflight's reference parasitic drag Cd0 = 0.15, no heel, trimmed
    neutral at 50 m (mid yo) in 1025 kg/m^3 water, 4.0 s cycles, the steady
    flight model. The two remaining free, physical parameters were chosen by
    flying the paper's test mission with the full simulator
    (``simstack.glidersim.tactical.tactical_data``: the flight software's yo
    at +-26 deg pitch by the battery, its inflection one cycle after the
    crossing, zero current, 24 h; ``benchmarks/driver_paper_glider.py``):

    * pump +-345 cc: the buoyancy that flies 0.382 m/s horizontally through
      the water (yo average, inflections included): measured 0.380 m/s;
    * pump speed 24 cc/s out (buoyant), slowing with pressure as
      24 / (1 + p / 100 bar) (a deep pump; 22 cc/s at 100 m), 25 cc/s in:
      the glider keeps diving (climbing) while the pump crosses neutral and
      turns at [2.51, 102.42] m: the overshoot comes from the pump's reaction
      time (and the flight software's one-cycle latency), not from a constant.

    Speeds: the flight model's angle of attack (2.4 deg at 26 deg pitch)
    makes the path steeper than the body, so a dead reckoning from
    depth rate / tan(pitch) gives MORE than the true horizontal speed
    (0.42 m/s here); a Slocum-style DR with depth rate / tan(|pitch| +
    u_angle_of_attack), the way comet computes its m_speed, gives the paper's
    0.342 m/s with u_angle_of_attack ~ 5 deg (an angle of attack the DR
    assumes larger than the true 2.4 deg).
    """
    c = comet()
    rho = 1025.0
    neutral_depth_m = 50.0
    mass = rho * c.volume_m3 * (1.0 - c.compressibility_per_pa * rho * G * neutral_depth_m)
    return c.with_(
        name="paper_glider",
        mass_kg=mass,
        cd0=0.15,
        roll_offset_rad=0.0,
        roll_turn_gain_per_m=0.0,
        pump=deep_pump(),
        max_depth_m=1000.0,
        cycle_overrun_s=0.0,
        command_latency_s=0.0,
        flight_model="steady",
        flight_settings=_firmware_settings("paper_glider"),
    )
