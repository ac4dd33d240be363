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

from drivers.kernel import advance_k
from drivers.kernel import layout as L
from drivers.motors import Motor
from drivers.protocol import C_AIR_PUMP, C_BATTPOS, C_DE_OIL_VOL, C_FIN, C_GPS_ON, C_SIZE

#: The commands the actuators take (glider names): c_fin (rad), c_battpos (in), c_de_oil_vol or
#: c_ballast_pumped (cc, the same pump), c_gps_on (0/1), c_air_pump (0/1).
ACTUATORS = ("c_fin", "c_battpos", "c_de_oil_vol", "c_ballast_pumped", "c_gps_on", "c_air_pump")
_KNOWN = frozenset(ACTUATORS)
#: each command's index in drivers.protocol's commands ``C``
_C_INDEX = {"c_fin": C_FIN, "c_battpos": C_BATTPOS, "c_de_oil_vol": C_DE_OIL_VOL, "c_ballast_pumped": C_DE_OIL_VOL,
            "c_gps_on": C_GPS_ON, "c_air_pump": C_AIR_PUMP}
#: the latency queue's command columns and the names :attr:`Actuators.queue` gives them (ACTUATORS' order)
_Q_NAMES: tuple[tuple[int, str], ...] = ((L.Q_FIN, "c_fin"), (L.Q_BATTPOS, "c_battpos"), (L.Q_OIL, "c_de_oil_vol"),
                                         (L.Q_GPS, "c_gps_on"), (L.Q_AIR, "c_air_pump"))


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
        self.P = np.zeros(L.P_SIZE) if P is None else P  # its constants (the motors' configurations)
        self.pump = Motor(vehicle.pump, pumped_cc, self.D, self.P, L.PUMP)
        self.batt = Motor(vehicle.battpos, battpos_in, self.D, self.P, L.BATT)
        self.fin = Motor(vehicle.fin, fin_rad, self.D, self.P, L.FIN)
        self.gps_on = False
        self.air_pump = False
        self.gps_up_s = 0.0
        #: the latency queue: D[Q_LEN] rows in due order, [s until due, the commands (nan: not sent)]
        self.Q = np.full((L.Q_CAP, L.Q_COLS), math.nan)

    locals().update(L.views(L.D_TABLE, "D", ("gps_on", "air_pump", "gps_up_s")))

    @property
    def command_latency_s(self) -> float:
        """s: how long after :meth:`send` commands act."""
        return self.P.item(L.COMMAND_LATENCY)

    @property
    def queue(self) -> list[list[Any]]:
        """The latency queue as [seconds until due, {command: value}] (a copy; due order)."""
        out: list[list[Any]] = []
        for row in self.Q[:int(self.D[L.Q_LEN])].tolist():
            out.append([row[L.Q_DUE], {name: row[c] for c, name in _Q_NAMES if row[c] == row[c]}])
        return out

    def set_command_latency(self, latency_s: float) -> None:
        """Commands sent from now on act ``latency_s`` (>= 0) seconds later."""
        lat = float(latency_s)
        if not (math.isfinite(lat) and lat >= 0):
            raise ValueError(f"command_latency_s must be >= 0, got {latency_s!r}")
        self.P[L.COMMAND_LATENCY] = lat

    def send(self, commands: Mapping[str, float]) -> None:
        """Commands from the flight software: applied now (no latency) or queued to act later
        (:func:`drivers.kernel.advance_k.send`)."""
        cmds = check_commands(commands)
        C = np.full(C_SIZE, math.nan)
        changed = np.zeros(C_SIZE, dtype=np.bool_)
        for k, v in cmds.items():  # c_de_oil_vol and c_ballast_pumped: the same pump (the later one acts)
            C[_C_INDEX[k]], changed[_C_INDEX[k]] = v, True
        if self.P[L.COMMAND_LATENCY] > 0.0 and self.D[L.Q_LEN] >= len(self.Q):  # full: room for more
            self.Q = np.concatenate((self.Q, np.full_like(self.Q, math.nan)))
        advance_k.send(self.D, self.P, self.Q, C, changed)

    def due_within(self, dt_s: float) -> list[tuple[float, dict[str, float]]]:
        """The queued commands due within the next ``dt_s`` s, as (offset s, commands), taken off the
        queue; the rest move ``dt_s`` closer."""
        n = advance_k.due_rows(self.D, self.Q, dt_s)
        due = [(off, cmds) for off, cmds in self.queue[:n]]
        advance_k.drop_due(self.D, self.Q, n, dt_s)
        return due

    def apply(self, commands: Mapping[str, float]) -> None:
        """Set motor targets and switches now (``commands`` already checked: floats, known names)."""
        for k, v in commands.items():
            advance_k.command(self.D, self.P, _C_INDEX[k], v)
