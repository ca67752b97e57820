"""VisitCounts: what a round counts, and the cost term the chain solvers read."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from swarmctl.core.coverage import VisitCounts


def test_add_round_counts_each_distinct_non_base_node_once():
    v = VisitCounts(6, base=2)
    counted = v.add_round([5, 2, 1, 5, 2])
    assert counted == (1, 5)
    assert v.total.tolist() == [0, 1, 0, 0, 0, 1]
    assert v.add_round([]) == ()
    assert v.total.tolist() == [0, 1, 0, 0, 0, 1]


def test_base_is_never_a_target_and_never_counted():
    mask = np.ones(4, dtype=bool)
    v = VisitCounts(4, base=0, target_mask=mask)
    assert not v.targets()[0]
    assert mask[0]  # the caller's mask is not modified
    for _ in range(3):
        v.add_round([0, 0])
    assert v.total[0] == 0


def test_covered_reads_only_targets_and_min_visits():
    v = VisitCounts(5, base=0, target_mask=np.array([1, 1, 1, 0, 1], dtype=bool))
    v.add_round([1, 2, 4])
    assert v.covered(1)  # node 3 is no target (beyond K hops), base excluded
    assert not v.covered(2)
    v.add_round([1, 2])
    assert not v.covered(2)
    v.add_round([4, 3])
    assert v.covered(2)


def test_edge_weights_are_c_comm_plus_beta_times_destination_count():
    v = VisitCounts(3, base=0)
    v.add_round([1])
    v.add_round([1, 2])
    c = np.array([1.0, 2.0, 3.0, 4.0])
    dest = np.array([1, 2, 0, 1])
    assert v.edge_weights(c, dest, 0.5).tolist() == [1 + 0.5 * 2, 2 + 0.5 * 1, 3.0, 4 + 0.5 * 2]
    w0 = v.edge_weights(c, dest, 0.0)
    assert w0.tolist() == c.tolist()
    w0[0] = 99  # a copy: the graph's c_comm stays intact
    assert c[0] == 1.0


def test_normalise_subtracts_the_targets_minimum():
    v = VisitCounts(4, base=0, normalise=True)
    for _ in range(3):
        v.add_round([1, 2, 3])
    v.add_round([1])
    assert v.cost_counts().tolist() == [0, 1, 0, 0]
    assert v.total.tolist() == [0, 4, 3, 3]  # coverage still reads the totals


def test_normalise_never_goes_negative_for_nodes_outside_the_targets():
    # node 3 is beyond K hops: never a target, stays at 0 visits below the targets' minimum 2
    v = VisitCounts(4, base=0, normalise=True, target_mask=np.array([1, 1, 1, 0], dtype=bool))
    v.add_round([1, 2])
    v.add_round([1, 2])
    cc = v.cost_counts()
    assert cc.tolist() == [0, 0, 0, 0]
    assert (v.edge_weights(np.ones(3), np.array([1, 2, 3]), 1.0) >= 0).all()


def test_window_counts_only_the_last_rounds():
    v = VisitCounts(4, base=0, window_rounds=2)
    v.add_round([1])
    v.add_round([1, 2])
    v.add_round([3])
    assert v.cost_counts().tolist() == [0, 1, 1, 1]  # round 1's visit of node 1 fell out
    assert v.total.tolist() == [0, 2, 1, 1]


@settings(max_examples=100, deadline=None)
@given(rounds=st.lists(st.lists(st.integers(0, 7), max_size=5), max_size=30),
       window=st.one_of(st.none(), st.integers(1, 6)), normalise=st.booleans())
def test_snapshot_restore_and_window_match_a_recount(rounds, window, normalise):
    v = VisitCounts(8, base=0, normalise=normalise, window_rounds=window)
    for r in rounds:
        v.add_round(r)
    # independent recount
    total = np.zeros(8, dtype=np.int64)
    for r in rounds:
        for n in set(r) - {0}:
            total[n] += 1
    assert v.total.tolist() == total.tolist()
    recent = rounds[-window:] if window else rounds
    if window is not None:
        win = np.zeros(8)
        for r in recent:
            for n in set(r) - {0}:
                win[n] += 1
        expected = win
    else:
        expected = total.astype(float)
    if normalise:
        expected = np.maximum(expected - expected[1:].min(), 0)
        expected[0] = 0
    assert v.cost_counts().tolist() == pytest.approx(expected.tolist())
    w = VisitCounts(8, base=0, normalise=normalise, window_rounds=window)
    w.restore(v.snapshot())
    assert w.total.tolist() == v.total.tolist()
    assert w.cost_counts().tolist() == v.cost_counts().tolist()
    w.add_round([1, 2, 3])
    v.add_round([1, 2, 3])
    assert w.cost_counts().tolist() == v.cost_counts().tolist()
