"""NumPy's PCG64 stream, read at any position: a kernel that needs only a few of
many numbers a ``Generator`` would draw computes just those, and the generator
is then moved on past all of them, as if it had drawn them.

PCG64 (O'Neill 2014, as in ``numpy.random.PCG64``) is a 128-bit linear
congruential generator ``s -> a s + inc (mod 2**128)`` whose 64-bit output is
``rotr(hi ^ lo, hi >> 58)`` of the state after the step; a double is the top 53
bits of that output times ``2**-53``, and ``Generator.uniform(low, high)`` is
``low + (high - low) * double``. The state after ``k`` steps is another affine
map of the state, ``a**k s + c_k``, found in ``log2 k`` squarings (Brown,
"Random number generation with arbitrary strides", 1994). A 128-bit number is a
pair ``(hi, lo)`` of uint64; all arithmetic wraps as the C code's does.
"""

import numpy as np

from navexp.kernels.jit import jit, jit_borrowing

_MULT_HI = np.uint64(0x2360ED051FC65DA4)  # PCG_DEFAULT_MULTIPLIER_128
_MULT_LO = np.uint64(0x4385DF649FCCF645)
_M32 = np.uint64(0xFFFFFFFF)
_ZERO = np.uint64(0)
_ONE = np.uint64(1)
_S11 = np.uint64(11)
_S32 = np.uint64(32)
_S58 = np.uint64(58)
_S63 = np.uint64(63)
_S64 = np.uint64(64)
_INV53 = 1.0 / 9007199254740992.0  # 2**-53
_LOW64 = 0xFFFFFFFFFFFFFFFF


@jit
def _mul64(a, b):
    """The full 128-bit product of two uint64, as ``(hi, lo)``."""
    a0 = a & _M32
    a1 = a >> _S32
    b0 = b & _M32
    b1 = b >> _S32
    p00 = a0 * b0
    p01 = a0 * b1
    p10 = a1 * b0
    mid = (p00 >> _S32) + (p01 & _M32) + (p10 & _M32)
    return a1 * b1 + (p01 >> _S32) + (p10 >> _S32) + (mid >> _S32), (mid << _S32) | (p00 & _M32)


@jit
def _mul128(a_hi, a_lo, b_hi, b_lo):
    """``a * b mod 2**128``."""
    hi, lo = _mul64(a_lo, b_lo)
    return hi + a_hi * b_lo + a_lo * b_hi, lo


@jit
def _add128(a_hi, a_lo, b_hi, b_lo):
    """``a + b mod 2**128``."""
    lo = a_lo + b_lo
    carry = _ONE if lo < a_lo else _ZERO
    return a_hi + b_hi + carry, lo


@jit
def stride(inc_hi, inc_lo, steps):
    """The map ``s -> m s + c`` that moves a state ``steps`` steps on, as
    ``(m_hi, m_lo, c_hi, c_lo)``."""
    m_hi, m_lo, c_hi, c_lo = _ZERO, _ONE, _ZERO, _ZERO  # the identity
    a_hi, a_lo, b_hi, b_lo = _MULT_HI, _MULT_LO, inc_hi, inc_lo  # one step
    k = steps
    while k > 0:
        if k & _ONE:
            m_hi, m_lo = _mul128(m_hi, m_lo, a_hi, a_lo)
            c_hi, c_lo = _mul128(c_hi, c_lo, a_hi, a_lo)
            c_hi, c_lo = _add128(c_hi, c_lo, b_hi, b_lo)
        # the map of twice the steps: a -> a a, b -> (a + 1) b
        p_hi, p_lo = _add128(a_hi, a_lo, _ZERO, _ONE)
        b_hi, b_lo = _mul128(p_hi, p_lo, b_hi, b_lo)
        a_hi, a_lo = _mul128(a_hi, a_lo, a_hi, a_lo)
        k >>= _ONE
    return m_hi, m_lo, c_hi, c_lo


@jit
def moved(s_hi, s_lo, m_hi, m_lo, c_hi, c_lo):
    """The state ``m s + c`` (a map from :func:`stride`)."""
    hi, lo = _mul128(m_hi, m_lo, s_hi, s_lo)
    return _add128(hi, lo, c_hi, c_lo)


@jit
def skip(s_hi, s_lo, inc_hi, inc_lo, steps):
    """The state ``steps`` steps after ``s``."""
    return moved(s_hi, s_lo, *stride(inc_hi, inc_lo, steps))


@jit
def step(s_hi, s_lo, inc_hi, inc_lo):
    """The next state."""
    hi, lo = _mul128(_MULT_HI, _MULT_LO, s_hi, s_lo)
    return _add128(hi, lo, inc_hi, inc_lo)


@jit
def seeded(state_hi, state_lo, seq_hi, seq_lo):
    """State and increment ``(s_hi, s_lo, inc_hi, inc_lo)`` of a PCG64 seeded with
    ``state`` and ``seq`` (``pcg_setseq_128_srandom_r``, as ``PCG64(seed_sequence)``
    does with the first four uint64 the sequence generates)."""
    inc_hi = (seq_hi << _ONE) | (seq_lo >> _S63)
    inc_lo = (seq_lo << _ONE) | _ONE
    s_hi, s_lo = step(_ZERO, _ZERO, inc_hi, inc_lo)
    s_hi, s_lo = _add128(s_hi, s_lo, state_hi, state_lo)
    s_hi, s_lo = step(s_hi, s_lo, inc_hi, inc_lo)
    return s_hi, s_lo, inc_hi, inc_lo


@jit
def output(s_hi, s_lo):
    """The 64-bit output of the step that reached state ``s``."""
    x = s_hi ^ s_lo
    rot = s_hi >> _S58
    return (x >> rot) | (x << ((_S64 - rot) & _S63))


@jit
def double(s_hi, s_lo):
    """The double in [0, 1) drawn at the step that reached state ``s``."""
    return float(output(s_hi, s_lo) >> _S11) * _INV53


@jit
def uint32(s_hi, s_lo, inc_hi, inc_lo, has_half, half):
    """NumPy's ``next_uint32`` of PCG64: the buffered upper half of the last 64-bit
    output if there is one, else the lower half of a new one (its upper half buffered).
    Returns ``(value, s_hi, s_lo, has_half, half)``."""
    if has_half:
        return half, s_hi, s_lo, False, _ZERO
    s_hi, s_lo = step(s_hi, s_lo, inc_hi, inc_lo)
    out = output(s_hi, s_lo)
    return out & _M32, s_hi, s_lo, True, out >> _S32


@jit
def bounded(s_hi, s_lo, inc_hi, inc_lo, has_half, half, span):
    """``Generator.integers(0, span + 1)`` for ``0 <= span < 2**32 - 1`` (Lemire's
    rejection on 32-bit draws, as NumPy's ``buffered_bounded_lemire_uint32``; no draw
    when ``span`` is 0). Returns ``(value, s_hi, s_lo, has_half, half)``."""
    if span == 0:
        return _ZERO, s_hi, s_lo, has_half, half
    excl = np.uint64(span) + _ONE
    x, s_hi, s_lo, has_half, half = uint32(s_hi, s_lo, inc_hi, inc_lo, has_half, half)
    m = x * excl
    leftover = m & _M32
    if leftover < excl:
        threshold = (_M32 - np.uint64(span)) % excl
        while leftover < threshold:
            x, s_hi, s_lo, has_half, half = uint32(s_hi, s_lo, inc_hi, inc_lo, has_half, half)
            m = x * excl
            leftover = m & _M32
    return m >> _S32, s_hi, s_lo, has_half, half


def stream_of(rng: np.random.Generator) -> np.ndarray:
    """``rng``'s PCG64 state and increment as four uint64 words ``(s_hi, s_lo, inc_hi,
    inc_lo)``, for a kernel to read the stream from (``rng`` itself is not moved).

    Raises
    ------
    TypeError
        When ``rng`` does not draw from a PCG64 (``numpy.random.default_rng`` does).
    """
    if type(rng.bit_generator) is not np.random.PCG64:
        raise TypeError(f"needs a Generator on PCG64, not {type(rng.bit_generator).__name__}")
    state = rng.bit_generator.state["state"]
    s, inc = state["state"], state["inc"]
    return np.array([s >> 64, s & _LOW64, inc >> 64, inc & _LOW64], dtype=np.uint64)


@jit_borrowing
def skip_words(words, steps):
    """Move the stream ``words`` (from :func:`stream_of`) ``steps`` steps on, in place."""
    words[0], words[1] = skip(words[0], words[1], words[2], words[3], np.uint64(steps))


def set_stream(rng: np.random.Generator, words: np.ndarray) -> None:
    """Put ``rng``'s PCG64 at the stream ``words`` (as from :func:`stream_of`), with no
    buffered 32-bit half, as a newly seeded generator is."""
    rng.bit_generator.state = {
        "bit_generator": "PCG64",
        "state": {
            "state": (int(words[0]) << 64) | int(words[1]),
            "inc": (int(words[2]) << 64) | int(words[3]),
        },
        "has_uint32": 0,
        "uinteger": 0,
    }


def skip_draws(rng: np.random.Generator, steps: int) -> None:
    """Move ``rng`` on as if it had drawn ``steps`` doubles, keeping its buffered
    32-bit half (which ``PCG64.advance`` drops, and drawing doubles keeps)."""
    bit_generator = rng.bit_generator
    buffered = bit_generator.state
    bit_generator.advance(steps)
    if buffered["has_uint32"]:
        full = bit_generator.state
        full["has_uint32"], full["uinteger"] = buffered["has_uint32"], buffered["uinteger"]
        bit_generator.state = full
