"""The DR speed a list was built with against the DR speed the vehicle really believes.

Why: a dead-reckoning waypoint list places each waypoint at ``t_travel *
v_dr`` along its heading (paper eq 3). A glider whose own dead reckoning
makes a different speed reaches each DR waypoint early or late, and the
plan -> dr-list -> run chain misses the goal by tens of km without a word
(the paper's DR speed 0.342 m/s against our paper glider's 0.420: 30 km on
Table XI). ``simstack dr-list --vehicle NAME`` builds the list with the
tactical data measured on that vehicle (:func:`vehicle_tactics`, the
function behind ``simstack tactical``), and ``simstack run`` warns
(:func:`dr_speed_warning`) when the two differ by more than
:data:`DR_SPEED_TOLERANCE`.
"""

from __future__ import annotations

from functools import lru_cache
from typing import Any

#: Relative difference of DR speeds above which ``simstack run`` warns.
DR_SPEED_TOLERANCE = 0.05

#: Commanded climb-to / dive-to of the tactical test mission (the paper's, section VI.C), m.
COMMANDED_BAND_M = (5.0, 100.0)


def vehicle_preset(name: str) -> Any:
    """The vehicle preset ``name`` (comet, paper); ValueError naming the choices otherwise."""
    from drivers.vehicle import comet, paper_glider

    presets = {"comet": comet, "paper": paper_glider, "paper_glider": paper_glider}
    if name not in presets:
        raise ValueError(f"vehicle {name!r}: expected one of comet, paper")
    return presets[name]()


@lru_cache(maxsize=8)
def vehicle_tactics(name: str, hours: float = 6.0) -> tuple[float, float, float, float]:
    """(v_sim_mps, v_dr_mps, climb_to_m, dive_to_m) measured on the vehicle ``name`` in still water
    (``simstack tactical --vehicle NAME``; ~0.3 s of CPU for 6 mission hours)."""
    from simstack.glidersim.tactical import tactical_data

    r = tactical_data(vehicle_preset(name), climb_to_m=COMMANDED_BAND_M[0], dive_to_m=COMMANDED_BAND_M[1],
                      hours=hours)
    return float(r.v_true_mps), float(r.v_dr_mps), float(r.climb_to_m), float(r.dive_to_m)


def dr_speed_warning(list_v_dr_mps: float, vehicle_name: str, source: str = "the list") -> str | None:
    """A one-line warning when ``list_v_dr_mps`` differs from the vehicle's measured DR speed
    by more than :data:`DR_SPEED_TOLERANCE`, else None."""
    _, v_dr, _, _ = vehicle_tactics(vehicle_name)
    rel = list_v_dr_mps / v_dr - 1.0
    if abs(rel) <= DR_SPEED_TOLERANCE:
        return None
    return (f"warning: {source} was built for a DR speed of {list_v_dr_mps:.3f} m/s, but the {vehicle_name} "
            f"vehicle's dead reckoning makes {v_dr:.3f} m/s ({rel * 100:+.0f} %): it will reach its DR waypoints "
            f"{'late' if rel > 0 else 'early'} and miss the goal; rebuild it with "
            f"`simstack dr-list ... --vehicle {vehicle_name}`")
