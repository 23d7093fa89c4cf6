"""NumPy's random streams computed in kernels: PCG64 at any position, SeedSequence
hashing and PCG64 seeding, each checked against NumPy's own objects."""

import numpy as np
import pytest

from navexp.kernels import pcg64
from navexp.kernels.jit import jit
from navexp.kernels.seed_sequence import run_entropy, spawned_streams


@jit
def _doubles_from(words, first, count, low, high):
    """``count`` uniforms in [low, high) from draw ``first`` on: a skip, then steps."""
    s_hi, s_lo = pcg64.skip(words[0], words[1], words[2], words[3], np.uint64(first))
    out = np.empty(count)
    for k in range(count):
        s_hi, s_lo = pcg64.step(s_hi, s_lo, words[2], words[3])
        out[k] = low + (high - low) * pcg64.double(s_hi, s_lo)
    return out


def _generators(seed, buffered):
    """Two generators in the same state; ``buffered``: holding a 32-bit half."""
    pair = [np.random.default_rng(seed), np.random.default_rng(seed)]
    if buffered:
        for g in pair:
            g.integers(0, 5)  # a bounded draw below 2**32 takes a 32-bit half
    return pair


@jit
def _integers_and_doubles(words, has_half, half, span, count):
    """``count`` rounds of ``bounded(span)`` then one double, from stream ``words``; the
    draws and the final ``(s_hi, s_lo, has_half, half)``."""
    s_hi, s_lo, inc_hi, inc_lo = words[0], words[1], words[2], words[3]
    ints = np.empty(count, dtype=np.uint64)
    doubles = np.empty(count)
    for k in range(count):
        ints[k], s_hi, s_lo, has_half, half = pcg64.bounded(
            s_hi, s_lo, inc_hi, inc_lo, has_half, half, np.uint64(span)
        )
        s_hi, s_lo = pcg64.step(s_hi, s_lo, inc_hi, inc_lo)
        doubles[k] = pcg64.double(s_hi, s_lo)
    return ints, doubles, (s_hi, s_lo, has_half, half)


# spans: none drawn (0), small, one that rejects half its 32-bit draws (2**31), the largest
@pytest.mark.parametrize("span", [0, 4, 999, 2**31, 2**32 - 2])
@pytest.mark.parametrize("buffered", [False, True])
def test_bounded_draws_are_numpys_integers(span, buffered):
    rng, ref = _generators(11, buffered)
    state = rng.bit_generator.state
    ints, doubles, (s_hi, s_lo, has_half, half) = _integers_and_doubles(
        pcg64.stream_of(rng), bool(state["has_uint32"]), np.uint64(state["uinteger"]), span, 400
    )
    want = [(ref.integers(7, 7 + span + 1), ref.random()) for _ in range(400)]
    np.testing.assert_array_equal(ints.astype(np.int64) + 7, [w[0] for w in want])
    np.testing.assert_array_equal(doubles, [w[1] for w in want])
    end = ref.bit_generator.state
    assert (int(s_hi) << 64 | int(s_lo)) == end["state"]["state"]
    assert int(has_half) == end["has_uint32"]
    assert not has_half or int(half) == end["uinteger"]


@pytest.mark.parametrize("buffered", [False, True])
@pytest.mark.parametrize("seed", [0, 1, 2**40 + 17])
def test_the_pcg64_stream_gives_numpys_draws_at_any_position(seed, buffered):
    rng, ref = _generators(seed, buffered)
    assert rng.bit_generator.state["has_uint32"] == int(buffered)
    words = pcg64.stream_of(rng)
    want = ref.uniform(-3.0, 7.5, 3000)
    np.testing.assert_array_equal(_doubles_from(words, 0, 3000, -3.0, 7.5), want)
    for first in (1, 63, 64, 1000, 2999):  # a skip of any length, then a step
        assert _doubles_from(words, first, 1, -3.0, 7.5)[0] == want[first]
    # moved past 3000 doubles unread, the generator goes on as the one that drew them,
    # in doubles and in 32-bit draws (its buffered half kept)
    pcg64.skip_draws(rng, 3000)
    np.testing.assert_array_equal(rng.integers(0, 7, 5), ref.integers(0, 7, 5))
    np.testing.assert_array_equal(rng.random(5), ref.random(5))


def test_skipped_words_are_the_generators_state():
    rng = np.random.default_rng(5)
    words = pcg64.stream_of(rng)
    rng.random(12345)
    pcg64.skip_words(words, 12345)
    np.testing.assert_array_equal(words, pcg64.stream_of(rng))


def test_a_stream_is_read_from_pcg64_only():
    with pytest.raises(TypeError, match="PCG64"):
        pcg64.stream_of(np.random.Generator(np.random.MT19937(0)))


def test_set_stream_gives_a_newly_seeded_generator():
    ref = np.random.default_rng(11)
    rng = np.random.default_rng(3)
    rng.integers(0, 5)  # a buffered half that must not survive
    pcg64.set_stream(rng, pcg64.stream_of(ref))
    assert rng.bit_generator.state == ref.bit_generator.state


@pytest.mark.parametrize(
    "entropy",
    [[0, 0], [0, 5], [7, 2**62 + 12345], [2**40 + 3, 2**33], [2**63 - 1] * 2, [2**63 - 1] * 3],
)
def test_spawned_streams_are_numpys_seed_sequences(entropy):
    # the last entropy has 6 words: more than the pool, which SeedSequence mixes in after
    episodes = np.array([0, 1, 2, 777, 2**32 - 1, 2**32, 2**32 + 1, 10**12, 2**63 - 1])
    streams, first = spawned_streams(run_entropy(entropy), episodes)
    for e, words, word in zip(episodes, streams, first, strict=True):
        seq = np.random.SeedSequence(entropy, spawn_key=(int(e),))
        ref = np.random.default_rng(seq)
        np.testing.assert_array_equal(words, pcg64.stream_of(ref))
        assert word == seq.generate_state(1, np.uint64)[0]


def test_run_entropy_refuses_negative_words():
    with pytest.raises(ValueError, match="non-negative"):
        run_entropy([1, -1])
