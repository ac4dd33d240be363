"""The driver protocol: what the runner and the flight software may ask of the hardware layer.

Why declared: the runner (:func:`simstack.glidersim.runner.fly`) drives any
driver that satisfies :class:`GliderDriver` -- the simulator's
:class:`drivers.simdrvr.SimDriver`, a test double, or one day a bridge to a
real glider's hardware -- and asks nothing else of it (no ``getattr`` probing
for optional methods). ``tests/test_driver_protocol.py`` holds SimDriver and
a small test double to it.

The same interface in flat form, for the compiled cycle: the readings ``R`` (what ``sense()``
returns, in :data:`READINGS` order) and the commands ``C`` (what the flight software's cycle
returns, :data:`COMMANDS` order), by the glider's own sensor names. The driver kernel fills ``R``
and reads ``C``, the flight software kernel reads ``R`` and fills ``C``: this module is the one
place both sides import (the flight software never imports the hardware layer).
"""

from __future__ import annotations

from typing import Any, Mapping, Protocol, runtime_checkable


@runtime_checkable
class GliderDriver(Protocol):
    """The hardware layer under the flight software.

    ``vehicle``: the vehicle configuration (its motor limits become the flight
    software's ``f_`` settings; ``cycle_overrun_s`` / ``command_latency_s`` defaults).
    ``env``: the environment (its ``frame`` is the truth's local frame).
    ``current_calls``: how many current-field evaluations the driver made (0 if none).
    """

    vehicle: Any
    env: Any
    current_calls: int

    def sense(self) -> dict[str, float]:
        """What the sensors read now: glider sensor names (``m_depth``, ``m_gps_lat`` ...) and units."""
        ...

    def actuate(self, commands: Mapping[str, float]) -> None:
        """Send actuator commands (``c_fin``, ``c_battpos``, ``c_de_oil_vol`` ...); they act
        ``command_latency_s`` later."""
        ...

    def set_command_latency(self, latency_s: float) -> None:
        """Commands sent from now on reach the motors ``latency_s`` s later (the one latency queue)."""
        ...

    def advance(self, dt_s: float) -> None:
        """Advance the hardware (and, in a simulator, the truth) by ``dt_s`` seconds."""
        ...

    def initial_fix(self) -> tuple[float, float]:
        """The GPS fix the flight software holds when the mission starts (DDMM.mmm lat, lon, as m_gps_lat/lon)."""
        ...

    def truth(self) -> dict[str, float]:
        """Simulation-only truth (``xs_`` names); never read by the flight software."""
        ...

    def truth_row(self) -> tuple[float, ...]:
        """The truth recorded each cycle, in ``drivers.sensing.TRUTH_ROW_FIELDS`` order."""
        ...


# The interface in flat form (the compiled cycle's arrays).

READINGS: tuple[str, ...] = ('m_present_time', 'm_depth', 'm_pressure', 'm_pitch', 'm_roll', 'm_heading', 'm_fin', 'm_battpos', 'm_de_oil_vol', 'm_ballast_pumped', 'm_altitude', 'm_water_depth', 'm_gps_lat', 'm_gps_lon', 'm_gps_status', 'm_gps_on', 'm_air_pump', 'm_vacuum', 'm_battery', 'm_coulomb_amphr_total', 'm_coulomb_current', 'm_lithium_battery_relative_charge')
COMMANDS: tuple[str, ...] = ('c_fin', 'c_battpos', 'c_de_oil_vol', 'c_gps_on', 'c_air_pump')

R_PRESENT_TIME = 0  #: m_present_time
R_DEPTH = 1  #: m_depth
R_PRESSURE = 2  #: m_pressure
R_PITCH = 3  #: m_pitch
R_ROLL = 4  #: m_roll
R_HEADING = 5  #: m_heading
R_FIN = 6  #: m_fin
R_BATTPOS = 7  #: m_battpos
R_DE_OIL_VOL = 8  #: m_de_oil_vol
R_BALLAST_PUMPED = 9  #: m_ballast_pumped
R_ALTITUDE = 10  #: m_altitude
R_WATER_DEPTH = 11  #: m_water_depth
R_GPS_LAT = 12  #: m_gps_lat
R_GPS_LON = 13  #: m_gps_lon
R_GPS_STATUS = 14  #: m_gps_status
R_GPS_ON = 15  #: m_gps_on
R_AIR_PUMP = 16  #: m_air_pump
R_VACUUM = 17  #: m_vacuum
R_BATTERY = 18  #: m_battery
R_COULOMB_AMPHR_TOTAL = 19  #: m_coulomb_amphr_total
R_COULOMB_CURRENT = 20  #: m_coulomb_current
R_LITHIUM_BATTERY_RELATIVE_CHARGE = 21  #: m_lithium_battery_relative_charge
R_SIZE = 22

C_FIN = 0  #: c_fin
C_BATTPOS = 1  #: c_battpos
C_DE_OIL_VOL = 2  #: c_de_oil_vol
C_GPS_ON = 3  #: c_gps_on
C_AIR_PUMP = 4  #: c_air_pump
C_SIZE = 5
