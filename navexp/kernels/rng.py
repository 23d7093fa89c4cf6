"""Counter-based random numbers for kernels: a pure function of (key, counter).

SplitMix64 finaliser (Steele, Lea & Flood, OOPSLA 2014) applied to a mix of
the episode seed, the step, a stream id and an index. No state is shared
between threads, so results never depend on how episodes are scheduled.
"""

import math

import numpy as np

from navexp.kernels.jit import jit

STREAM_RANGE_NOISE = 1
STREAM_DROPOUT = 2
STREAM_VELOCITY_NOISE = 3

_GOLDEN = np.uint64(0x9E3779B97F4A7C15)
_M1 = np.uint64(0xBF58476D1CE4E5B9)
_M2 = np.uint64(0x94D049BB133111EB)
_S30 = np.uint64(30)
_S27 = np.uint64(27)
_S31 = np.uint64(31)
_S11 = np.uint64(11)
_INV53 = 1.0 / 9007199254740992.0  # 2**-53


@jit
def _mix(z):
    z = (z ^ (z >> _S30)) * _M1
    z = (z ^ (z >> _S27)) * _M2
    return z ^ (z >> _S31)


@jit
def uniform(seed, step, stream, index):
    """A uniform number in [0, 1) determined by the four integer keys."""
    z = _mix(np.uint64(seed) + _GOLDEN)
    z = _mix(z ^ (np.uint64(step) + _GOLDEN))
    z = _mix(z ^ (np.uint64(stream) * _GOLDEN))
    z = _mix(z ^ (np.uint64(index) + _M1))
    return float(z >> _S11) * _INV53


@jit
def normal(seed, step, stream, index):
    """A standard normal number (Box-Muller over two counter-based uniforms)."""
    u1 = uniform(seed, step, stream, 2 * index)
    u2 = uniform(seed, step, stream, 2 * index + 1)
    return math.sqrt(-2.0 * math.log(1.0 - u1)) * math.cos(2.0 * math.pi * u2)
