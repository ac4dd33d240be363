"""Sensing: what the glider's sensors read (glider names and units), the GPS, and the truth.

Why a module of its own: this is the driver's whole face to the flight
software (``sense()``: depth, attitude, motor positions, altimeter, GPS --
never the true position) and to the simulation's observers (``truth()`` /
``truth_row()``: the ``xs_`` names, defined here on the truth side, see
:data:`TRUTH_FIELDS`). Noise, when asked for, is drawn here from one seeded
generator.

:class:`Sensing` is a mixin of :class:`drivers.simdrvr.SimDriver` over its
true state.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from drivers import protocol as IO
from drivers.kernel import sense_k
from drivers.protocol import READINGS
from simstack.ddmm_k import deg_to_ddmm_scalar

TWO_PI = 2.0 * math.pi
GPS_INVALID = 69696969.0  #: the Slocum's "no value yet" for m_gps_lat / m_gps_lon
GPS_STATUS_VALID = 0.0
GPS_STATUS_NO_FIX = 1.0


@dataclass(frozen=True)
class SensorNoise:
    """Gaussian sensor noise (1 sigma; 0 = off), drawn from a seeded generator."""

    depth_m: float = 0.0
    pitch_rad: float = 0.0
    roll_rad: float = 0.0
    heading_rad: float = 0.0
    altitude_m: float = 0.0
    gps_m: float = 0.0
    seed: int = 0

    def any(self) -> bool:
        return any(v > 0 for v in (self.depth_m, self.pitch_rad, self.roll_rad, self.heading_rad,
                                   self.altitude_m, self.gps_m))


#: The simulation's truth, per name: (Slocum unit, what). Defined here, on the truth side: the flight
#: software's sensor table has none of them. :meth:`Sensing.truth` gives them all;
#: :data:`TRUTH_ROW_FIELDS` are those the runner records every cycle.
TRUTH_FIELDS: dict[str, tuple[str, str]] = {
    "xs_present_time": ("timestamp", "simulation time, s since 1970"),
    "xs_lat": ("lat", "true latitude, DDMM.mmm"),
    "xs_lon": ("lon", "true longitude, DDMM.mmm"),
    "xs_x_lmc": ("m", "true east position in the environment's frame"),
    "xs_y_lmc": ("m", "true north position in the environment's frame"),
    "xs_depth": ("m", "true depth"),
    "xs_water_vx": ("m/s", "true current east at the glider"),
    "xs_water_vy": ("m/s", "true current north at the glider"),
    "xs_speed": ("m/s", "speed through the water"),
    "xs_u_horizontal": ("m/s", "horizontal speed through the water"),
    "xs_w": ("m/s", "vertical speed, + down"),
    "xs_pitch": ("rad", "true pitch"),
    "xs_heading": ("rad", "true heading"),
    "xs_glide_angle": ("rad", "glide angle, + climbing"),
    "xs_aoa": ("rad", "angle of attack"),
    "xs_net_buoyancy": ("N", "net buoyancy, + up"),
    "xs_water_depth": ("m", "true water depth"),
    "xs_altitude": ("m", "true height above the seafloor"),
}

#: What :meth:`Sensing.sense` reads, in the order of its mapping (glider names and units): the
#: interface's readings, declared once in :mod:`drivers.protocol`.
SENSED: tuple[str, ...] = READINGS

#: The order of :meth:`Sensing.truth_row` (the runner's record / observer columns).
TRUTH_ROW_FIELDS: tuple[str, ...] = (
    "xs_lat", "xs_lon", "xs_x_lmc", "xs_y_lmc", "xs_depth", "xs_water_vx", "xs_water_vy",
    "xs_speed", "xs_w", "xs_heading", "xs_glide_angle", "xs_aoa")


class Sensing:
    """``sense()`` (with the altimeter and GPS models), ``truth()`` / ``truth_row()``."""

    TRUTH_ROW_FIELDS = TRUTH_ROW_FIELDS

    def _latlon_deg(self, x: float, y: float) -> tuple[float, float]:
        """Decimal degrees of the environment-frame position (x, y) m."""
        return self._lat0 + y / self._m_lat, self._lon0 + x / self._m_lon

    def _gps_fix_deg(self) -> tuple[float, float]:
        """A GPS fix of the true position (decimal degrees), with the GPS noise if any."""
        gx, gy = self.x, self.y
        if self._noisy and self.noise.gps_m:
            gx += self._rng.gauss(0.0, self.noise.gps_m)
            gy += self._rng.gauss(0.0, self.noise.gps_m)
        return self._latlon_deg(gx, gy)

    def initial_fix(self) -> tuple[float, float]:
        """The fix GliderDOS holds when the mission starts: a GPS fix of the start position through the
        same GPS model (and noise) as every later fix, as the receiver reports it (DDMM.mmm lat, lon)."""
        lat, lon = self._gps_fix_deg()
        return deg_to_ddmm_scalar(lat), deg_to_ddmm_scalar(lon)

    def sense(self) -> dict[str, float]:
        """What the sensors read now (glider names and units; never the true position): the altimeter
        (height above the seafloor, -1 when out of range or too shallow), the GPS (a fix while it is on
        with its antenna above water for ``gps_acquire_s``) and the battery, by
        :func:`drivers.kernel.sense_k.sense`; then the sensor noise, if any."""
        R = self._R
        sense_k.sense(self.D, self.P, R)
        if self._noisy:
            self._add_noise(R)
        return dict(zip(SENSED, R.tolist()))

    def _add_noise(self, R: np.ndarray) -> None:
        """The sensor noise on the readings ``R`` (drivers.protocol order): depth, pitch, roll, heading,
        altitude in that order of draws, then the GPS position of a fix."""
        n, g = self.noise, self._rng.gauss
        depth, alt = R.item(IO.R_DEPTH), R.item(IO.R_ALTITUDE)
        if n.depth_m:
            depth = max(depth + g(0.0, n.depth_m), 0.0) if depth > 0 else depth
        if n.pitch_rad:
            R[IO.R_PITCH] += g(0.0, n.pitch_rad)
        if n.roll_rad:
            R[IO.R_ROLL] += g(0.0, n.roll_rad)
        if n.heading_rad:
            R[IO.R_HEADING] = (R.item(IO.R_HEADING) + g(0.0, n.heading_rad)) % TWO_PI
        if n.altitude_m and alt >= 0:
            alt = max(alt + g(0.0, n.altitude_m), 0.0)
        R[IO.R_DEPTH], R[IO.R_ALTITUDE] = depth, alt
        R[IO.R_PRESSURE] = self._rho_g * depth * 1e-5
        R[IO.R_WATER_DEPTH] = depth + alt if alt >= 0 else -1.0
        if R[IO.R_GPS_STATUS] == GPS_STATUS_VALID and n.gps_m:
            lat, lon = self._gps_fix_deg()
            self._gps_lat, self._gps_lon = deg_to_ddmm_scalar(lat), deg_to_ddmm_scalar(lon)
            R[IO.R_GPS_LAT], R[IO.R_GPS_LON] = self._gps_lat, self._gps_lon

    def truth_row(self) -> tuple[float, ...]:
        """The truth the runner records each cycle, as a tuple in :data:`TRUTH_ROW_FIELDS` order.

        Why: the runner reads these every cycle when something records or
        watches; building the 18-key :meth:`truth` dict and looking the values
        up again cost more than the rest of the observer path. Same values as
        :meth:`truth` (lat/lon in DDMM.mmm, x/y in m, speeds in m/s, angles in rad).
        """
        lat, lon = self._latlon_deg(self.x, self.y)
        return (deg_to_ddmm_scalar(lat), deg_to_ddmm_scalar(lon), self.x, self.y, self.z, self.uc, self.vc,
                self.U, self.w, self.psi, self.gamma, self.alpha)

    def truth(self) -> dict[str, float]:
        """Simulation-only truth (``xs_`` names, :data:`TRUTH_FIELDS`)."""
        lat, lon = self._latlon_deg(self.x, self.y)
        return {
            "xs_present_time": self.t,
            "xs_lat": deg_to_ddmm_scalar(lat),
            "xs_lon": deg_to_ddmm_scalar(lon),
            "xs_x_lmc": self.x,
            "xs_y_lmc": self.y,
            "xs_depth": self.z,
            "xs_water_vx": self.uc,
            "xs_water_vy": self.vc,
            "xs_speed": self.U,
            "xs_u_horizontal": self.uh,
            "xs_w": self.w,
            "xs_pitch": self.pitch,
            "xs_heading": self.psi,
            "xs_glide_angle": self.gamma,
            "xs_aoa": self.alpha,
            "xs_net_buoyancy": self.net_buoyancy_n,
            "xs_water_depth": self.water_depth_m,
            "xs_altitude": self.water_depth_m - self.z,
        }
