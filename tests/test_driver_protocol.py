"""The driver protocol: SimDriver and a small test double both satisfy it, and the runner asks nothing else.

The double is a kinematic glider (no hydrodynamics: it sinks or rises at a
fixed rate by the pump's sign, turns at the fin's rate, its motors move a
fixed fraction of the way per cycle), written against
:class:`drivers.protocol.GliderDriver` alone: if the runner reached for
anything more, flying it would fail. Its motor read-backs differ from their
commands every cycle, so a record that put a command where its measurement
belongs (``c_fin`` / ``m_fin``) fails the check against what the double said.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from drivers.environment import Environment
from drivers.protocol import GliderDriver
from drivers.sensing import TRUTH_ROW_FIELDS
from drivers.simdrvr import SimDriver
from drivers.vehicle import comet
from simstack.ddmm_k import deg_to_ddmm_scalar
from simstack.geo import LocalFrame
from simstack.glidersim.runner import fly
from simstack.ocean import UniformCurrent

NSB3 = Path(__file__).resolve().parents[1] / "missions" / "comet" / "missions" / "nsb3.mi"
FRAME = LocalFrame(54.31612, 7.40984)


class KinematicGlider:
    """A test double of the hardware layer: just enough physics for a yo mission."""

    def __init__(self) -> None:
        self.vehicle = comet()
        self.env = Environment(UniformCurrent(0.0, 0.0), FRAME, water_depth_m=45.0)
        self.current_calls = 0
        self.latency_s = 0.0
        self.t = 0.0
        self.x = self.y = self.z = self.psi = 0.0
        self.fin = self.batt = 0.0
        self.pump = 200.0
        self.cmd = {"c_fin": 0.0, "c_battpos": 0.0, "c_de_oil_vol": 200.0, "c_gps_on": 1.0}
        self.sensed: list[dict[str, float]] = []  # every reading handed out, in order
        self.gps_up_s = 0.0

    # -- the protocol
    def set_command_latency(self, latency_s: float) -> None:
        self.latency_s = latency_s  # a kinematic double: commands act at the next advance

    def actuate(self, commands):
        for k, v in commands.items():
            self.cmd["c_de_oil_vol" if k == "c_ballast_pumped" else k] = float(v)

    def advance(self, dt_s: float) -> None:
        self.fin += 0.5 * (self.cmd["c_fin"] - self.fin)  # read-backs lag their commands
        self.batt += 0.5 * (self.cmd["c_battpos"] - self.batt)
        self.pump += 0.5 * (self.cmd["c_de_oil_vol"] - self.pump)
        w = -0.2 if self.pump > 0 else 0.2
        self.z = min(max(self.z + w * dt_s, 0.0), 44.0)
        self.psi = (self.psi + 0.05 * self.fin * dt_s) % (2 * math.pi)
        if self.z > 0.0:
            self.x += 0.3 * math.sin(self.psi) * dt_s
            self.y += 0.3 * math.cos(self.psi) * dt_s
        self.gps_up_s = self.gps_up_s + dt_s if (self.z < 0.5 and self.cmd.get("c_gps_on", 0.0)) else 0.0
        self.t += dt_s

    def _fix(self) -> tuple[float, float]:
        lat, lon = FRAME.to_latlon(self.x, self.y)
        return deg_to_ddmm_scalar(float(lat)), deg_to_ddmm_scalar(float(lon))

    def initial_fix(self) -> tuple[float, float]:
        return self._fix()

    def sense(self) -> dict[str, float]:
        fix = self.gps_up_s >= 30.0
        lat, lon = self._fix() if fix else (math.nan, math.nan)
        s = {"m_present_time": self.t, "m_depth": self.z, "m_pressure": self.z / 10.0,
             "m_pitch": -0.45 if self.pump < 0 else 0.45, "m_roll": 0.0, "m_heading": self.psi,
             "m_fin": self.fin, "m_battpos": self.batt, "m_de_oil_vol": self.pump, "m_ballast_pumped": self.pump,
             "m_altitude": 45.0 - self.z if self.z > 2 else -1.0, "m_water_depth": 45.0 if self.z > 2 else -1.0,
             "m_gps_lat": lat, "m_gps_lon": lon, "m_gps_status": 0.0 if fix else 1.0,
             "m_gps_on": self.cmd.get("c_gps_on", 0.0), "m_air_pump": 0.0, "m_vacuum": 7.0, "m_battery": 15.0,
             "m_coulomb_amphr_total": 0.0, "m_lithium_battery_relative_charge": 100.0}
        self.sensed.append(s)
        return s

    def truth_row(self) -> tuple[float, ...]:
        lat, lon = self._fix()
        vals = {"xs_lat": lat, "xs_lon": lon, "xs_x_lmc": self.x, "xs_y_lmc": self.y, "xs_depth": self.z,
                "xs_water_vx": 0.0, "xs_water_vy": 0.0, "xs_speed": 0.3, "xs_w": 0.0, "xs_heading": self.psi,
                "xs_glide_angle": 0.0, "xs_aoa": 0.0}
        return tuple(vals[k] for k in TRUTH_ROW_FIELDS)

    def truth(self) -> dict[str, float]:
        return {"xs_present_time": self.t, **dict(zip(TRUTH_ROW_FIELDS, self.truth_row()))}


def test_simdriver_and_the_double_satisfy_the_protocol():
    sim = SimDriver(comet(), Environment(UniformCurrent(0.0, 0.0), FRAME, water_depth_m=45.0))
    assert isinstance(sim, GliderDriver) and isinstance(KinematicGlider(), GliderDriver)
    members = {n for n in vars(GliderDriver) if not n.startswith("_")} | set(GliderDriver.__annotations__)
    assert {"sense", "actuate", "advance", "set_command_latency", "initial_fix", "truth", "truth_row"} <= members


def test_the_runner_flies_the_double_and_records_what_it_measured():
    """Every sensor field of the record is what the driver read at that cycle, by name: a column swap
    (m_fin <-> c_fin, m_battpos <-> c_battpos) fails here, as the read-backs lag their commands."""
    drv = KinematicGlider()
    res = fly(NSB3, driver=drv, max_mission_s=1800.0)
    a = res.arrays
    n = len(a["t_s"])
    assert n > 300 and res.summary()["inflections"] >= 2
    sensed = drv.sensed[:n]
    for k in ("m_present_time", "m_fin", "m_battpos", "m_ballast_pumped", "m_depth", "m_heading", "m_gps_status"):
        np.testing.assert_array_equal(a[k], [s[k] for s in sensed], err_msg=k)
    assert np.any(a["m_fin"] != a["c_fin"]) and np.any(a["m_battpos"] != a["c_battpos"])
    np.testing.assert_array_equal(a["xs_depth"], a["m_depth"])  # the double's depth sensor is exact


def test_simdriver_latency_queue_is_the_only_one():
    """With the latency on the driver, a command sent now reaches the pump that much later (one queue)."""
    env = Environment(UniformCurrent(0.0, 0.0), FRAME, water_depth_m=45.0)
    drv = SimDriver(comet(), env, command_latency_s=6.0)
    p0 = drv.pump.position
    drv.actuate({"c_de_oil_vol": -200.0})
    drv.advance(4.0)
    assert drv.pump.position == p0 and drv.pump.target != -200.0
    drv.advance(4.0)
    assert drv.pump.target == -200.0 and drv.pump.position < p0
