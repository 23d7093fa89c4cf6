"""numba kernels: arrays and scalars in, preallocated arrays out.

Every kernel here has a plain-NumPy counterpart in :mod:`navexp.reference`
that the tests check it against.
"""
