"""The controller's behaviours, end to end through the real Swarm shell, against fake vehicles
under a manual clock: no socket, no sleep, the same outcome every run. Each scenario here has a
twin over real MAVSDK and the sitl_stub in tests/control/flight/test_flight.py / test_faults.py."""

from __future__ import annotations

import math
from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from swarmctl.control import events as ev
from swarmctl.control import round_exec
from swarmctl.control.link import SetupError
from swarmctl.control.swarm import Swarm
from swarmctl.core import policy_reach_cheap
from swarmctl.mission import Mission

from .fakeflight import FakeFlight, run_fake
from .harness import make_mission

pytestmark = pytest.mark.timeout(60)


def mission(n: int = 3, **sections: object) -> Mission:
    return make_mission(n, ports=[20001 + i for i in range(n)], **sections)


def demo() -> Mission:
    path = Path(__file__).resolve().parents[2] / "missions" / "demo.yaml"
    return make_mission(None, path.read_text(), ports=[20101 + i for i in range(5)], file=str(path))


async def test_demo_reaches_coverage_finds_the_target_and_lands_everyone(tmp_path: Path) -> None:
    ff = await run_fake(demo(), tmp_path)
    s = ff.summary
    assert s is not None and s.reason == "covered" and s.covered
    assert set(s.landed) == set(ff.mission.uav_ids) and not s.not_landed and not s.lost
    assert all(not ff.link(u).truth().armed and ff.link(u).truth().h_m == 0 for u in ff.mission.uav_ids)
    found = [e for e in ff.seen if isinstance(e, ev.TargetFound)]
    assert len(found) == 1 and found[0].uav is not None
    tasks = [r for r in ff.records("event") if r["kind"] == "target_task"]
    assert tasks and tasks[0]["task_s"] == ff.mission.targets[0].task_s
    assert ff.records()[-1]["type"] == "summary"
    rounds = ff.records("round")
    counted = {}
    for r in rounds:
        for n in r["visits"]:
            counted[n] = counted.get(n, 0) + 1
    assert {int(k): v for k, v in ff.records("summary")[0]["counts"].items() if v} == counted


def with_policy(m: Mission, policy: str) -> Mission:
    return m.model_copy(update={"planner": m.planner.model_copy(update={"policy": policy})})


async def test_reach_cheap_flies_lookaheads_rounds_on_the_demo_which_cover_it_sooner(tmp_path: Path) -> None:
    """Its race (core/policy_reach_cheap.py), run on the flight's worker thread, goes to
    `lookahead`'s rounds on the demo: the flight is `lookahead`'s round for round."""
    flown = {}
    for policy in ("reach-cheap", "lookahead"):
        ff = await run_fake(with_policy(demo(), policy), tmp_path / policy)
        assert ff.summary is not None and ff.summary.reason == "covered"
        flown[policy] = [(r["master"], r["chain"], r["assignment"], r["visits"]) for r in ff.records("round")]
    assert flown["reach-cheap"] == flown["lookahead"]


async def test_reach_cheap_covers_the_demo_though_the_flight_flies_other_rounds_than_its_trees(
        tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """Its cycle played (the race taken out): the demo's flight hands some of the trees round or
    steps short instead of flying them; the cycle then asks for the same tree again (the cycle
    policies stepped the master between two nodes for hundreds of rounds here), and the policy
    flies `lookahead`'s round instead (core/policy_reach_cheap.py)."""
    monkeypatch.setattr(policy_reach_cheap, "lookahead_covers_sooner", lambda *args: False)
    m = with_policy(demo(), "reach-cheap")
    ff = await run_fake(m, tmp_path)
    s = ff.summary
    assert s is not None and s.reason == "covered" and s.covered and s.rounds <= 30
    rounds = ff.records("round")
    assert {r["solver"] for r in rounds} >= {"tree", "dual-ascent"}  # trees, and lookahead's rounds for stuck ones
    assert set(s.landed) == set(m.uav_ids) and not s.lost


async def test_a_lost_master_is_replaced_and_the_pool_shrinks(tmp_path: Path) -> None:
    lost: dict[str, str] = {}

    async def script(ff: FakeFlight) -> None:
        await ff.rounds_done(1)
        lost["uav"] = master = ff.swarm.planner.master or ""
        ff.link(master).cut_link()
        await ff.until(lambda: ff.swarm.planner.states[master].value == "missing")

    ff = await run_fake(mission(3), tmp_path, script)
    master = lost["uav"]
    assert ff.states(master) == ["missing"] and ff.reasons(master) == ["link_lost"]
    later = [r for r in ff.records("round") if master not in r["available"]]
    assert later and all(r["master"] != master and len(r["available"]) == 2 for r in later)
    assert any(isinstance(e, ev.MasterChanged) and e.old == master for e in ff.seen)
    assert ff.summary is not None and ff.summary.covered and master in ff.summary.lost


async def test_a_link_flap_shorter_than_the_grace_takes_nobody_out(tmp_path: Path) -> None:
    async def script(ff: FakeFlight) -> None:
        await ff.rounds_done(1)
        ff.link("uav2").cut_link()  # MAVSDK has already said "disconnected": our grace runs
        await ff.clock.sleep_wall(1.5)
        ff.link("uav2").restore_link()

    ff = await run_fake(mission(3, coverage={"beta": 1.0, "min_visits": 3}), tmp_path, script)
    assert ff.states("uav2") == []
    assert ff.summary is not None and ff.summary.covered


async def test_a_lost_relay_rejoins_from_the_air_when_its_link_comes_back(tmp_path: Path) -> None:
    async def script(ff: FakeFlight) -> None:
        await ff.rounds_done(1)
        relay = next(u for u in ff.mission.uav_ids if u != ff.swarm.planner.master)
        ff.link(relay).cut_link()
        await ff.until(lambda: ff.swarm.planner.states[relay].value == "missing")
        ff.link(relay).restore_link()
        await ff.until(lambda: ff.swarm.planner.states[relay].value == "active")

    ff = await run_fake(mission(3, coverage={"beta": 1.0, "min_visits": 3}), tmp_path, script)
    relay = next(u for u in ff.mission.uav_ids if ff.states(u))
    assert ff.states(relay) == ["missing", "active"]
    assert ff.reasons(relay) == ["link_lost", "link back, checked"]
    assert ("hold" in [c for _, c in ff.link(relay).commands])
    assert ff.summary is not None and ff.summary.covered and relay in ff.summary.landed


async def test_a_busy_master_holds_its_node_while_the_others_cover(tmp_path: Path) -> None:
    async def script(ff: FakeFlight) -> None:
        await ff.rounds_done(1)
        ff.swarm.mark_busy("uav2")
        await ff.rounds_done(4)
        ff.swarm.mark_free("uav2")

    ff = await run_fake(mission(3, coverage={"beta": 1.0, "min_visits": 2}), tmp_path, script)
    busy = [r for r in ff.records("round") if r["master"] == "uav2" and any(
        e.get("kind") == "busy" and e.get("applied") for e in r["events"])]
    assert busy, "uav2 became master when it was marked busy"
    held = [r for r in ff.records("round") if r["round"] > busy[0]["round"]][:2]
    node = busy[0]["assignment"]["uav2"]
    assert all(r["master"] == "uav2" and r["assignment"]["uav2"] == node for r in held)
    assert ff.states("uav2") == ["busy", "active"]


async def test_low_battery_leaves_after_the_chain_is_rebuilt_then_recharges_and_rejoins(tmp_path: Path) -> None:
    async def script(ff: FakeFlight) -> None:
        await ff.rounds_done(1)
        ff.link("uav3").battery_percent = 20.0
        await ff.until(lambda: ff.swarm.planner.states["uav3"].value == "left")
        await ff.until(lambda: not ff.link("uav3").truth().armed and ff.link("uav3").truth().h_m == 0)
        ff.link("uav3").battery_percent = 100.0  # a fresh battery
        await ff.until(lambda: ff.swarm.planner.states["uav3"].value == "active")

    ff = await run_fake(mission(3, coverage={"beta": 1.0, "min_visits": 4}), tmp_path, script)
    assert ff.states("uav3") == ["left", "active"]
    assert ff.reasons("uav3") == ["battery 20%", "took off again"]
    left_at = next(r["t_s"] for r in ff.records("event") if r["kind"] == "uav_state" and r["new"] == "left")
    returning = next(r["t_s"] for r in ff.records("event") if r["kind"] == "returning" and r["uav"] == "uav3")
    planned_without = [r for r in ff.records("round") if "uav3" not in r["available"]]
    assert planned_without and returning >= left_at
    # the chain went out without uav3 before uav3 was sent home
    assert min(r["t_s"] for r in planned_without) <= returning
    cmds = [c for _, c in ff.link("uav3").commands]
    assert cmds.count("takeoff") == 2 and "return_to_launch" in cmds


async def test_a_leaver_still_in_the_air_is_a_radio_of_the_move_that_rebuilds_the_chain(
        tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """The round planned without a leaver is flown before the leaver is sent home, and the
    leaver's radio is in the move's certificate: it flies home with the move, to over its home
    (relaying all the way, and joined to the base by itself at the end, so nobody beyond it is
    cut off when it goes down), never ahead of the move by its supervisor's RTL or a hold."""
    real = round_exec.certified_round
    starts: dict[int, list[str]] = {}
    homes: dict[int, dict[str, object]] = {}

    def recording(plan, others, start, *args):  # type: ignore[no-untyped-def]
        starts[plan.round] = list(start)
        homes[plan.round] = dict(args[-1] or {})
        return real(plan, others, start, *args)
    monkeypatch.setattr(round_exec, "certified_round", recording)

    async def script(ff: FakeFlight) -> None:
        await ff.rounds_done(1)
        ff.link("uav3").battery_percent = 20.0
        await ff.until(lambda: ff.swarm.planner.states["uav3"].value == "left")

    ff = await run_fake(mission(3, coverage={"beta": 1.0, "min_visits": 4}), tmp_path, script)
    returning = next(r["t_s"] for r in ff.records("event") if r["kind"] == "returning" and r["uav"] == "uav3")
    first_without = next(r for r in ff.records("round") if "uav3" not in r["available"])
    assert first_without["arrived_t_s"] <= returning  # flown before the leaver went home
    assert "uav3" in starts[first_without["round"]], starts  # ... with the leaver's radio in it
    assert set(homes[first_without["round"]]) == {"uav3"}  # ... to be flown home with the move
    move = next(r for r in ff.records("event") if r["kind"] == "transition" and r["round"] == first_without["round"])
    assert move["everyone"] and any("uav3" in stage for stage in move["stages"]), move
    # (the log rounds times to the millisecond; the links' clock reads 10.999999999999998 for 11)
    left_at = next(r["t_s"] for r in ff.records("event") if r["kind"] == "uav_state" and r["new"] == "left")
    early = [(t, c) for t, c in ff.link("uav3").commands
             if left_at - 0.01 <= t <= first_without["arrived_t_s"]
             and c in ("goto", "return_to_launch", "land", "hold")]
    assert early and all(c == "goto" for _, c in early), early  # the move's gotos, no RTL, land or hold
    gotos = [r for r in ff.records("command") if r["uav"] == "uav3" and r["command"] == "goto"
             and left_at - 0.01 <= r["t_s"] <= first_without["arrived_t_s"]]
    hx, hy, _ = homes[first_without["round"]]["uav3"]  # type: ignore[misc]
    assert gotos and math.hypot(gotos[-1]["x_m"] - hx, gotos[-1]["y_m"] - hy) < 0.5, gotos  # to over its home
    later = [k for k, r in starts.items() if k > first_without["round"]]
    assert later and all("uav3" not in starts[k] for k in later)  # gone home: no radio of later moves


async def test_pause_stops_planning_and_resume_goes_on(tmp_path: Path) -> None:
    gap: dict[str, float] = {}

    async def script(ff: FakeFlight) -> None:
        await ff.rounds_done(1)
        ff.swarm.pause()
        gap["paused"] = ff.clock.now_s()
        await ff.clock.sleep(120.0)
        gap["resumed"] = ff.clock.now_s()
        ff.swarm.resume()

    ff = await run_fake(mission(3), tmp_path, script)
    kinds = [r["kind"] for r in ff.records("event")]
    assert "paused" in kinds and "resumed" in kinds
    planned = [e.t_s for e in ff.seen if isinstance(e, ev.RoundPlanned)]
    assert not [t for t in planned if gap["paused"] + 30 < t < gap["resumed"]]
    assert ff.summary is not None and ff.summary.covered


async def test_abort_brings_everyone_home(tmp_path: Path) -> None:
    async def script(ff: FakeFlight) -> None:
        await ff.rounds_done(1)
        ff.swarm.abort()

    ff = await run_fake(mission(3, coverage={"beta": 1.0, "min_visits": 5}), tmp_path, script)
    assert ff.summary is not None and ff.summary.reason == "aborted" and not ff.summary.covered
    assert set(ff.summary.landed) == set(ff.mission.uav_ids)
    assert all(not ff.link(u).truth().armed for u in ff.mission.uav_ids)
    assert ff.records()[-1]["type"] == "summary" and ff.records()[-1]["reason"] == "aborted"


async def test_the_operator_target_is_the_masters_next_node(tmp_path: Path) -> None:
    chosen: dict[str, int] = {}

    async def script(ff: FakeFlight) -> None:
        await ff.rounds_done(1)
        chosen["node"] = ff.swarm.set_target(17.5, 17.5)

    ff = await run_fake(mission(3, coverage={"beta": 1.0, "min_visits": 2}), tmp_path, script)
    hits = [r for r in ff.records("round") if any(e.get("kind") == "operator_target" for e in r["events"])]
    assert len(hits) == 1 and hits[0]["master_node"] == chosen["node"]
    with pytest.raises(ValueError):
        ff.swarm.set_target(2.5, 2.5)  # the base's own node is no coverage node


async def test_homing_is_sent_again_to_a_uav_that_did_not_take_it(tmp_path: Path) -> None:
    async def script(ff: FakeFlight) -> None:
        await ff.rounds_done(1)
        ff.link("uav2").refuse["return_to_launch"] = "no_ack"
        await ff.until(lambda: ff.swarm._fc.finishing)
        await ff.until(lambda: sum(1 for r in ff.records("event") if r["kind"] == "command_failed"
                                   and r["command"] == "return_to_launch") >= 3)
        del ff.link("uav2").refuse["return_to_launch"]

    # speed 1: the three unanswered attempts (6 wall s) fit well inside the homing deadline
    ff = await run_fake(mission(2, coverage={"beta": 1.0, "min_visits": 1}), tmp_path, script, speed_factor=1.0)
    assert ff.summary is not None and "uav2" in ff.summary.landed
    assert [c for _, c in ff.link("uav2").commands].count("return_to_launch") == 1


async def test_stuck_refusing_and_unanswering_uavs_go_missing_for_the_right_reason(tmp_path: Path) -> None:
    async def script(ff: FakeFlight) -> None:
        await ff.rounds_done(1)
        ff.link("uav1").frozen = True
        ff.link("uav2").refuse["goto"] = "denied"
        ff.link("uav3").refuse["goto"] = "no_ack"
        await ff.until(lambda: all(ff.swarm.planner.states[u].value == "missing" for u in ("uav1", "uav2", "uav3")))
        ff.swarm.abort()

    ff = await run_fake(mission(4, coverage={"beta": 1.0, "min_visits": 5}), tmp_path, script)
    assert ff.reasons("uav1")[0] == "no progress"
    assert ff.reasons("uav2")[0] == "goto failed: command_denied"
    assert ff.reasons("uav3")[0] == "goto failed: timeout"
    # taken out for misbehaving: not brought back before the cool-down
    cool = [r for r in ff.records("event") if r["kind"] == "uav_state" and r["uav"] == "uav2"]
    assert len(cool) == 1 or cool[1]["t_s"] - cool[0]["t_s"] >= 30.0


async def test_gps_loss_makes_a_uav_stale(tmp_path: Path) -> None:
    async def script(ff: FakeFlight) -> None:
        await ff.rounds_done(1)
        ff.link("uav2").gps_ok = False
        await ff.until(lambda: ff.swarm.planner.states["uav2"].value == "missing")
        ff.swarm.abort()

    ff = await run_fake(mission(3, coverage={"beta": 1.0, "min_visits": 5}), tmp_path, script)
    assert ff.reasons("uav2")[0] in ("telemetry_stale", "no progress")


async def test_a_released_uav_stays_out_until_added(tmp_path: Path) -> None:
    async def script(ff: FakeFlight) -> None:
        await ff.rounds_done(1)
        ff.swarm.release("uav2")
        await ff.until(lambda: not ff.link("uav2").truth().armed)
        await ff.clock.sleep(60.0)
        assert ff.swarm.planner.states["uav2"].value == "left"  # it did not rejoin by itself
        ff.swarm.add("uav2")
        await ff.until(lambda: ff.swarm.planner.states["uav2"].value == "active")

    ff = await run_fake(mission(3, coverage={"beta": 1.0, "min_visits": 10}), tmp_path, script)
    assert ff.states("uav2") == ["left", "active"]
    kinds = [r["kind"] for r in ff.records("event")]
    assert kinds.index("released") < kinds.index("added")


async def test_a_uav_missing_at_start_joins_when_it_appears(tmp_path: Path) -> None:
    m = mission(3, flight={**mission(3).flight.model_dump(), "quorum": 2}, coverage={"beta": 1.0, "min_visits": 4})
    ff = await run_fake(m, tmp_path, hub_options={"late": {"uav3": 20.0}})
    assert ff.states("uav3")[0] == "missing" and "active" in ff.states("uav3")
    assert any(r["kind"] == "uav_appeared" for r in ff.records("event"))


async def test_nobody_left_to_fly_ends_the_run_with_no_uav(tmp_path: Path) -> None:
    async def script(ff: FakeFlight) -> None:
        await ff.rounds_done(1)
        for u in ff.mission.uav_ids:
            ff.link(u).cut_link()

    ff = await run_fake(mission(2, coverage={"beta": 1.0, "min_visits": 5}), tmp_path, script)
    assert ff.summary is not None and ff.summary.reason == "no_uav"
    assert set(ff.summary.lost) == set(ff.mission.uav_ids)


async def test_round_limit_and_setup_errors(tmp_path: Path) -> None:
    ff = await run_fake(mission(2, coverage={"beta": 1.0, "min_visits": 5}), tmp_path, max_rounds=3)
    assert ff.summary is not None and ff.summary.reason == "round_limit" and ff.summary.rounds == 3
    from swarmctl.control.clock import ManualClock
    from swarmctl.control.fake import FakeHub

    m = mission(2)
    clock = ManualClock(10.0)
    hub = FakeHub(m, clock, setup_problems=["uav2 (udpin://...): heard sysid 7"])
    with pytest.raises(SetupError, match="sysid 7"):
        async with Swarm(m, clock=clock, hub_factory=hub):
            pass
    assert hub.exited


async def test_a_resumed_run_continues_the_checkpoints_counts_and_log(tmp_path: Path) -> None:
    ckpt = tmp_path / "run.ckpt"

    async def stop_after_two(ff: FakeFlight) -> None:
        await ff.rounds_done(2)
        ff.swarm.abort()

    m = mission(3, coverage={"beta": 1.0, "min_visits": 2})
    first = await run_fake(m, tmp_path, stop_after_two, checkpoint_path=ckpt)
    before = {int(k): v for k, v in first.records("summary")[0]["counts"].items()}
    rounds_before = len(first.records("round"))
    second = await run_fake(m, tmp_path, checkpoint_path=ckpt, resume=True)
    recs = second.records()
    assert [r["type"] for r in recs].count("header") == 1 and any(r["type"] == "resume" for r in recs)
    assert second.summary is not None and second.summary.covered
    after = {int(k): v for k, v in recs[-1]["counts"].items()}
    later = [r for r in recs if r["type"] == "round"][rounds_before:]
    assert later and later[0]["round"] == rounds_before  # round numbers go on
    for n, c in after.items():  # nothing lost, nothing counted twice
        assert c == before[n] + sum(r["visits"].count(n) for r in later)


async def test_a_log_that_cannot_be_written_never_stops_the_flight(tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
                                                                  capsys: pytest.CaptureFixture[str]) -> None:
    from swarmctl.runlog import RunLog

    real = RunLog.write
    writes = {"n": 0}

    def full_disk(self: RunLog, record: dict[str, object]) -> None:
        writes["n"] += 1
        if writes["n"] > 30:
            raise OSError(28, "No space left on device")
        real(self, record)

    monkeypatch.setattr(RunLog, "write", full_disk)
    ff = await run_fake(mission(3, coverage={"beta": 1.0, "min_visits": 2}), tmp_path)
    s = ff.summary
    assert s is not None and s.covered and set(s.landed) == set(ff.mission.uav_ids)
    assert s.records_lost == ("log",)
    assert any(isinstance(e, ev.RecordsLost) and e.what == "log" for e in ff.seen)
    assert "can no longer be written: [Errno 28] No space left on device" in capsys.readouterr().err
    from swarmctl.cli.run import exit_code

    assert int(exit_code(s, interrupted=False)) == 6


async def test_on_record_loss_return_brings_everyone_home(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    from swarmctl.control import recorder

    def broken(path: Path, state: dict[str, object]) -> None:
        raise OSError(5, "Input/output error")

    monkeypatch.setattr(recorder, "save_checkpoint", broken)
    m = mission(3, coverage={"beta": 1.0, "min_visits": 5},
                flight={**mission(3).flight.model_dump(), "on_record_loss": "return"})
    ff = await run_fake(m, tmp_path, checkpoint_path=tmp_path / "ck.json")
    s = ff.summary
    assert s is not None and s.reason == "aborted" and s.records_lost == ("checkpoint",)
    assert set(s.landed) == set(m.uav_ids) and ff.records()[-1]["records_lost"] == ["checkpoint"]
    assert len(ff.records("round")) == 1  # home after the first round's checkpoint failed


async def test_a_goal_out_of_reach_ends_the_run_after_the_wait(tmp_path: Path) -> None:
    async def script(ff: FakeFlight) -> None:
        await ff.rounds_done(1)
        ff.link("uav2").cut_link()
        ff.link("uav3").cut_link()

    m = mission(3, coverage={"beta": 1.0, "min_visits": 3},
                flight={**mission(3).flight.model_dump(), "unreachable_wait_s": 40.0})
    ff = await run_fake(m, tmp_path, script)
    s = ff.summary
    assert s is not None and s.reason == "unreachable" and not s.covered
    (note,) = [r for r in ff.records("event") if r["kind"] == "goal_unreachable"]
    hops = {i: h for i, h in enumerate(ff.swarm.graph.hop_from_base)}
    assert note["pool"] == 1 and note["nodes"] and all(hops[n] > 1 for n in note["nodes"])
    ended = ff.records("summary")[0]["t_s"]
    assert ended - note["t_s"] >= 40.0
    from swarmctl.cli.run import exit_code

    assert int(exit_code(s, interrupted=False)) == 5


@settings(max_examples=12, deadline=None)
@given(st.lists(st.floats(-100.0, 3000.0), min_size=3, max_size=3), st.floats(-100.0, 3000.0))
def test_every_goto_flies_its_layer_above_its_own_home_whatever_the_origin_says(
        homes: list[float], origin_alt: float) -> None:
    import asyncio
    import tempfile

    m = mission(3)
    m = m.model_copy(update={"origin": m.origin.model_copy(update={"alt_amsl_m": origin_alt})})

    async def fly() -> FakeFlight:
        with tempfile.TemporaryDirectory() as d:
            from swarmctl.control.clock import ManualClock
            from swarmctl.control.fake import FakeHub

            clock = ManualClock(10.0)
            hub = FakeHub(m, clock)
            for link, h in zip(hub.links.values(), homes, strict=True):
                link.home_alt_amsl_m = h
            ff = await run_fake(m, Path(d), hub=hub)
            ff.commands = ff.records("command")  # type: ignore[attr-defined]
            return ff

    ff = asyncio.run(fly())
    layers = {u.id: m.flight.altitude_m + i * m.flight.layer_spacing_m for i, u in enumerate(m.uavs)}
    home = dict(zip(m.uav_ids, homes, strict=True))
    cmds = ff.commands  # type: ignore[attr-defined]
    assert cmds and ff.summary is not None and ff.summary.covered
    for c in cmds:
        assert abs(c["alt_amsl_m"] - home[c["uav"]] - layers[c["uav"]]) <= 0.1, c


async def test_moves_fly_round_boxes_too_tall_for_the_layer_and_over_low_ones(tmp_path: Path) -> None:
    tall = {"x_m": 6.0, "y_m": 6.0, "width_m": 8.0, "height_m": 8.0}  # no top: taller than every layer
    m = mission(3, obstacles={"boxes": [tall]}, coverage={"beta": 1.0, "min_visits": 2})
    ff = await run_fake(m, tmp_path)
    assert ff.summary is not None and ff.summary.covered
    routes = [r for r in ff.records("event") if r["kind"] == "route"]
    assert routes, "some move had to go round the box"
    for s in ff.records("sample"):
        inside = 6.0 + 0.05 < s["x_m"] < 14.0 - 0.05 and 6.0 + 0.05 < s["y_m"] < 14.0 - 0.05
        assert not inside, s
    waypoint_gotos = [c for c in ff.records("command") if c["node"] is None]
    assert len(waypoint_gotos) >= len(routes)
    low = {**tall, "top_m": 3.0}  # 3 m + 2 m clearance is below the 6 m layer: flown over
    m2 = mission(3, obstacles={"boxes": [low]}, coverage={"beta": 1.0, "min_visits": 2})
    ff2 = await run_fake(m2, tmp_path / "low")
    assert not [r for r in ff2.records("event") if r["kind"] == "route"]


async def test_a_leaver_flies_home_round_a_tall_box_not_through_it(tmp_path: Path) -> None:
    tall = {"x_m": 6.0, "y_m": 0.5, "width_m": 8.0, "height_m": 13.0}  # a wall east of the homes

    async def script(ff: FakeFlight) -> None:
        await ff.until(lambda: (p := ff.swarm._fc.local("uav2")) is not None and p[0] > 15.0 and p[2] > 5.0)
        ff.link("uav2").battery_percent = 20.0  # beyond the wall: it must go round to get home
        await ff.until(lambda: ff.swarm.planner.states["uav2"].value == "left")
        await ff.until(lambda: not ff.link("uav2").truth().armed)

    # lookahead's rounds take uav2 beyond the wall (reach-cheap's trees keep it west of x = 12.5 m)
    m = mission(3, obstacles={"boxes": [tall]}, coverage={"beta": 1.0, "min_visits": 3},
                planner={"policy": "lookahead", "solver": "dual-ascent", "seed": 0})
    ff = await run_fake(m, tmp_path, script)
    body = ff.link("uav2").truth()
    assert math.hypot(body.x_m - body.home_xy[0], body.y_m - body.home_xy[1]) < 0.5  # home, not elsewhere
    left_t = next(r["t_s"] for r in ff.records("event") if r["kind"] == "uav_state" and r["new"] == "left")
    for s in ff.records("sample"):
        if s["uav"] == "uav2" and s["t_s"] >= left_t:
            assert not (6.05 < s["x_m"] < 13.95 and 0.55 < s["y_m"] < 13.45), s


async def test_a_uav_frozen_on_its_way_round_a_box_does_not_hold_up_the_round(tmp_path: Path) -> None:
    tall = {"x_m": 6.0, "y_m": 6.0, "width_m": 8.0, "height_m": 8.0}

    async def script(ff: FakeFlight) -> None:
        await ff.until(lambda: any(r["kind"] == "route" for r in ff.records("event")))
        routed = next(r["uav"] for r in ff.records("event") if r["kind"] == "route")
        ff.link(routed).frozen = True  # stops between waypoints, link fine
        await ff.until(lambda: ff.swarm.planner.states[routed].value == "missing")
        n = sum(isinstance(e, ev.RoundCompleted) for e in ff.seen)
        await ff.rounds_done(n + 2)  # the rounds go on without it
        ff.swarm.abort()

    m = mission(4, obstacles={"boxes": [tall]}, coverage={"beta": 1.0, "min_visits": 5})
    ff = await run_fake(m, tmp_path, script)
    stuck = [r for r in ff.records("event") if r["kind"] == "uav_state" and r["new"] == "missing"]
    assert stuck and stuck[0]["reason"] == "no progress"
    assert ff.summary is not None and ff.summary.reason == "aborted"


async def test_a_uav_with_no_home_yet_is_left_out_under_a_quorum_and_joins_once_its_fix_comes(
        tmp_path: Path) -> None:
    from swarmctl.control.clock import ManualClock
    from swarmctl.control.fake import FakeHub

    m = mission(3, flight={**mission(3).flight.model_dump(), "quorum": 2, "connect_timeout_s": 5},
                coverage={"beta": 1.0, "min_visits": 4})
    hub = FakeHub(m, ManualClock(10.0))
    hub.links["uav3"].home_known = False  # switched on without a GPS fix

    async def script(ff: FakeFlight) -> None:
        await ff.rounds_done(2)
        assert ff.swarm.planner.states["uav3"].value == "missing"
        ff.link("uav3").home_known = True  # the fix comes, and with it PX4's home

    ff = await run_fake(m, tmp_path, script, hub=hub)
    assert ff.states("uav3")[0] == "missing" and "active" in ff.states("uav3")
    assert ff.reasons("uav3")[0].startswith("no home position (HOME_POSITION) within 5 s (connected")
    first_two = [r for r in ff.records("round")][:2]
    assert all("uav3" not in r["available"] for r in first_two)
    assert ff.summary is not None and ff.summary.covered


async def test_a_uav_with_no_home_and_no_quorum_to_spare_is_one_clear_line_before_anything_flies(
        tmp_path: Path) -> None:
    from swarmctl.control.clock import ManualClock
    from swarmctl.control.fake import FakeHub

    m = mission(2, flight={**mission(2).flight.model_dump(), "connect_timeout_s": 5})
    clock = ManualClock(10.0)
    hub = FakeHub(m, clock)
    hub.links["uav2"].home_known = False
    async with clock.running(limit_wall_s=600.0):
        with pytest.raises(SetupError) as err:
            async with Swarm(m, clock=clock, hub_factory=hub):
                pass
    assert err.value.problems == [
        "uav2: no home position (HOME_POSITION) within 5 s (connected, a position but no home sent): without it "
        "there is no altitude to fly its layer above (wait for a GPS fix, or lower flight.quorum, now 2, to fly "
        "the others without it)"]
    assert not any(cmd for link in hub.links.values() for _, cmd in link.commands)  # nobody armed or flew
    assert hub.exited
