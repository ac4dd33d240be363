"""The paper glider's tactical data, flown by the full simulator (prints figures).

Section VI.C of the paper: commanded yos [5, 100] m in zero current turned at
[2.52, 102.48] m; true speed 0.382 m/s, DR speed 0.342 m/s. This flies
``drivers.vehicle.paper_glider()`` on the paper's straight test mission with
the flight software (``simstack.glidersim.tactical.tactical_data``), and
prints the turning depths, the true speed, the flight software's DR speed,
the true angle of attack, and the DR speeds a DR would get from the sensed
depth rate and pitch with an assumed angle of attack (0 = ignoring it).

    python benchmarks/driver_paper_glider.py [hours]
"""

from __future__ import annotations

import math
import sys

import numpy as np

from simstack.dinkum.yo_figures import paper_speeds
from drivers.vehicle import paper_glider


def main() -> None:
    from drivers.environment import Environment
    from simstack.geo import PAPER_ORIGIN
    from simstack.glidersim.runner import fly
    from simstack.glidersim.tactical import profile_tactics, straight_mission
    from simstack.ocean import UniformCurrent

    hours = float(sys.argv[1]) if len(sys.argv) > 1 else 24.0
    env = Environment(UniformCurrent(0.0, 0.0), PAPER_ORIGIN, water_depth_m=1000.0)
    res = fly(straight_mission(5.0, 100.0, 26.0), vehicle=paper_glider(), environment=env,
              max_mission_s=hours * 3600.0)
    a = res.arrays
    tr = profile_tactics(a)
    steady = (a["x_dr_state"] == 1) & (a["x_inflecting"] == 0)
    aoa = float(np.median(np.abs(a["xs_aoa"][steady])))
    print(f"paper glider, {hours:g} h of yos, commanded [5, 100] m, zero current, full simulator")
    print(f"{'':34s} {'paper':>8s} {'model':>8s}")
    print(f"{'climb-to reached (m)':34s} {2.52:8.2f} {tr.climb_to_m:8.2f}")
    print(f"{'dive-to reached (m)':34s} {102.48:8.2f} {tr.dive_to_m:8.2f}")
    print(f"{'true speed through water (m/s)':34s} {0.382:8.3f} {tr.v_true_mps:8.3f}")
    print(f"{'DR speed, flight software (m/s)':34s} {0.342:8.3f} {tr.v_dr_mps:8.3f}")
    print(f"true angle of attack on the legs: {math.degrees(aoa):.2f} deg")
    for aoa_dr in (0.0, aoa, math.radians(4.0), math.radians(5.0), math.radians(6.0)):
        s = paper_speeds(a["t_s"], a["m_depth"], a["m_pitch"], a["xs_x_lmc"], a["xs_y_lmc"], split_m=50.0,
                         dr_aoa_rad=aoa_dr)
        print(f"DR |w| / tan(|pitch| + {math.degrees(aoa_dr):4.2f} deg): {s['dr_mps']:.3f} m/s "
              f"(true {s['true_mps']:.3f})")


if __name__ == "__main__":
    main()
