"""NumPy's ``SeedSequence`` and PCG64 seeding, for many spawn keys in one call.

``default_rng(SeedSequence(entropy, spawn_key=(i,)))`` costs about 60 us per
episode in Python objects; the same hashing (O'Neill's ``seed_seq`` as NumPy
implements it, ``numpy/random/bit_generator.pyx``) over uint32 words, and
PCG64's ``srandom`` from the first four generated uint64, cost well under a
microsecond here. The words are held in uint64 and cut to 32 bits after every
product, so the arithmetic wraps as the C code's does.
"""

import numpy as np

from navexp.kernels import pcg64
from navexp.kernels.jit import jit, jit_borrowing

POOL_SIZE = 4  # SeedSequence's default pool
_INIT_A = np.uint64(0x43B0D7E5)
_MULT_A = np.uint64(0x931E8875)
_INIT_B = np.uint64(0x8B51F9DD)
_MULT_B = np.uint64(0x58F38DED)
_MIX_MULT_L = np.uint64(0xCA01F9DD)
_MIX_MULT_R = np.uint64(0x4973F715)
_M32 = np.uint64(0xFFFFFFFF)
_ZERO = np.uint64(0)
_S16 = np.uint64(16)
_S32 = np.uint64(32)


def uint32_words(value: int) -> list[int]:
    """A non-negative int as SeedSequence reads it: 32-bit words, least significant
    first (``[0]`` for 0)."""
    if value < 0:
        raise ValueError(f"seed words must be non-negative, not {value}")
    words = [value & 0xFFFFFFFF]
    value >>= 32
    while value:
        words.append(value & 0xFFFFFFFF)
        value >>= 32
    return words


def run_entropy(entropy: list[int]) -> np.ndarray:
    """The entropy words of ``SeedSequence(entropy, spawn_key=(...))`` before the spawn
    key's: each int's words, padded with zeros to the pool size (as NumPy does
    whenever a spawn key is given)."""
    words = [w for value in entropy for w in uint32_words(int(value))]
    words += [0] * (POOL_SIZE - len(words))
    return np.array(words, dtype=np.uint64)


@jit
def _hashmix(value, hash_const):
    """SeedSequence's ``hashmix``: the hashed word and the next hash constant."""
    value ^= hash_const
    hash_const = (hash_const * _MULT_A) & _M32
    value = (value * hash_const) & _M32
    return value ^ (value >> _S16), hash_const


@jit
def _mix(x, y):
    """SeedSequence's ``mix`` of two words."""
    result = ((_MIX_MULT_L * x) - (_MIX_MULT_R * y)) & _M32
    return result ^ (result >> _S16)


@jit
def _pool(entropy):
    """The pool of a SeedSequence of the uint32 words ``entropy`` (``mix_entropy``)."""
    pool = np.zeros(POOL_SIZE, dtype=np.uint64)
    hash_const = _INIT_A
    for i in range(POOL_SIZE):
        word = entropy[i] if i < entropy.shape[0] else _ZERO
        pool[i], hash_const = _hashmix(word, hash_const)
    for i_src in range(POOL_SIZE):
        for i_dst in range(POOL_SIZE):
            if i_src != i_dst:
                hashed, hash_const = _hashmix(pool[i_src], hash_const)
                pool[i_dst] = _mix(pool[i_dst], hashed)
    for i_src in range(POOL_SIZE, entropy.shape[0]):
        for i_dst in range(POOL_SIZE):
            hashed, hash_const = _hashmix(entropy[i_src], hash_const)
            pool[i_dst] = _mix(pool[i_dst], hashed)
    return pool


@jit_borrowing
def _generated_uint64(pool, out):
    """``generate_state(len(out), np.uint64)`` of the SeedSequence with ``pool``, into ``out``."""
    hash_const = _INIT_B
    for k in range(2 * out.shape[0]):
        word = pool[k % POOL_SIZE] ^ hash_const
        hash_const = (hash_const * _MULT_B) & _M32
        word = (word * hash_const) & _M32
        word ^= word >> _S16
        if k % 2 == 0:
            out[k // 2] = word
        else:
            out[k // 2] |= word << _S32


@jit
def spawned_streams(run_words, episodes):
    """The PCG64 of ``default_rng(SeedSequence(entropy, spawn_key=(e,)))`` and the first
    generated uint64 (``generate_state(1, np.uint64)[0]``) for every episode ``e``.

    Parameters
    ----------
    run_words : ndarray of uint64, shape (R,)
        :func:`run_entropy` of the entropy.
    episodes : ndarray of int64, shape (E,)
        The spawn keys, each in ``[0, 2**63)``.

    Returns
    -------
    streams : ndarray of uint64, shape (E, 4)
        Each generator's state and increment as in :func:`navexp.kernels.pcg64.stream_of`.
    first : ndarray of uint64, shape (E,)
    """
    n_run = run_words.shape[0]
    entropy = np.zeros(n_run + 2, dtype=np.uint64)
    for i in range(n_run):  # a loop: a slice assignment compiles numba's shape-error message
        entropy[i] = run_words[i]
    streams = np.zeros((episodes.shape[0], 4), dtype=np.uint64)
    first = np.zeros(episodes.shape[0], dtype=np.uint64)
    seed = np.zeros(4, dtype=np.uint64)
    for e in range(episodes.shape[0]):
        key = np.uint64(episodes[e])
        entropy[n_run] = key & _M32
        entropy[n_run + 1] = key >> _S32
        size = n_run + (2 if key > _M32 else 1)
        _generated_uint64(_pool(entropy[:size]), seed)
        first[e] = seed[0]
        s_hi, s_lo, inc_hi, inc_lo = pcg64.seeded(seed[0], seed[1], seed[2], seed[3])
        streams[e, 0], streams[e, 1], streams[e, 2], streams[e, 3] = s_hi, s_lo, inc_hi, inc_lo
    return streams, first
