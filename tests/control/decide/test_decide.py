"""The flight core's rules, one at a time, with plain values: no loop, no clock, no link."""

from __future__ import annotations

import pytest

from swarmctl.control.decide.homing import RESEND_WALL_S, Homing, Layering, at_leg
from swarmctl.control.decide.loop import IdleWatch, end_reason
from swarmctl.control.decide.placement import homeless_reason
from swarmctl.control.decide.requests import (
    REJOIN_COOLDOWN_S,
    Note,
    Request,
    SendHome,
    StateChanged,
    TargetRequest,
    apply_request,
    timer_requests,
)
from swarmctl.control.decide.supervise import BringBack, GoHome, Idle, Post, supervise
from swarmctl.control.decide.table import IllegalTransition, UavRow, UavTable
from swarmctl.control.decide.verdicts import ProgressWatch, arrived, at_layer
from swarmctl.control.decide.watch import Observation, RoundWatch
from swarmctl.control.link import Telemetry
from swarmctl.control.swarm import flight_world
from swarmctl.core.roles import UavState
from swarmctl.core.rounds import RoundPlanner
from swarmctl.world import build_world

from ..harness import make_mission

A, B, M, L = UavState.ACTIVE, UavState.BUSY, UavState.MISSING, UavState.LEFT


def table(*uavs: str) -> UavTable:
    return UavTable([UavRow(u, i + 1, i, 6.0 + 2 * i) for i, u in enumerate(uavs)])


def planner() -> RoundPlanner:
    m = make_mission(3, ports=[21001, 21002, 21003])
    w = flight_world(build_world(m))
    return RoundPlanner(w.graph, m.uav_ids, w.planner)


# --- the runtime table ------------------------------------------------------------------------
def test_table_transitions_are_checked_not_ignored() -> None:
    t = table("a")
    t.post("a", "missing")
    with pytest.raises(IllegalTransition, match="still in flight"):
        t.post("a", "leave")
    with pytest.raises(IllegalTransition):
        t.applied("a", "leave")
    t.applied("a", "missing")
    assert t["a"].requested is None
    t.release("a")
    with pytest.raises(IllegalTransition, match="already released"):
        t.release("a")
    t.add("a")
    with pytest.raises(IllegalTransition, match="not released"):
        t.add("a")
    t.start_task("a", 50.0)
    with pytest.raises(IllegalTransition):
        t.start_task("a", 60.0)
    assert t.tasks_due(49.9) == [] and t.tasks_due(50.0) == ["a"]
    t.end_task("a")
    with pytest.raises(IllegalTransition):
        t.end_task("a")
    t.cool_down("a", 30.0, "x")
    t.cool_down("a", 10.0, "y")
    assert t["a"].rejoin_after_s == 30.0  # the later time wins


# --- requests -----------------------------------------------------------------------------------
def test_a_misbehaving_uav_cools_down_a_silent_one_does_not() -> None:
    p, t = planner(), table("uav1", "uav2", "uav3")
    fx = apply_request(p, t, Request("uav1", "missing", "no progress", "controller"), 100.0)
    assert fx == [StateChanged("uav1", "active", "missing", "no progress")]
    assert t["uav1"].rejoin_after_s == 100.0 + REJOIN_COOLDOWN_S
    t.post("uav2", "missing")
    apply_request(p, t, Request("uav2", "missing", "link_lost", "supervisor"), 100.0)
    assert t["uav2"].rejoin_after_s == 0.0 and t["uav2"].requested is None
    # a second missing for a UAV already out changes nothing
    assert apply_request(p, t, Request("uav1", "missing", "again", "controller"), 101.0) == []


def test_leave_sends_home_release_keeps_out_add_lets_back() -> None:
    p, t = planner(), table("uav1", "uav2", "uav3")
    fx = apply_request(p, t, Request("uav2", "release", "operator"), 5.0)
    assert Note("released", {"uav": "uav2"}) in fx and SendHome("uav2") in fx
    assert p.states["uav2"] is L and t["uav2"].released
    fx = apply_request(p, t, Request("uav2", "rejoin", "took off again", "controller"), 6.0)
    assert fx[0].kind == "rejoin_refused" and p.states["uav2"] is L  # type: ignore[union-attr]
    apply_request(p, t, Request("uav2", "add", "operator"), 7.0)
    apply_request(p, t, Request("uav2", "rejoin", "took off again", "controller"), 8.0)
    assert p.states["uav2"] is A
    assert apply_request(p, t, Request("uav2", "add", "operator"), 9.0)[0].kind == "add_ignored"  # type: ignore[union-attr]


def test_a_task_ends_with_busy_and_its_timer_frees_the_uav() -> None:
    p, t = planner(), table("uav1", "uav2", "uav3")
    apply_request(p, t, Request("uav3", "busy", "operator"), 0.0)
    t.start_task("uav3", 40.0)
    assert timer_requests(t, 39.0) == []
    (req,) = timer_requests(t, 40.0)
    fx = apply_request(p, t, req, 40.0)
    assert fx == [StateChanged("uav3", "busy", "active", "target task done")] and t["uav3"].task_until_s is None
    apply_request(p, t, Request("uav3", "busy", "operator"), 50.0)
    t.start_task("uav3", 90.0)
    apply_request(p, t, Request("uav3", "missing", "link_lost", "controller"), 60.0)
    assert t["uav3"].task_until_s is None


def test_an_operator_target_reaches_the_planner() -> None:
    p, t = planner(), table("uav1", "uav2", "uav3")
    assert apply_request(p, t, TargetRequest(5), 0.0) == [Note("operator_target_set", {"node": 5})]
    assert p.operator_target == 5
    with pytest.raises(ValueError):
        Request("uav1", "explode", "x")


# --- supervision --------------------------------------------------------------------------------
FLYING = Telemetry(connected=True, position_t_s=0.0, in_air=True, armed=True, flight_mode="hold",
                   battery_percent=90.0, health_ok=True, landed_state="in_air")
GROUND = Telemetry(connected=True, position_t_s=0.0, in_air=False, armed=False, flight_mode="hold",
                   battery_percent=90.0, health_ok=True, landed_state="on_ground")


def sup(role: UavState, tel: Telemetry, verdict: str | None = None, now_s: float = 0.0, *,
        row: UavRow | None = None, standing_down: bool = False, leaves_after_round: bool = False) -> object:
    return supervise(role, row or UavRow("a", 1, 0, 6.0), tel, verdict, now_s, leave_percent=25.0,
                     rejoin_percent=80.0, standing_down=standing_down, leaves_after_round=leaves_after_round)


def test_supervisor_reports_lost_and_low_uavs_in_the_pool() -> None:
    assert sup(A, FLYING, "link_lost") == Post("missing", "link_lost")
    assert sup(B, FLYING, "telemetry_stale") == Post("missing", "telemetry_stale")
    low = Telemetry(**{**FLYING.__dict__, "battery_percent": 20.0})
    assert sup(A, low) == Post("leave", "battery 20%")
    assert isinstance(sup(A, FLYING), Idle)
    assert isinstance(sup(A, FLYING, "link_lost", row=UavRow("a", 1, 0, 6.0, requested="missing")), Idle)


def test_supervisor_brings_back_only_fit_uavs() -> None:
    assert sup(M, FLYING) == BringBack("hold", "link back, checked")
    assert sup(L, GROUND) == BringBack("take_off", "took off again")
    assert isinstance(sup(M, FLYING, "link_lost"), Idle)
    assert isinstance(sup(M, FLYING, row=UavRow("a", 1, 0, 6.0, released=True)), Idle)
    assert isinstance(sup(M, FLYING, standing_down=True), Idle)
    assert isinstance(sup(M, FLYING, now_s=10.0, row=UavRow("a", 1, 0, 6.0, rejoin_after_s=20.0)), Idle)
    homing = Telemetry(**{**FLYING.__dict__, "flight_mode": "return_to_launch"})
    assert isinstance(sup(L, homing), Idle)  # a planned return lands first
    low_air = Telemetry(**{**FLYING.__dict__, "battery_percent": 20.0})
    assert sup(M, low_air) == Post("leave", "battery 20% after being missing")
    # a leaver (or released UAV) in the air and not returning, e.g. at a waypoint round a tall
    # box, is sent on home; not while the run's own homing is in charge
    assert sup(L, low_air) == GoHome() and sup(L, FLYING, row=UavRow("a", 1, 0, 6.0, released=True)) == GoHome()
    assert isinstance(sup(L, low_air, standing_down=True), Idle)
    # ... nor before the round loop has sent it: it relays until the round's move is flown
    assert sup(L, low_air, leaves_after_round=True) == Idle("it leaves once the round's move is flown")
    charging = Telemetry(**{**GROUND.__dict__, "battery_percent": 70.0})
    assert isinstance(sup(L, charging), Idle)
    unhealthy = Telemetry(**{**GROUND.__dict__, "health_ok": False})
    assert isinstance(sup(L, unhealthy), Idle)
    landing = Telemetry(**{**GROUND.__dict__, "landed_state": "landing"})
    assert isinstance(sup(L, landing), Idle)


# --- verdicts and the round watch ------------------------------------------------------------------
def test_arrival_needs_position_and_layer() -> None:
    assert arrived((10.0, 10.0, 6.0), (10.5, 10.0), 6.0, 1.0)
    assert not arrived((10.0, 10.0, 8.0), (10.0, 10.0), 6.0, 1.0)  # wrong layer
    assert not arrived((12.0, 10.0, 6.0), (10.0, 10.0), 6.0, 1.0)
    assert not arrived(None, (10.0, 10.0), 6.0, 1.0)
    assert at_layer(Telemetry(in_air=True, rel_alt_m=5.5), 6.0, 1.0)
    assert not at_layer(Telemetry(in_air=True, rel_alt_m=4.0), 6.0, 1.0)


def test_progress_watch_counts_only_fresh_fixes() -> None:
    w = ProgressWatch(5.0, None, 0.0)
    assert not w.stuck((0.0, 0.0), 0.1, 0.0)
    assert not w.stuck((0.1, 0.0), 0.1, 4.0)
    assert w.stuck((0.2, 0.0), 0.1, 5.5)
    w.reset(6.0)
    assert not w.stuck((0.2, 0.0), 3.0, 20.0)  # an old fix proves nothing
    assert not w.stuck((5.0, 0.0), 0.1, 21.0)
    assert not w.stuck((6.0, 0.0), 0.1, 30.0)  # moved: the clock restarts


def test_round_watch_ends_on_arrival_failure_or_timeout() -> None:
    targets = {"a": (10.0, 0.0, 6.0), "b": (20.0, 0.0, 8.0)}
    w = RoundWatch(targets, 0.0, 30.0, 1.0)
    assert not w.finished(0.0)
    w.goto_done("a", None)
    assert not w.finished(1.0)  # b's goto is still being sent
    w.goto_done("b", None)
    obs = {"a": Observation((10.0, 0.0, 6.0), 0.1), "b": Observation((5.0, 0.0, 8.0), 0.1)}
    assert w.observe(2.0, obs) == []
    assert set(w.arrived_s) == {"a"} and not w.finished(2.0)
    assert w.finished(30.0) and not w.interrupted  # timed out: b did not count
    w2 = RoundWatch(targets, 0.0, 30.0, 1.0)
    assert w2.goto_done("a", "command_denied") == "goto failed: command_denied"
    w2.goto_done("b", None)
    assert w2.finished(0.5) and w2.interrupted
    w3 = RoundWatch({"b": targets["b"]}, 0.0, 30.0, 1.0)
    w3.goto_done("b", None)
    for t in range(0, 12):
        fails = w3.observe(float(t), {"b": Observation((5.0, 0.0, 8.0), 0.1)})
    assert fails == [("b", "no progress")] and w3.finished(11.0)
    w4 = RoundWatch({"b": targets["b"]}, 0.0, 30.0, 1.0)
    w4.observe(0.0, {"b": Observation((5.0, 0.0, 8.0), 0.1)})
    for t in range(0, 12):  # not judged before its goto is accepted
        assert w4.observe(float(t), {"b": Observation((5.0, 0.0, 8.0), 0.1)}) == []
    w4.goto_done("b", None)
    assert w4.observe(12.0, {"b": Observation((5.0, 0.0, 8.0), 0.1, missing_requested=True)}) == []
    assert w4.out == {"b": "missing"}


# --- homing and the loop ---------------------------------------------------------------------------------
def test_homing_resends_to_uavs_not_homing_and_reports_who_is_down() -> None:
    h = Homing(deadline_s=100.0, speed_factor=10.0)
    up = {"a": FLYING, "b": FLYING}
    assert h.due(0.0, up) == ["a", "b"]
    h.commanded(["a", "b"], 0.0)
    assert h.due(RESEND_WALL_S * 10 - 1, up) == []
    rtl = Telemetry(**{**FLYING.__dict__, "flight_mode": "return_to_launch"})
    assert h.due(RESEND_WALL_S * 10, {"a": rtl, "b": FLYING}) == ["b"]
    assert not h.finished(30.0, {"a": rtl, "b": FLYING})
    assert h.finished(30.0, {"a": GROUND, "b": GROUND}) and h.finished(100.0, up)
    rep = Homing.report(["a", "b", "c"], {"a": GROUND, "b": FLYING}, {"a": GROUND, "b": FLYING, "c": FLYING})
    assert rep.landed == ("a",) and rep.not_landed == ("b",) and rep.lost == ("c",)


def test_end_reason_order_and_idle_give_up() -> None:
    kw = dict(covered=False, rounds=3, max_rounds=10, now_s=5.0, max_time_s=None)
    assert end_reason(aborted=False, **kw) is None
    assert end_reason(aborted=True, **{**kw, "covered": True}) == "aborted"
    assert end_reason(aborted=False, **{**kw, "covered": True, "rounds": 10}) == "covered"
    assert end_reason(aborted=False, **{**kw, "rounds": 10}) == "round_limit"
    assert end_reason(aborted=False, **{**kw, "max_time_s": 5.0}) == "time_limit"
    idle = IdleWatch(give_up_s=120.0)
    assert not idle.nobody(0.0).give_up and not idle.nobody(119.0).give_up and idle.nobody(120.0).give_up
    idle.somebody()
    assert not idle.nobody(200.0).give_up


def test_nobody_up_waits_for_a_uav_on_its_way_back_however_long_and_says_so_once() -> None:
    idle = IdleWatch(give_up_s=120.0)
    looks = [idle.nobody(t, 5000.0 - t) for t in range(0, 5000, 7)]  # a 5000 s charge, looked at every 7 s
    assert not any(lk.give_up for lk in looks)
    assert [lk.first for lk in looks].count(True) == 1 and looks[0].first and looks[0].ready_in_s == 5000.0
    idle.somebody()
    assert idle.nobody(6000.0, 30.0).first  # a new spell is announced again


def test_nobody_up_gives_up_only_after_the_grace_with_nobody_coming_back_without_a_break() -> None:
    idle = IdleWatch(give_up_s=120.0)
    assert not idle.nobody(0.0, None).give_up
    assert not idle.nobody(100.0, None).give_up
    # a link back for a moment (a PX4 rebooting after its battery swap is heard again): the
    # grace starts over from the next look with nobody on the way
    assert not idle.nobody(110.0, 60.0).give_up
    assert not idle.nobody(111.0, None).give_up and not idle.nobody(230.0, None).give_up
    look = idle.nobody(231.0, None)
    assert look.give_up and not look.first and look.ready_in_s is None


def test_homing_brings_everyone_in_then_lands_bottom_layer_first_and_never_waits_past_half_the_deadline() -> None:
    h = Homing(deadline_s=100.0, speed_factor=1.0)
    up = {"low": FLYING, "mid": FLYING, "top": FLYING}
    homes: dict[str, tuple[float, float] | None] = {"low": (0.0, 0.0), "mid": (0.0, 2.0), "top": (2.0, 0.0)}
    away: dict[str, tuple[float, float] | None] = {"low": (0.0, 20.0), "mid": (5.0, 5.0), "top": (9.0, 9.0)}
    lay = Layering({"low": 10.0, "mid": 12.0, "top": 14.0}, homes, away, 1.0)
    # everyone is out: all fly in over their homes at their layers together, nobody goes down
    assert h.standing_by(0.0, up, lay) == ["low", "mid", "top"] and h.due(0.0, up, lay) == []
    assert not h.finished(0.0, up)  # waiting for them to come in is not being done
    h.stood(["low", "mid", "top"])
    assert h.standing_by(1.0, up, lay) == []  # sent once
    top_in = Layering(lay.layer_alt_m, homes, {**away, "top": (2.2, 0.3)}, 1.0)
    assert h.due(2.0, up, top_in) == []  # low and mid are still on their way in
    inside = Layering(lay.layer_alt_m, homes, {"low": (0.5, 0.5), "mid": (0.2, 2.1), "top": (2.2, 0.3)}, 1.0)
    # all in over their own homes: nobody crosses another's, they all go down
    assert h.due(3.0, up, inside) == ["low", "mid", "top"]
    # the landing order still holds for a lower UAV away from its home once sent (a resend,
    # a UAV that came back into reach): the ones above wait for it
    h3 = Homing(deadline_s=100.0, speed_factor=1.0)
    h3.started_s = 0.0
    h3.commanded(["low"], 0.0)
    rtl = Telemetry(**{**FLYING.__dict__, "flight_mode": "return_to_launch"})
    low_out = Layering(lay.layer_alt_m, homes, {**inside.here_xy_m, "low": (0.0, 9.0)}, 1.0)
    assert h3.held_by("top", 1.0, {**up, "low": rtl}, low_out) == ["low"]
    assert h3.due(1.0, {**up, "low": rtl}, low_out) == []
    # a UAV that cannot be heard holds nobody up
    assert Homing(deadline_s=100.0, speed_factor=1.0).due(6.0, {"top": FLYING}, inside) == ["top"]
    # halfway to the deadline the gates open for everyone, in or out
    h2 = Homing(deadline_s=100.0, speed_factor=1.0)
    assert h2.due(0.0, up, lay) == []
    assert h2.due(50.0, up, lay) == ["low", "mid", "top"] and h2.standing_by(50.0, up, lay) == []
    # without layering (land in place, or no positions) everyone goes at once, as before
    assert Homing(deadline_s=100.0, speed_factor=1.0).due(0.0, up) == ["low", "mid", "top"]
    assert Homing(deadline_s=100.0, speed_factor=1.0).standing_by(0.0, up, None) == []


def test_a_uav_coming_in_by_legs_gets_its_next_leg_on_arrival() -> None:
    h = Homing(deadline_s=1000.0, speed_factor=10.0)
    up = {"a": FLYING, "b": FLYING}
    homes: dict[str, tuple[float, float] | None] = {"a": (0.0, 0.0), "b": (0.0, 2.0)}
    here: dict[str, tuple[float, float] | None] = {"a": (20.0, 20.0), "b": (2.0, 20.0)}
    lay = Layering({"a": 10.0, "b": 10.0}, homes, here, 1.0)
    assert h.standing_by(0.0, up, lay) == ["a", "b"]
    h.stood(["a", "b"], {"a": (18.0, 14.0), "b": None})  # a rounds a box, b flies in
    assert h.standing_by(5.0, up, lay) == []  # on their way
    there = Layering(lay.layer_alt_m, homes, {**here, "a": (18.3, 14.2), "b": (0.0, 8.0)}, 1.0)
    assert h.standing_by(6.0, up, there) == ["a"]  # over its waypoint: the next leg now
    h.stood(["a"], {"a": None})


def test_a_uav_flying_home_by_legs_gets_its_next_leg_on_arrival_not_at_the_next_resend() -> None:
    h = Homing(deadline_s=1000.0, speed_factor=10.0)  # a resend every 20 mission s
    up = {"a": FLYING, "b": FLYING}
    homes: dict[str, tuple[float, float] | None] = {"a": (0.0, 0.0), "b": (0.0, 2.0)}
    here: dict[str, tuple[float, float] | None] = {"a": (20.0, 20.0), "b": (2.0, 20.0)}
    lay = Layering({"a": 10.0, "b": 10.0}, homes, here, 1.0)
    h.started_s = 0.0
    h.deadline_s = 0.0  # at half the deadline already: the gates are open, nobody waits for the others
    assert h.due(0.0, up, lay) == ["a", "b"]
    h.commanded(["a", "b"], 0.0, {"a": (18.0, 14.0), "b": None})  # a rounds a box, b flies home
    assert h.due(5.0, up, lay) == []  # on its way to the waypoint
    there = Layering(lay.layer_alt_m, homes, {**here, "a": (18.3, 14.2), "b": (0.0, 8.0)}, 1.0)
    assert h.due(6.0, up, there) == ["a"]  # over its waypoint: the next leg now; b waits for a resend
    h.commanded(["a"], 6.0, {"a": None})  # the way home is clear: RTL
    assert h.due(7.0, up, there) == []  # no leg any more: back on the resend timer
    assert h.due(20.0, up, there) == ["b"] and h.due(26.0, up, there) == ["a", "b"]
    assert at_leg((1.0, 1.0), (1.5, 1.5), 1.0) and not at_leg((1.0, 1.0), (2.0, 2.0), 1.0)
    assert not at_leg(None, (1.0, 1.0), 1.0) and not at_leg((1.0, 1.0), None, 1.0)


# --- who is on a way back, and how soon (issue 27) ----------------------------------------------
def test_a_uav_on_its_battery_trip_is_ready_after_home_landing_swap_and_climb() -> None:
    from swarmctl.control.decide.returns import WayBack, ready_in_s, soonest_ready_s
    from swarmctl.core.energy import PX4_DEFAULTS, Recharge

    rule = dict(speed_m_s=5.0, recharge=Recharge(swap_s=150.0), leave_percent=30.0, rejoin_percent=80.0)
    af = PX4_DEFAULTS
    homing = Telemetry(**{**FLYING.__dict__, "battery_percent": 28.0, "flight_mode": "return_to_launch"})
    flying_home = WayBack(UavState.LEFT, homing, True, False, 40.0, 10.0)
    want = af.move_s(40.0, 5.0) + af.landing_s(10.0) + 150.0 + af.takeoff_s(10.0)
    assert ready_in_s(flying_home, **rule) == pytest.approx(want)
    low = Telemetry(**{**GROUND.__dict__, "battery_percent": 22.0})
    swapping = WayBack(UavState.LEFT, low, True, False, 0.0, 10.0, on_ground_for_s=100.0)
    assert ready_in_s(swapping, **rule) == pytest.approx(50.0 + af.takeoff_s(10.0))
    swapped = WayBack(UavState.LEFT, Telemetry(**{**GROUND.__dict__, "battery_percent": 100.0}), True, False,
                      0.0, 10.0, on_ground_for_s=160.0)
    assert ready_in_s(swapped, **rule) == pytest.approx(af.takeoff_s(10.0))
    charger = dict(rule, recharge=Recharge(charge_s=1000.0))
    assert ready_in_s(swapping, **charger) == pytest.approx(580.0 + af.takeoff_s(10.0))
    # nobody the controller can foresee: lost, released
    assert ready_in_s(WayBack(UavState.LEFT, low, False, False, 0.0, 10.0), **rule) is None
    assert ready_in_s(WayBack(UavState.LEFT, low, True, True, 0.0, 10.0), **rule) is None
    # missing in the air with its link back: it holds and rejoins once its cool-down is over
    back = WayBack(UavState.MISSING, FLYING, True, False, 30.0, 10.0, cooldown_s=12.0)
    assert ready_in_s(back, **rule) == 12.0
    # a battery the mission does not model: nobody swaps it, so a low one stays down
    unserviced = WayBack(UavState.LEFT, low, True, False, 0.0, 10.0, on_ground_for_s=500.0, serviced=False)
    assert ready_in_s(unserviced, **rule) is None
    assert ready_in_s(WayBack(UavState.LEFT, homing, True, False, 40.0, 10.0, serviced=False), **rule) is None
    ways = {"a": flying_home, "b": swapping, "c": WayBack(UavState.LEFT, low, False, False, 0.0, 10.0)}
    assert soonest_ready_s(ways, **rule) == ("b", pytest.approx(50.0 + af.takeoff_s(10.0)))
    assert soonest_ready_s({"c": ways["c"]}, **rule) is None


def test_a_homeless_uav_is_told_apart_by_what_was_heard_from_it() -> None:
    assert homeless_reason(None, 30.0, 40.0) == "no home position (HOME_POSITION) within 30 s (its link is down)"
    down = Telemetry(connected=False, position_t_s=12.0)  # no guard to say more (a TCP or serial link)
    assert homeless_reason(down, 30.0, 40.0).endswith("(its link is down)")
    # a guard passed its heartbeats: within MAVSDK's 3 s the vehicle still speaks, the loss is MAVSDK's
    lost = Telemetry(connected=False, heartbeat_t_s=39.2)
    assert homeless_reason(lost, 30.0, 40.0).endswith(
        "(its link is down in MAVSDK, though the vehicle's last HEARTBEAT passed its guard 0.8 s ago)")
    quiet = Telemetry(connected=False, heartbeat_t_s=12.0)
    assert homeless_reason(quiet, 30.0, 40.0).endswith("(its link is down: its last HEARTBEAT came 28 s ago)")
    # a clock run 10x fast: 8 s of mission time is 0.8 s of wall time, MAVSDK's timeout's kind
    assert homeless_reason(Telemetry(connected=False, heartbeat_t_s=32.0), 30.0, 40.0, 10.0).endswith(
        "passed its guard 0.8 s ago)")
    blind = Telemetry(connected=True)  # heartbeats, and never a position: no GPS fix
    assert homeless_reason(blind, 5.0, 40.0) == \
        "no home position (HOME_POSITION) within 5 s (connected, no position yet: no GPS fix)"
    fixed = Telemetry(connected=True, position_t_s=3.0, position_fixes=290)
    assert homeless_reason(fixed, 2.5, 40.0).endswith(
        "within 2.5 s (connected, 290 position fixes, a position but no home sent)")
