"""Ocean current fields: one interface, ``velocity(x, y, z, t) -> (u, v)``.

Every field counts the points it evaluates (``calls``), because the paper
reports "current model calls" as its cost measure for the planner and the
heading detectors.

Gridded fields from forecast files: ``open_currents(paths, frame=LocalFrame(...))``
-> ``GriddedCurrent`` (:mod:`simstack.ocean.gridded`; imported on first use,
because it pulls in xarray and numba, which the analytic fields do not need).
"""

from simstack.ocean.base import CurrentField, SumField, UniformCurrent
from simstack.ocean.jet import DimensionalJet, MeanderingJet, WindSurfaceLayer, paper_3d_jet

__all__ = [
    "CurrentField",
    "SumField",
    "UniformCurrent",
    "MeanderingJet",
    "DimensionalJet",
    "WindSurfaceLayer",
    "paper_3d_jet",
    "open_currents",
    "GriddedCurrent",
    "CurrentsError",
]

_LAZY = {"open_currents": "simstack.ocean.gridded", "GriddedCurrent": "simstack.ocean.gridded",
         "CurrentsError": "simstack.ocean.cf", "OutsideField": "simstack.ocean.gridded"}


def __getattr__(name: str):
    if name in _LAZY:
        import importlib

        return getattr(importlib.import_module(_LAZY[name]), name)
    raise AttributeError(f"module 'simstack.ocean' has no attribute {name!r}")
