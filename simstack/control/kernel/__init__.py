"""The flight software compiled: a cycle of :class:`simstack.control.flight.FlightSoftware` over flat arrays.

Why: the Python flight software costs ~9 us per cycle, more than the whole budget of a cycle at
10,000 mission-h per CPU-minute. These functions do the same floating-point operations on the same
values over the arrays of :mod:`simstack.control.kernel.fs_layout`, so numba can compile them. A cycle
in which the Python flight software would report an event (a behaviour starting or ending, a
surfacing, a fix, an abort) is not flown here: the kernel returns ``WAKE`` and the Python flight
software flies that cycle, so every such event is made by one definition. The one event flown here
is the yo's inflection into its next leg (~270 a day on nsb3, most of the events): the kernel writes
it as a row of the event buffer ``EV`` and :func:`simstack.control.kernel.events_k.kernel_events`
gives back the very tuple Python would have appended to ``fs.events``.
"""
