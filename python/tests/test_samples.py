"""mbkin.samples: Monte-Carlo values by the library's counter-based generator, checked against an
independent Philox4x32-10 written here in Python integers (Salmon et al. 2011, and Random123's
known-answer vectors), the exact conversions of mbkin/batch/samples.hpp computed with rationals,
the moments of the distributions, and a sweep of the backhoe over the samples."""

from fractions import Fraction

import numpy as np
import pytest

import mbkin

from conftest import model

M32 = 0xFFFFFFFF


def philox4x32_10(ctr, key):
    """Philox4x32-10 (Random123's philox4x32_R, R = 10) in Python integers."""
    c = list(ctr)
    k0, k1 = key
    for r in range(10):
        if r > 0:
            k0 = (k0 + 0x9E3779B9) & M32
            k1 = (k1 + 0xBB67AE85) & M32
        p0 = 0xD2511F53 * c[0]
        p1 = 0xCD9E8D57 * c[2]
        c = [((p1 >> 32) ^ c[1] ^ k0) & M32, p1 & M32, ((p0 >> 32) ^ c[3] ^ k1) & M32, p0 & M32]
    return c


def test_philox_oracle_matches_random123_known_answers():
    # Random123 kat_vectors, philox4x32 10 rounds
    assert philox4x32_10([0, 0, 0, 0], [0, 0]) == [0x6627E8D5, 0xE169C58D, 0xBC57AC4C, 0x9B00DBD8]
    assert philox4x32_10([M32] * 4, [M32, M32]) == [0x408F276D, 0x41C83B0E, 0xA20BC7C6, 0x6D5451FD]
    assert philox4x32_10([0x243F6A88, 0x85A308D3, 0x13198A2E, 0x03707344], [0xA4093822, 0x299F31D0]) == [
        0xD16CFE09, 0x94FDCCEB, 0x5001E420, 0x24126EA1]


def uniform_oracle(seed, k, j, lo, hi):
    """Value k of entry j, uniform on [lo, hi]: fma(hi - lo, x, lo) rounded once, x the top 53 of
    Philox's first 64 bits at counter (k, j) times 2^-53 (exact)."""
    c = philox4x32_10([k & M32, k >> 32, j, 0], [seed & M32, seed >> 32])
    x = Fraction(((c[0] << 32) | c[1]) >> 11, 1 << 53)
    width = hi - lo  # a double subtraction, as the C++ does
    return float(Fraction(width) * x + Fraction(lo))  # one rounding: the fma


def test_uniform_samples_are_the_generators_bits():
    seed = 0x123456789ABCDEF0
    s = mbkin.samples(200, {"boom cylinder": ("uniform", 1.4, 1.9), "t": ("uniform", -3.0, 7.0)}, seed=seed)
    assert list(s) == ["boom cylinder", "t"]
    for j, (name, (lo, hi)) in enumerate([("boom cylinder", (1.4, 1.9)), ("t", (-3.0, 7.0))]):
        for k in range(200):
            assert s[name][k] == uniform_oracle(seed, k, j, lo, hi), (name, k)
    # a value does not depend on the count, nor on what follows it
    assert np.array_equal(mbkin.samples(50, {"a": ("uniform", 1.4, 1.9)}, seed=seed)["a"], s["boom cylinder"][:50])


def test_samples_are_reproducible_and_distributed():
    d = {"u": ("uniform", -1.0, 3.0), "n": ("normal", 2.0, 0.5)}
    a = mbkin.samples(100_000, d, seed=7)
    b = mbkin.samples(100_000, d, seed=7)
    c = mbkin.samples(100_000, d, seed=8)
    assert np.array_equal(a["u"], b["u"]) and np.array_equal(a["n"], b["n"])
    assert not np.array_equal(a["u"], c["u"])
    u, n = a["u"], a["n"]
    assert u.min() >= -1.0 and u.max() <= 3.0
    # means within 5 standard errors: uniform sd 4 / sqrt(12), normal sd 0.5
    se = 1 / np.sqrt(len(u))
    assert abs(u.mean() - 1.0) < 5 * (4 / np.sqrt(12)) * se
    assert abs(n.mean() - 2.0) < 5 * 0.5 * se
    assert abs(n.std() - 0.5) < 5 * 0.5 * se  # the sd's standard error is about sd / sqrt(2N)
    assert abs(np.mean(np.abs(n - 2.0) < 0.5) - 0.6827) < 0.01  # within one sd


def test_bad_descriptions_are_named():
    with pytest.raises(ValueError, match="'x': a uniform distribution needs low <= high"):
        mbkin.samples(10, {"x": ("uniform", 2.0, 1.0)})
    with pytest.raises(ValueError, match="'x': a normal distribution needs sd >= 0"):
        mbkin.samples(10, {"x": ("normal", 0.0, -1.0)})
    with pytest.raises(ValueError, match="unknown distribution 'beta': uniform or normal"):
        mbkin.samples(10, {"x": ("beta", 0.0, 1.0)})
    with pytest.raises(ValueError, match="count must be 0 or more"):
        mbkin.samples(-1, {"x": ("uniform", 0.0, 1.0)})
    with pytest.raises(TypeError, match="keyed by names"):
        mbkin.samples(10, {3: ("uniform", 0.0, 1.0)})
    with pytest.raises(ValueError, match="above max_bytes"):
        mbkin.samples(10**9, {"x": ("uniform", 0.0, 1.0)}, max_bytes=1e6)
    assert len(mbkin.samples(0, {"x": ("uniform", 0.0, 1.0)})["x"]) == 0


def test_a_sweep_over_samples_solves_every_pose_as_the_table():
    """The samples are a sweep's table: the same poses as the same numbers given by hand."""
    m = mbkin.load(model("backhoe.json"))
    s = mbkin.samples(200, {"boom cylinder": ("uniform", 1.5, 1.8), "arm cylinder": ("uniform", 1.6, 1.9),
                            "bucket cylinder": ("uniform", 1.2, 1.4)}, seed=2026)
    sw = m.sweep(s)
    assert sw.solved == 200
    same = m.sweep({k: np.array(v) for k, v in s.items()})
    assert np.array_equal(sw.q, same.q)
