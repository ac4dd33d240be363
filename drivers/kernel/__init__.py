"""The driver compiled: :class:`drivers.simdrvr.SimDriver`'s sensing and ``advance`` over flat arrays.

Why a second form of the driver: the Python driver costs ~34 us per 4.47-s cycle, almost all of it
interpreter overhead (``docs/speed.md``). These functions do the same floating-point operations on
the same values, over the arrays of :mod:`drivers.kernel.layout`, so numba can compile them
(:func:`simstack.jit.njit`); ``tests/test_kernel_driver.py`` holds them to the Python driver bit for
bit. They fly what the kernel supports (:func:`drivers.kernel.pack.supported`: the steady glide, no
sensor noise); anything else they hand back (``WAKE``) and the Python driver flies it.
"""
