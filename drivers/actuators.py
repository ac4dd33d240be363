"""The glider's actuators: buoyancy pump, pitch battery, fin, GPS and air-pump switches, and the
one command-latency queue between the flight software's decision and the motors.

Why the queue lives here: on comet a command reaches the motors ~7.5 s after
the sensor reading it was decided on (the cycle's processing, the serial bus,
the motor controllers), longer than a 4.47-s cycle, so a command may act in a
later cycle, part-way through it. Holding the queue beside the motors makes
``actuate(commands)`` mean what it means on the glider -- "sent now, acting
``command_latency_s`` later" -- and lets the driver act on a due command exactly
where a sub-step ends (:meth:`drivers.simdrvr.SimDriver.advance`).
"""

from __future__ import annotations

import math
from typing import Any, Mapping

import numpy as np

from drivers.kernel import layout as L
from drivers.motors import Motor

#: The commands the actuators take (glider names): c_fin (rad), c_battpos (in), c_de_oil_vol or
#: c_ballast_pumped (cc, the same pump), c_gps_on (0/1), c_air_pump (0/1).
ACTUATORS = ("c_fin", "c_battpos", "c_de_oil_vol", "c_ballast_pumped", "c_gps_on", "c_air_pump")
_KNOWN = frozenset(ACTUATORS)


def check_commands(commands: Mapping[str, float]) -> dict[str, float]:
    """``commands`` as floats, or ValueError naming the unknown or non-finite command."""
    out: dict[str, float] = {}
    for k, val in commands.items():
        if k not in _KNOWN:
            raise ValueError(f"actuate: unknown actuator command {k!r}; known: {', '.join(ACTUATORS)}")
        v = float(val)
        if not math.isfinite(v):
            raise ValueError(f"actuate: {k} must be finite, got {val!r}")
        out[k] = v
    return out


class Actuators:
    """Pump (cc), battery (in) and fin (rad) motors, the GPS and air-pump switches, the latency queue.

    ``pump``, ``batt``, ``fin``: :class:`drivers.motors.Motor` (rate-limited moves; the
    integrator steps them). ``gps_on`` / ``air_pump``: the switches. ``gps_up_s``: how
    long the GPS has been on with its antenna out of the water (s; the GPS model's
    time to a fix). ``command_latency_s``: how long after :meth:`send` commands act.
    """

    def __init__(self, vehicle: Any, pumped_cc: float, battpos_in: float, fin_rad: float,
                 D: np.ndarray | None = None, P: np.ndarray | None = None) -> None:
        self.D = np.zeros(L.D_SIZE) if D is None else D  # the driver's state array (views below)
        P = np.zeros(L.P_SIZE) if P is None else P  # its constants (the motors' configurations)
        self.pump = Motor(vehicle.pump, pumped_cc, self.D, P, L.PUMP)
        self.batt = Motor(vehicle.battpos, battpos_in, self.D, P, L.BATT)
        self.fin = Motor(vehicle.fin, fin_rad, self.D, P, L.FIN)
        self.gps_on = False
        self.air_pump = False
        self.gps_up_s = 0.0
        self.command_latency_s = 0.0
        #: [seconds until due, commands], due-ordered: sent, not yet at the motors
        self.queue: list[list[Any]] = []

    locals().update(L.views(L.D_TABLE, "D", ("gps_on", "air_pump", "gps_up_s")))

    def set_command_latency(self, latency_s: float) -> None:
        """Commands sent from now on act ``latency_s`` (>= 0) seconds later."""
        lat = float(latency_s)
        if not (math.isfinite(lat) and lat >= 0):
            raise ValueError(f"command_latency_s must be >= 0, got {latency_s!r}")
        self.command_latency_s = lat

    def send(self, commands: Mapping[str, float]) -> None:
        """Commands from the flight software: applied now (no latency) or queued to act later."""
        cmds = check_commands(commands)
        if self.command_latency_s <= 0.0:
            self.apply(cmds)
        elif cmds:
            self.queue.append([self.command_latency_s, cmds])

    def due_within(self, dt_s: float) -> list[tuple[float, dict[str, float]]]:
        """The queued commands due within the next ``dt_s`` s, as (offset s, commands), taken off the
        queue; the rest move ``dt_s`` closer."""
        pending = self.queue
        due: list[tuple[float, dict[str, float]]] = []
        while pending and pending[0][0] <= dt_s:
            off, cmds = pending.pop(0)
            due.append((off, cmds))
        for p in pending:
            p[0] -= dt_s
        return due

    def apply(self, commands: Mapping[str, float]) -> None:
        """Set motor targets and switches now (``commands`` already checked: floats, known names)."""
        for k, v in commands.items():
            if k == "c_fin":
                self.fin.command(v)
            elif k == "c_battpos":
                self.batt.command(v)
            elif k == "c_de_oil_vol" or k == "c_ballast_pumped":
                self.pump.command(v)
            elif k == "c_gps_on":
                on = v != 0.0
                if not on:
                    self.gps_up_s = 0.0
                self.gps_on = on
            else:
                self.air_pump = v != 0.0
