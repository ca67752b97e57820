"""certified_round: the flight's choice between the policy's round and the planner's other rounds
(short steps), on a fake transition rule that grades each set of goals as told."""

from __future__ import annotations

from collections.abc import Iterator, Mapping

from swarmctl.core.rounds import RoundPlan
from swarmctl.core.transition import Point, Stage, TransitionPlan, plan_transition
from swarmctl.core.transition_assign import certified_round, grade

UAVS = ("a", "b")
START: dict[str, Point] = {"a": (0.0, 0.0, 10.0), "b": (1.0, 0.0, 12.0)}


def plan(master_node: int, spare_node: int) -> RoundPlan:
    return RoundPlan(0, "a", master_node, (0, master_node), {"a": master_node, "b": spare_node}, (), (spare_node,),
                     UAVS, 1.0, 1.0, 1.0, "test")


def goal_of(u: str, n: int) -> Point:
    return float(n), 0.0, 10.0


def rule_for(outcomes: Mapping[int, tuple[str, bool, bool]]):  # type: ignore[no-untyped-def]
    """A transition rule judging a move by the master's goal node alone: (rule, everyone, mesh)."""
    asked: list[int] = []

    def rule(start: Mapping[str, Point], goals: Mapping[str, Point], walk: bool) -> TransitionPlan:
        node = int(goals["a"][0])
        asked.append(node)
        r, everyone, mesh = outcomes[node]
        return TransitionPlan((Stage(tuple(goals), dict(goals), {}),), r, everyone=everyone, mesh=mesh)  # type: ignore[arg-type]
    return rule, asked


def drawn(plans: list[RoundPlan], seen: list[int]) -> Iterator[RoundPlan]:
    for p in plans:
        seen.append(p.master_node or -1)
        yield p


def test_a_round_that_keeps_everyone_draws_no_other() -> None:
    rule, _ = rule_for({5: ("direct", True, True)})
    seen: list[int] = []
    got, moves = certified_round(plan(5, 6), drawn([plan(7, 6)], seen), START, goal_of, rule)
    assert got.master_node == 5 and grade(moves) == 2 and seen == []


def test_the_first_other_round_that_keeps_everyone_wins() -> None:
    # the policy's round keeps the master's chain alone (a spare would drop out); the first
    # short step is no better, the second keeps everyone, the third is never drawn
    rule, _ = rule_for({5: ("direct", False, True), 7: ("staged", False, True), 8: ("direct", True, True),
                        9: ("direct", True, True)})
    seen: list[int] = []
    got, moves = certified_round(plan(5, 6), drawn([plan(7, 6), plan(8, 6), plan(9, 6)], seen), START, goal_of, rule)
    assert got.master_node == 8 and grade(moves) == 2 and seen == [7, 8]


def test_an_other_round_may_not_leave_a_uav_out_of_the_mesh() -> None:
    # the short step is graded 'everyone' only because its own nodes leave the spare unjoined
    # (nothing to keep): the policy's round, whose nodes join everyone, is flown
    rule, _ = rule_for({5: ("direct", False, True), 7: ("direct", False, False)})
    got, moves = certified_round(plan(5, 6), iter([plan(7, 6)]), START, goal_of, rule)
    assert got.master_node == 5 and grade(moves) == 1


def test_when_nothing_keeps_everyone_the_best_graded_is_flown() -> None:
    rule, _ = rule_for({5: ("uncertified", False, True), 7: ("uncertified", False, True), 8: ("direct", False, True)})
    got, moves = certified_round(plan(5, 6), iter([plan(7, 6), plan(8, 6)]), START, goal_of, rule)
    assert got.master_node == 8 and grade(moves) == 1


def folder(result: TransitionPlan | None):  # type: ignore[no-untyped-def]
    """A fake fold (transition_fold) that records the master's goal node it was asked for."""
    asked: list[int] = []

    def fold(start: Mapping[str, Point], goals: Mapping[str, Point]) -> TransitionPlan | None:
        asked.append(int(goals["a"][0]))
        return result
    return fold, asked


FOLDED = TransitionPlan((), "folded", everyone=True, mesh=True)


def test_the_fold_is_the_last_resort_for_the_policys_round() -> None:
    # neither the policy's round nor the short steps keep everyone: the policy's nodes are folded
    rule, _ = rule_for({5: ("uncertified", False, True), 7: ("direct", False, True)})
    fold, asked = folder(FOLDED)
    got, moves = certified_round(plan(5, 6), iter([plan(7, 6)]), START, goal_of, rule, fold=fold)
    assert got.master_node == 5 and moves.rule == "folded" and asked == [5]


def test_no_fold_is_asked_for_when_a_short_step_keeps_everyone() -> None:
    rule, _ = rule_for({5: ("uncertified", False, True), 7: ("direct", True, True)})
    fold, asked = folder(FOLDED)
    got, moves = certified_round(plan(5, 6), iter([plan(7, 6)]), START, goal_of, rule, fold=fold)
    assert got.master_node == 7 and moves.rule == "direct" and asked == []


def test_without_a_fold_the_best_graded_round_stands() -> None:
    rule, _ = rule_for({5: ("uncertified", False, True), 7: ("uncertified", False, True)})
    fold, asked = folder(None)
    got, moves = certified_round(plan(5, 6), iter([plan(7, 6)]), START, goal_of, rule, fold=fold)
    assert got.master_node == 5 and moves.rule == "uncertified" and asked == [5]


# A leaver ("l", in the air, in no round) and the point over its home: certified_round's homes.
LEAVER_HOME: dict[str, Point] = {"l": (0.5, 0.0, 4.0)}


def test_a_leaver_flies_home_with_the_move_when_that_keeps_everyone() -> None:
    # the real rule and geometry: the master "a" is heard only through the leaver at the start
    # (a-b 11 m, radios of 10 m); at the round's nodes a is joined through b alone. Held still,
    # the leaver is no mover; with its home given, the certified move takes it there too
    start: dict[str, Point] = {"a": (15.0, 0.0, 2.0), "b": (4.0, 0.0, 3.0), "l": (8.0, 0.0, 4.0)}
    goals = {12: (12.0, 0.0, 2.0), 5: (5.0, 0.0, 3.0)}

    def at(u: str, n: int) -> Point:
        return goals[n]

    def rule(s: Mapping[str, Point], g: Mapping[str, Point], walk: bool) -> TransitionPlan:
        return plan_transition(s, g, "a", (0.0, 0.0, 0.0), 10.0, 5.0, walk=walk)
    p = RoundPlan(0, "a", 12, (0, 5, 12), {"a": 12, "b": 5}, (5,), (), UAVS, 1.0, 1.0, 1.0, "test")
    held = certified_round(p, iter(()), start, at, rule)[1]
    assert held.everyone and not any("l" in st.movers for st in held.stages)  # held still: it stays
    got, moves = certified_round(p, iter(()), start, at, rule, homes=LEAVER_HOME)
    assert got is p and moves.everyone and moves.rule != "uncertified"
    assert any("l" in st.movers for st in moves.stages)


def test_a_leaver_is_held_still_when_only_that_keeps_everyone_heard() -> None:
    # fake rule: the move with the leaver flown home keeps the master's chain alone, held still
    # it keeps everyone; then the leaver holds
    def rule(s: Mapping[str, Point], g: Mapping[str, Point], walk: bool) -> TransitionPlan:
        home = "l" in g
        return TransitionPlan((Stage(tuple(g), dict.fromkeys(g, 5.0), 1.0),), "direct", everyone=not home, mesh=True)
    start = dict(START) | {"l": (3.0, 0.0, 14.0)}
    fold, asked = folder(None)
    got, moves = certified_round(plan(5, 6), iter(()), start, goal_of, rule, fold=fold, homes=LEAVER_HOME)
    assert moves.everyone and all("l" not in st.movers for st in moves.stages)
    assert asked == [5]  # the fold was asked for with the leaver flown home (it needs every UAV's target)
