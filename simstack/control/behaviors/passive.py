"""sensors_in and sample: known behaviours that command nothing the simulator flies.

``sensors_in`` sets how often the glider samples its own sensors
(``c_att_time``, ``c_pressure_time``, ...); the simulator samples every
cycle, so the values are only recorded in the sensor table. ``sample``
switches a *science* sensor on in some flight states; the simulator has no
science payload. Both are accepted because they are real, known behaviours
-- not skipped as unknown ones -- and are kept out of the per-cycle loop.
"""

from __future__ import annotations

from simstack.control.behaviors.base import Behavior

__all__ = ["SensorsIn", "Sample", "PingerOn", "CompassCal", "OobAbort"]


class SensorsIn(Behavior):
    name = "sensors_in"
    passive = True
    start_arg = None


class Sample(Behavior):
    name = "sample"
    passive = True
    start_arg = None


class PingerOn(Behavior):
    """The acoustic pinger: no acoustics are simulated."""

    name = "pinger_on"
    passive = True
    start_arg = None


class CompassCal(Behavior):
    """Compass calibration (the glider turns circles at the surface): accepted, no motion modelled."""

    name = "compass_cal"
    passive = True
    start_arg = None


class OobAbort(Behavior):
    """Out-of-bounds abort: needs an oob polygon file the glider keeps; none is loaded, so it never fires."""

    name = "oob_abort"
    passive = True
    start_arg = None
