"""Rate-limited motors with deadbands: buoyancy pump, pitch battery, fin.

A Slocum motor does not jump to its command: the controller switches the
motor on only when the error |command - position| exceeds the deadband, then
drives it at its (finite) speed until the position reaches the command. The
buoyancy pump of a deep glider is slower at depth, because it pumps oil out
against the sea pressure; letting oil back in (through a valve) is not.

All positions are in the glider's own units (cc for the pump, inches for the
battery, rad for the fin); rates are units per second.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from drivers.kernel import layout as L
from drivers.kernel import motors_k


@dataclass(frozen=True)
class MotorConfig:
    """One motor: limits, speed and deadband.

    ``rate`` (units/s) is the speed at the surface; with
    ``rate_halving_pressure_bar`` > 0 the speed for moves in the ``+``
    direction (pumping oil out, i.e. more buoyant) drops as
    rate / (1 + p / p_half): the deep-pump behaviour. ``rate_minus`` is the
    speed in the ``-`` direction (None = ``rate``). ``stop_distance``: the
    controller switches the motor off this far short of the target (the
    Slocum's u_*_stop_distance; comet stops ~2.5 cc short of +-233 cc).
    """

    name: str
    minimum: float
    maximum: float
    rate: float
    deadband: float = 0.0
    rate_minus: float | None = None
    rate_halving_pressure_bar: float = 0.0
    stop_distance: float = 0.0

    def __post_init__(self) -> None:
        if not self.minimum < self.maximum:
            raise ValueError(f"motor {self.name}: minimum {self.minimum} must be < maximum {self.maximum}")
        if not self.rate > 0 or (self.rate_minus is not None and not self.rate_minus > 0):
            raise ValueError(f"motor {self.name}: rates must be positive, got {self.rate}, {self.rate_minus}")
        if self.deadband < 0 or self.rate_halving_pressure_bar < 0 or self.stop_distance < 0:
            raise ValueError(f"motor {self.name}: deadband, stop_distance and rate_halving_pressure_bar must be >= 0")
        if self.stop_distance > self.deadband and self.deadband > 0:
            raise ValueError(f"motor {self.name}: stop_distance {self.stop_distance} exceeds the deadband {self.deadband}")


class Motor:
    """The state of one motor: position, target, moving flag -- a view of motor ``m``'s slots of a state
    array ``D`` (POS, TARGET, MOVING at ``PUMP_POS + 3 m``) with its configuration in ``P``
    (:mod:`drivers.kernel.layout`; the driver's arrays, or its own when none are given). The moves
    are :mod:`drivers.kernel.motors_k`'s.

    ``step(dt, p_bar)`` moves the position toward the target at the rate
    limit and returns the time (s, <= dt) during which it moved.
    """

    __slots__ = ("cfg", "D", "P", "m", "_b")

    def __init__(self, cfg: MotorConfig, position: float, D: np.ndarray | None = None, P: np.ndarray | None = None,
                 m: int = 0) -> None:
        self.cfg = cfg
        self.D = np.zeros(L.D_SIZE) if D is None else D
        self.P = np.zeros(L.P_SIZE) if P is None else P
        self.m = m
        self._b = L.PUMP_POS + 3 * m
        c = L.PUMP_MIN + 8 * m
        rm = cfg.rate_minus if cfg.rate_minus is not None else cfg.rate
        self.P[c:c + 7] = (cfg.minimum, cfg.maximum, cfg.deadband, cfg.rate, rm, cfg.rate_halving_pressure_bar,
                           cfg.stop_distance)
        self.position = min(max(float(position), cfg.minimum), cfg.maximum)
        self.target = self.position
        self.moving = False

    @property
    def position(self) -> float:
        """Position (the motor's units)."""
        return self.D.item(self._b)

    @position.setter
    def position(self, v: float) -> None:
        self.D[self._b] = v

    @property
    def target(self) -> float:
        """Target (the motor's units)."""
        return self.D.item(self._b + 1)

    @target.setter
    def target(self, v: float) -> None:
        self.D[self._b + 1] = v

    @property
    def moving(self) -> bool:
        """The motor is switched on."""
        return self.D.item(self._b + 2) != 0.0

    @moving.setter
    def moving(self, v: bool) -> None:
        self.D[self._b + 2] = 1.0 if v else 0.0

    def command(self, value: float) -> None:
        """Set a new target (clipped to the limits); start moving if outside the deadband."""
        v = float(value)
        if v != v:
            raise ValueError(f"motor {self.cfg.name}: command is NaN")
        motors_k.motor_command(self.D, self.P, self.m, v)

    def rate_at(self, direction: float, p_bar: float) -> float:
        """Speed (units/s) for a move in ``direction`` (+1/-1) at pressure ``p_bar``."""
        return motors_k.motor_rate_at(self.P, self.m, direction, p_bar)

    def time_to_target(self, p_bar: float) -> float:
        """Seconds until the motor stops (0 if it is not moving)."""
        return motors_k.motor_time_to_target(self.D, self.P, self.m, p_bar)

    def step(self, dt: float, p_bar: float) -> float:
        """Move for ``dt`` s at pressure ``p_bar``; return the time spent moving."""
        return motors_k.motor_step(self.D, self.P, self.m, dt, p_bar)
