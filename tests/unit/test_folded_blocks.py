"""dem._jit.folded: the order in which a parallel step kernel's threads take their blocks."""

import numpy as np
import pytest

from sleeperstudy.dem._jit import folded


@pytest.mark.parametrize("n", [1, 2, 7, 106, 107])
def test_folded_visits_every_block_once(n):
    assert sorted(folded(q, n) for q in range(n)) == list(range(n))


@pytest.mark.parametrize("threads", [2, 3, 4])
def test_folded_shares_a_density_gradient_evenly_among_contiguous_thread_ranges(threads):
    # cost of block b rising along the sort order, as listed pairs fall from a bed's floor to
    # its top (56 : 44 between the bench bed's halves); numba's static schedule gives thread t
    # the iterations [t n / T, (t + 1) n / T)
    n = 106
    cost = np.linspace(1.3, 0.7, n)
    edges = np.linspace(0, n, threads + 1).round().astype(int)
    plain = [cost[a:b].sum() for a, b in zip(edges[:-1], edges[1:])]
    fold = [sum(cost[folded(q, n)] for q in range(a, b)) for a, b in zip(edges[:-1], edges[1:])]
    assert max(plain) / np.mean(plain) > 1.1  # contiguous ranges: the first thread waits
    assert max(fold) / np.mean(fold) < 1.03  # folded: even to a block or two (1.003, 1.016, 1.025)
