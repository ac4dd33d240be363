"""The driver's physics, each formula and each per-sub-step decision written once as a function over
the flat float64 arrays of :mod:`drivers.kernel.layout`, compiled with :func:`simstack.jit.njit`.

Both engines call these: :class:`drivers.simdrvr.SimDriver` (whose attributes are views of the same
arrays) and the compiled cycle (:mod:`simstack.glidersim.kernel_loop`, over the driver's own arrays,
:mod:`drivers.kernel.pack`). With ``SIMSTACK_NO_NUMBA=1`` they run as plain Python.
"""
