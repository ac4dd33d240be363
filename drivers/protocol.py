"""The driver protocol: what the runner and the flight software may ask of the hardware layer.

Why declared: the runner (:func:`simstack.glidersim.runner.fly`) drives any
driver that satisfies :class:`GliderDriver` -- the simulator's
:class:`drivers.simdrvr.SimDriver`, a test double, or one day a bridge to a
real glider's hardware -- and asks nothing else of it (no ``getattr`` probing
for optional methods). ``tests/test_driver_protocol.py`` holds SimDriver and
a small test double to it.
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
