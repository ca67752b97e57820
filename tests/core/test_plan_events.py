"""The planner's typed events: their records are the log's and the checkpoint's format."""

from __future__ import annotations

import json

import pytest

from swarmctl.core.graph import LinearCommModel, build_map_graph
from swarmctl.core.plan_events import (
    EmptyPool,
    MasterAssignment,
    MasterChange,
    NoChain,
    OperatorTarget,
    PlanEvent,
    ShortStep,
    TargetDiscovery,
    UavEvent,
    UnreachableOperatorTarget,
)
from swarmctl.core.rounds import PlannerConfig, RoundPlanner, TargetSpec

# (event, its record with the keys in the order the log has always written them)
CASES = [
    (UavEvent("a", "free", False), {"uav": "a", "kind": "free", "applied": False}),
    (UavEvent("a", "leave", True, "battery 20%"),
     {"uav": "a", "kind": "leave", "applied": True, "reason": "battery 20%"}),
    (UavEvent("a", "busy", True, "", 7), {"uav": "a", "kind": "busy", "applied": True, "node": 7}),
    (UavEvent("a", "busy", True, "target task", 7, 3),
     {"uav": "a", "kind": "busy", "applied": True, "reason": "target task", "node": 7, "rounds": 3}),
    (MasterChange("a", "b", "missing"), {"kind": "master_changed", "from": "a", "to": "b", "reason": "missing"}),
    (MasterChange(None, "b", "busy"), {"kind": "master_changed", "from": None, "to": "b", "reason": "busy"}),
    (MasterAssignment("c"), {"kind": "master_set", "uav": "c"}),
    (OperatorTarget(3), {"kind": "operator_target", "node": 3}),
    (UnreachableOperatorTarget(5), {"kind": "operator_target_unreachable", "node": 5}),
    (NoChain(9), {"kind": "no_chain", "node": 9}),
    (EmptyPool(), {"kind": "no_uav_available"}),
    (TargetDiscovery(4, "a", 30.0), {"kind": "target_found", "node": 4, "uav": "a"}),
    (TargetDiscovery(4, None), {"kind": "target_found", "node": 4, "uav": None}),
    (ShortStep("b", 30, 12), {"kind": "short_step", "uav": "b", "planned_node": 30, "node": 12}),
]


@pytest.mark.parametrize("event, record", CASES, ids=[f"{type(e).__name__}-{i}" for i, (e, _) in enumerate(CASES)])
def test_record_is_the_logged_dict_key_order_included(event, record):
    assert list(event.record().items()) == list(record.items())
    assert json.dumps(event.record()) == json.dumps(record)
    back = PlanEvent.from_record(json.loads(json.dumps(record)))
    assert type(back) is type(event) and back.record() == record
    if not isinstance(event, TargetDiscovery):  # the log never had task_s
        assert back == event and hash(back) == hash(event)
    assert type(event).from_record(record) == back


@pytest.mark.parametrize("event, record", CASES, ids=[f"{type(e).__name__}-{i}" for i, (e, _) in enumerate(CASES)])
def test_events_are_typed_values_and_only_their_records_are_dicts(event, record):
    assert event != record and not isinstance(event, dict)
    assert event.record() == record and event.kind == record["kind"]


def test_task_s_is_carried_but_not_recorded():
    assert TargetDiscovery(4, "a", 30.0) != TargetDiscovery(4, "a", 0.0)
    assert PlanEvent.from_record({"kind": "target_found", "node": 4, "uav": "a"}).task_s == 0.0


def test_unknown_or_foreign_records_are_value_errors():
    with pytest.raises(ValueError):
        PlanEvent.from_record({"kind": "explode"})
    with pytest.raises(ValueError):
        NoChain.from_record({"kind": "operator_target", "node": 3})
    with pytest.raises(KeyError):
        PlanEvent.from_record({"kind": "no_chain"})


def test_checkpoint_keeps_pending_events_as_records_and_restores_them_typed():
    g = build_map_graph((20, 20), 5, (2.5, 2.5), (), LinearCommModel(range_m=7.5))
    p = RoundPlanner(g, ("a", "b", "c"), PlannerConfig(policy="lookahead"))
    plan = p.plan()
    p.commit(plan, dict(plan.assignment))
    p.apply_event("b", "busy", 2, reason="operator")
    p.apply_event("c", "free")
    p.set_master("a")
    snap = json.loads(json.dumps(p.snapshot()))
    assert snap["pending"] == [
        {"uav": "b", "kind": "busy", "applied": True, "reason": "operator", "node": p.last_nodes["b"], "rounds": 2},
        {"uav": "c", "kind": "free", "applied": False},
        {"kind": "master_set", "uav": "a"},
    ]
    q = RoundPlanner(g, ("a", "b", "c"), PlannerConfig(policy="lookahead"))
    q.restore(snap)
    assert [type(e) for e in q.plan().events[:3]] == [UavEvent, UavEvent, MasterAssignment]
    assert q.snapshot()["pending"] == []


def test_target_found_carries_the_target_specs_task_s():
    g = build_map_graph((20, 20), 5, (2.5, 2.5), (), LinearCommModel(range_m=7.5))
    target = int(g.nearest_node(7.5, 2.5))
    p = RoundPlanner(g, ("a", "b"), PlannerConfig(policy="lookahead", targets=(TargetSpec(target, None, 42.5),)))
    out = p.commit(p.plan(), {"b": target})  # whatever was planned, b reports the target's node
    found = [e for e in out.events if isinstance(e, TargetDiscovery)]
    assert found == [TargetDiscovery(target, "b", 42.5)]
    assert found[0].record() == {"kind": "target_found", "node": target, "uav": "b"}
