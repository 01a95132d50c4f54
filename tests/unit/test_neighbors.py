"""The cell-list neighbour table equals an O(N^2) brute-force search."""
import numpy as np
import pytest

from sphdem.neighbors import (NeighborTable, brute_force_pairs, cell_ids, counting_sort, make_grid)


def table_pairs(pos, cutoff, lo, hi, periodic, dim, capacity=48):
    grid = make_grid(pos, cutoff, lo, hi, periodic, dim)
    ids = cell_ids(pos, grid.origin, grid.cell_size, grid.shape, grid.box_length)
    order, start = counting_sort(ids, grid.count)
    nbr = NeighborTable(capacity)
    nbr.build(pos, pos, grid, order, start, cutoff, exclude_self=True)
    pairs = set()
    for i in range(len(pos)):
        for k in range(nbr.counts[i]):
            pairs.add((i, int(nbr.table[i, k])))
    return pairs, grid, nbr


@pytest.mark.parametrize("dim,periodic", [(2, (False, False, False)), (2, (True, False, True)),
                                          (3, (False, False, False)), (3, (True, True, False)),
                                          (3, (True, True, True))])
def test_cell_list_equals_brute_force(dim, periodic):
    rng = np.random.default_rng(dim + 7 * sum(periodic))
    n = 600 if dim == 2 else 1500
    lo = np.zeros(3)
    hi = np.array([1.0, 0.8 if dim == 3 else 0.0, 0.9])
    pos = rng.uniform(lo, hi, size=(n, 3))
    if dim == 2:
        pos[:, 1] = 0.0
    periodic = np.array(periodic)
    if dim == 2:
        periodic[1] = False
    cutoff = 0.11
    pairs, grid, _ = table_pairs(pos, cutoff, lo, hi, periodic, dim)
    box = np.where(periodic, hi - lo, 0.0)
    expected = brute_force_pairs(pos, cutoff, box)
    assert len(expected) > 5 * n  # a meaningful test: many pairs, some across the periodic faces
    assert pairs == expected


def test_small_capacity_grows_instead_of_dropping():
    rng = np.random.default_rng(3)
    pos = np.zeros((400, 3))
    pos[:, [0, 2]] = rng.uniform(0, 0.3, size=(400, 2))
    pairs, _, nbr = table_pairs(pos, 0.1, np.zeros(3), np.array([0.3, 0, 0.3]),
                                np.zeros(3, bool), 2, capacity=4)
    assert nbr.capacity > 4
    assert pairs == brute_force_pairs(pos, 0.1, np.zeros(3))


def test_counting_sort_is_stable_and_complete():
    ids = np.array([3, 1, 3, 0, 1, 2, 3])
    order, start = counting_sort(ids, 4)
    assert order.tolist() == [3, 1, 4, 5, 0, 2, 6]
    assert start.tolist() == [0, 1, 3, 4, 7]


def test_short_periodic_axis_is_refused():
    pos = np.zeros((10, 3))
    with pytest.raises(ValueError, match="periodic axis 0"):
        make_grid(pos, 0.4, np.zeros(3), np.array([1.0, 0, 1.0]), np.array([True, False, False]), 2)
