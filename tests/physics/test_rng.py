"""Per-vehicle random streams: distribution, independence from the batch, seeding, no-JIT parity."""

from __future__ import annotations

import os
import subprocess
import sys

import numpy as np
import pytest
from numba import njit
from scipy import stats

from tvc_gym.physics import rng


@njit(cache=False)
def _draw(states, count):
    out = np.empty((states.shape[0], count))
    for i in range(states.shape[0]):
        for k in range(count):
            out[i, k] = rng.next_normal(states, i)
    return out


def test_normals_pass_distribution_tests():
    """Kolmogorov-Smirnov against N(0, 1) and the first four moments on 400 k draws."""
    draws = _draw(rng.seed_streams([12345], "test"), 400_000)[0]
    assert stats.kstest(draws, "norm").pvalue > 1e-3
    # Standard errors at n = 4e5: mean 1.6e-3, variance 2.2e-3, skew 3.9e-3, kurtosis 7.7e-3 (x 5).
    assert abs(draws.mean()) < 8e-3
    assert abs(draws.var() - 1.0) < 1.2e-2
    assert abs(stats.skew(draws)) < 2e-2
    assert abs(stats.kurtosis(draws)) < 4e-2


def test_normal_probabilities_in_every_ziggurat_region():
    """4 M draws binned at the ziggurat's own layer edges, its wedges and its tail: a chi-square
    test against the exact normal probabilities (p > 1e-4), and the tails beyond R = 3.44 and
    beyond 4.5 each within 5 sigma of the expected count (2300 and 27)."""
    n = 4_000_000
    draws = _draw(rng.seed_streams([99], "test-tail"), n)[0]
    edges = np.concatenate([[-np.inf], -np.linspace(4.5, 0.05, 60), [0.0]])
    edges = np.concatenate([edges, -edges[-2::-1]])
    counts = np.histogram(draws, edges)[0]
    expected = n * np.diff(stats.norm.cdf(edges))
    assert stats.chisquare(counts, expected).pvalue > 1e-4
    for r in (3.442619855899, 4.5):
        tail = np.count_nonzero(np.abs(draws) > r)
        mean = n * 2.0 * stats.norm.sf(r)
        assert abs(tail - mean) < 5.0 * np.sqrt(mean)
    assert np.count_nonzero(draws > 0) == pytest.approx(n / 2, abs=5 * np.sqrt(n / 4))


def test_successive_draws_uncorrelated():
    draws = _draw(rng.seed_streams([3], "test"), 200_000)[0]
    for lag in (1, 2, 7):
        assert abs(np.corrcoef(draws[:-lag], draws[lag:])[0, 1]) < 0.012  # 5 sigma at n = 2e5


def test_vehicle_stream_independent_of_batch():
    """Vehicle i's draws depend on its own seed only: a batch equals single runs."""
    batch = _draw(rng.seed_streams([5, 9, 11], "wind"), 50)
    for i, seed in enumerate([5, 9, 11]):
        np.testing.assert_array_equal(batch[i], _draw(rng.seed_streams([seed], "wind"), 50)[0])


def test_streams_differ_by_seed_and_name():
    a = _draw(rng.seed_streams([1], "wind"), 20)
    assert not np.array_equal(a, _draw(rng.seed_streams([2], "wind"), 20))
    assert not np.array_equal(a, _draw(rng.seed_streams([1], "sensors"), 20))
    assert rng.seed_streams([1, 2], "x", count=4).shape == (2, 4)


@pytest.mark.parametrize("bad", [-1, 1.5, "3"])
def test_bad_seed_rejected(bad):
    with pytest.raises((ValueError, TypeError)):
        rng.seed_streams([bad], "x")


def test_uniform_in_half_open_unit_interval():
    states = rng.seed_streams([0], "u")
    values = np.array([rng.next_uniform(states, 0) for _ in range(10_000)])
    assert values.min() > 0.0 and values.max() <= 1.0


def test_plain_python_gives_identical_draws():
    """NUMBA_DISABLE_JIT=1 reproduces the compiled stream bit for bit, without warnings."""
    code = (
        "import numpy as np; from tvc_gym.physics import rng\n"
        "s = rng.seed_streams([4, 5], 'x'); out = np.empty(2)\n"
        "for _ in range(3): rng.fill_normal(s, out)\n"
        "print(repr(out.tolist()), repr(s.tolist()))\n"
    )
    env = dict(os.environ, NUMBA_DISABLE_JIT="1")
    result = subprocess.run(
        [sys.executable, "-W", "error", "-c", code], env=env, capture_output=True, text=True
    )
    assert result.returncode == 0, result.stderr
    states = rng.seed_streams([4, 5], "x")
    out = np.empty(2)
    for _ in range(3):
        rng.fill_normal(states, out)
    assert result.stdout.strip() == f"{out.tolist()!r} {states.tolist()!r}"


def test_seeding_neighbouring_seeds_gives_unrelated_streams():
    """Seeds 0..19999 under two names: all 40 000 start states distinct, and the first uniform of
    each stream is uniform across seeds (KS) and uncorrelated between neighbouring seeds and
    between the two names (|r| < 4.5 / sqrt(n) = 0.032, a 4.5-sigma bound)."""
    seeds = np.arange(20_000)
    a = rng.seed_streams(seeds, "alpha")
    b = rng.seed_streams(seeds, "beta")
    assert np.unique(np.concatenate([a, b])).size == 2 * seeds.size
    first_a = np.array([rng.next_uniform(a, i) for i in range(seeds.size)])
    first_b = np.array([rng.next_uniform(b, i) for i in range(seeds.size)])
    assert stats.kstest(first_a, "uniform").pvalue > 1e-3
    bound = 4.5 / np.sqrt(seeds.size)
    assert abs(np.corrcoef(first_a[:-1], first_a[1:])[0, 1]) < bound
    assert abs(np.corrcoef(first_a, first_b)[0, 1]) < bound


def test_seed_arrays_equal_seed_lists_and_columns_differ():
    seeds = [0, 7, 2**63 + 5]
    lists = rng.seed_streams(seeds, "s", count=3)
    np.testing.assert_array_equal(rng.seed_streams(np.array(seeds, dtype=np.uint64), "s", 3), lists)
    np.testing.assert_array_equal(rng.seed_streams(np.array([0, 7]), "s", 3), lists[:2])
    assert np.unique(lists).size == lists.size
    with pytest.raises(ValueError):
        rng.seed_streams([2**64], "s")
    with pytest.raises(ValueError):
        rng.seed_streams(np.array([-3]), "s")
