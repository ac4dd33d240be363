"""The behaviours simstack flies, one class each, named as in the mission file.

:data:`BEHAVIOR_CLASSES` maps the ``behavior:`` name to its class; the
flight software builds one instance per ``behavior:`` section, in the
mission's order (= priority). A name missing here is an error when the
flight software is built (the mission parser reports unknown names earlier
with file and line).
"""

from __future__ import annotations

from types import MappingProxyType

from simstack.control.behaviors.abend import Abend
from simstack.control.behaviors.base import ACTIVE, DONE, WAITING, Behavior, BehaviorConfigError
from simstack.control.behaviors.goto_list import GotoList
from simstack.control.behaviors.headings import HeadingList, SetHeading
from simstack.control.behaviors.drift_at_depth import DriftAtDepth
from simstack.control.behaviors.goto_wpt import GotoWpt
from simstack.control.behaviors.nop_cmds import NopCmds
from simstack.control.behaviors.passive import CompassCal, OobAbort, PingerOn, Sample, SensorsIn
from simstack.control.behaviors.prepare_to_dive import PrepareToDive
from simstack.control.behaviors.surface import Surface
from simstack.control.behaviors.yo import ClimbTo, DiveTo, Yo

BEHAVIOR_CLASSES = MappingProxyType({c.name: c for c in (
    Abend, Surface, GotoList, Yo, DiveTo, ClimbTo, PrepareToDive, SensorsIn, Sample, SetHeading, HeadingList,
    NopCmds, GotoWpt, DriftAtDepth, PingerOn, CompassCal, OobAbort,
)})

__all__ = ["BEHAVIOR_CLASSES", "Behavior", "BehaviorConfigError", "WAITING", "ACTIVE", "DONE"]
