"""Guidance: turn a planned path into commands a Slocum glider can fly, and check them.

* ``simple_sim``: the Simple Simulator (paper section IV, Table III) --
  CALC-DESTINATION and flying DR waypoint lists / timed heading lists;
* ``headings``: DETECT-HEADING by CALC (Table IV), SIM (Tables V-VI) or
  OPT (Tables VII-VIII);
* ``bracketing``: golden-section, Fibonacci and Brent minimisation on an interval;
* ``lists``: the DR waypoint list (Table I), the timed heading list, their
  CSV files and the Slocum ``goto_list`` .ma file;
* ``cli``: ``simstack dr-list`` and ``simstack simple-sim``.
"""

from simstack.guidance.bracketing import BracketResult, brent, fibonacci, golden_section, minimize_on_interval
from simstack.guidance.common import GuidanceError, compass_deg_to_math, math_to_compass_deg, wrap_pi
from simstack.guidance.headings import (
    HeadingResult,
    PathElement,
    calc_heading,
    detect_heading,
    error_function,
    heading_sequence,
    opt_heading,
    sim_heading,
)
from simstack.guidance.lists import (
    DRList,
    DRListFailed,
    HeadingList,
    create_dr_list,
    read_dr_list,
    read_heading_list,
)
from simstack.guidance.goto_ma import goto_list_ma
from simstack.guidance.simple_sim import (
    DEFAULT_STEP_CONTROL,
    DestinationResult,
    SimpleSimResult,
    StepControl,
    calc_destination,
    fly_dr_list,
    fly_heading_list,
    fly_legs,
)

__all__ = [
    "BracketResult", "brent", "fibonacci", "golden_section", "minimize_on_interval",
    "GuidanceError", "compass_deg_to_math", "math_to_compass_deg", "wrap_pi",
    "HeadingResult", "PathElement", "calc_heading", "detect_heading", "error_function",
    "heading_sequence", "opt_heading", "sim_heading",
    "DRList", "DRListFailed", "HeadingList", "create_dr_list", "goto_list_ma", "read_dr_list",
    "read_heading_list",
    "DEFAULT_STEP_CONTROL", "DestinationResult", "SimpleSimResult", "StepControl", "calc_destination",
    "fly_dr_list", "fly_heading_list", "fly_legs",
]
