"""Checkpoints: atomic, bound to the world they were written for, checked whole before use; and
output paths checked before anything connects."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from swarmctl.control.checkpoint import (
    CHECKPOINT_VERSION,
    CheckpointError,
    fingerprint,
    load_checkpoint,
    save_checkpoint,
)
from swarmctl.control.clock import ManualClock
from swarmctl.control.fake import FakeHub
from swarmctl.control.recorder import OutputPathError, output_path_problem
from swarmctl.control.swarm import Swarm, flight_world
from swarmctl.mission import Mission
from swarmctl.world import World, build_world

from .fakeflight import run_fake
from .harness import make_mission


def mission(**sections: Any) -> Mission:
    return make_mission(3, ports=[22001, 22002, 22003], **sections)


def world(**sections: Any) -> World:
    return flight_world(build_world(mission(**sections)))


async def written(tmp_path: Path) -> tuple[Path, dict[str, Any]]:
    """A real checkpoint: two rounds flown with fake vehicles, then aborted."""
    ckpt = tmp_path / "run.ckpt"

    async def two(ff: Any) -> None:
        await ff.rounds_done(2)
        ff.swarm.abort()

    await run_fake(mission(coverage={"beta": 1.0, "min_visits": 2}), tmp_path, two, checkpoint_path=ckpt)
    return ckpt, json.loads(ckpt.read_text())


def test_a_checkpoint_is_written_atomically(tmp_path: Path) -> None:
    path = tmp_path / "sub" / "ck.json"
    save_checkpoint(path, {"mission": "m"})
    save_checkpoint(path, {"mission": "n"})
    assert json.loads(path.read_text()) == {"version": CHECKPOINT_VERSION, "mission": "n"}
    assert [p.name for p in path.parent.iterdir()] == ["ck.json"]  # no .tmp left behind

    class Unserialisable:
        pass

    with pytest.raises(TypeError):
        save_checkpoint(path, {"mission": Unserialisable()})
    assert json.loads(path.read_text())["mission"] == "n" and [p.name for p in path.parent.iterdir()] == ["ck.json"]


async def test_a_good_checkpoint_loads(tmp_path: Path) -> None:
    ckpt, state = await written(tmp_path)
    w = world(coverage={"beta": 1.0, "min_visits": 2})
    assert load_checkpoint(ckpt, w) == state and state["fingerprint"] == fingerprint(w)


HOSTILE: list[tuple[str, Any, str]] = [
    ("empty-list", [], "not a checkpoint"),
    ("null", None, "not a checkpoint"),
    ("string", "x", "not a checkpoint"),
    ("tasks-as-list", {"tasks": ["uav1"]}, "tasks: Input should be an object"),
    ("recent-out-of-range", {"planner.counts.recent": [[9999]]}, "planner.counts.recent[0]: node 9999"),
    ("busy-ghost", {"planner.busy": [["ghost", 3, None]]}, "planner.busy[0]: unknown UAV 'ghost'"),
    ("master-ghost", {"planner.master": "ghost"}, "planner.master: unknown UAV 'ghost'"),
    ("bool-round", {"planner.round": True}, "planner.round: Input should be a valid integer"),
    ("nan-time", {"t_s": "NaN"}, "t_s"),
    ("counts-short", {"planner.counts.total": [0, 1]}, "planner.counts.total"),
    ("bad-rng", {"planner.rng": {"bit_generator": "nope"}}, "planner.rng"),
    ("bad-pending", {"planner.pending": [{"kind": "explode"}]}, "planner.pending[0]"),
    ("released-ghost", {"released": ["ghost"]}, "released: unknown UAV 'ghost'"),
    ("old-version", {"version": 1}, "checkpoint version 1"),
    ("other-mission", {"mission": "elsewhere"}, "of mission 'elsewhere'"),
]


def _with(state: dict[str, Any], change: Any) -> Any:
    if not isinstance(change, dict):
        return change
    out = json.loads(json.dumps(state))
    for dotted, value in change.items():
        *parents, last = dotted.split(".")
        node = out
        for k in parents:
            node = node[k]
        node[last] = value
    return out


@pytest.mark.parametrize("name, change, message", HOSTILE, ids=[h[0] for h in HOSTILE])
async def test_a_hostile_checkpoint_is_one_clear_error_before_anything_connects(
        tmp_path: Path, name: str, change: Any, message: str) -> None:
    ckpt, state = await written(tmp_path)
    bad = _with(state, change)
    ckpt.write_text(json.dumps(bad) if name != "nan-time" else json.dumps(bad).replace('"NaN"', "NaN"))
    m = mission(coverage={"beta": 1.0, "min_visits": 2})
    clock = ManualClock(10.0)
    hub = FakeHub(m, clock)
    with pytest.raises(CheckpointError, match=message.replace("[", r"\[").replace("]", r"\]")) as err:
        async with Swarm(m, clock=clock, hub_factory=hub, checkpoint_path=ckpt, resume=True):
            pass
    assert not hub.entered  # refused before any link was opened
    assert all(line.startswith(str(ckpt)) for line in str(err.value).splitlines())


async def test_non_utf8_and_oversized_files_are_refused(tmp_path: Path) -> None:
    w = world()
    path = tmp_path / "ck.json"
    path.write_bytes(b"\xff\xfe\x00garbage")
    with pytest.raises(CheckpointError, match="not UTF-8"):
        load_checkpoint(path, w)
    path.write_text("[" * 100_000)
    with pytest.raises(CheckpointError, match="unreadable"):
        load_checkpoint(path, w)


@pytest.mark.parametrize("what, sections", [
    ("nodes", {"obstacles": {"boxes": [{"x_m": 10, "y_m": 10, "width_m": 4, "height_m": 4}]}}),
    ("coverage", {"coverage": {"beta": 2.0, "min_visits": 2}}),
    ("targets", {"targets": [{"x_m": 12.5, "y_m": 12.5, "task_s": 45}]}),
])
async def test_a_checkpoint_of_another_world_is_refused_naming_what_differs(
        tmp_path: Path, what: str, sections: dict[str, Any]) -> None:
    ckpt, _ = await written(tmp_path)
    base = {"coverage": {"beta": 1.0, "min_visits": 2}}
    with pytest.raises(CheckpointError, match=f"fingerprint: the mission's .*{what}"):
        load_checkpoint(ckpt, world(**{**base, **sections}))


def test_output_paths_are_checked_before_connecting(tmp_path: Path) -> None:
    (tmp_path / "afile").write_text("x")
    assert output_path_problem(tmp_path, "--log") is not None
    assert "is a file, not a folder" in (output_path_problem(tmp_path / "afile" / "run.jsonl", "--log") or "")
    assert output_path_problem(tmp_path / "new" / "deeper" / "run.jsonl", "--log") is None


async def test_a_swarm_with_a_folder_for_its_log_refuses_before_connecting(tmp_path: Path) -> None:
    m = mission()
    clock = ManualClock(10.0)
    hub = FakeHub(m, clock)
    with pytest.raises(OutputPathError, match="--checkpoint .*is a folder"):
        async with Swarm(m, clock=clock, hub_factory=hub, checkpoint_path=tmp_path):
            pass
    assert not hub.entered


async def test_resume_after_the_log_was_deleted_starts_a_log_that_says_so(tmp_path: Path) -> None:
    ckpt, state = await written(tmp_path)
    (tmp_path / "run.jsonl").unlink()
    ff = await run_fake(mission(coverage={"beta": 1.0, "min_visits": 2}), tmp_path, checkpoint_path=ckpt,
                        resume=True)
    header = ff.records()[0]
    assert header["type"] == "header" and header["resumed_from_round"] == state["planner"]["round"]
    assert [header["counts"][str(i)] for i in range(len(state["planner"]["counts"]["total"]))] == \
        state["planner"]["counts"]["total"]
    final = ff.records()[-1]["counts"]
    later = ff.records("round")
    for n, c in header["counts"].items():  # restored counts + this log's visits = the summary
        assert final[n] == c + sum(r["visits"].count(int(n)) for r in later)





def _mutations() -> st.SearchStrategy[Any]:
    leaf = st.one_of(st.none(), st.booleans(), st.integers(-10**20, 10**20), st.floats(allow_nan=True),
                     st.text(max_size=8), st.just("ghost"), st.just(-1), st.just(10**9))
    return st.recursive(leaf, lambda inner: st.one_of(st.lists(inner, max_size=4),
                                                      st.dictionaries(st.text(max_size=6), inner, max_size=4)),
                        max_leaves=12)


def _paths(value: Any, prefix: tuple[Any, ...] = ()) -> list[tuple[Any, ...]]:
    out = [prefix]
    if isinstance(value, dict):
        for k, v in value.items():
            out += _paths(v, prefix + (k,))
    elif isinstance(value, list):
        for i, v in enumerate(value[:6]):
            out += _paths(v, prefix + (i,))
    return out


@pytest.fixture(scope="module")
def good_checkpoint(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Any]:
    import asyncio

    return asyncio.run(written(tmp_path_factory.mktemp("ck")))[1]


# derandomised: CI runs the same 150 mutations every time (a new find must not turn CI red at
# random); widen it locally with HYPOTHESIS settings or more examples when hunting
@settings(max_examples=150, deadline=None, derandomize=True,
          suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(data=st.data())
def test_a_mutated_checkpoint_loads_or_is_refused_with_a_checkpoint_error(
        good_checkpoint: dict[str, Any], tmp_path: Path, data: st.DataObject) -> None:
    state = json.loads(json.dumps(good_checkpoint))
    for _ in range(data.draw(st.integers(1, 3))):
        path = data.draw(st.sampled_from(_paths(state)))
        new = data.draw(_mutations())
        if not path:
            state = new
            continue
        node = state
        for k in path[:-1]:
            node = node[k]
        if data.draw(st.booleans()) and isinstance(node, dict):
            node.pop(path[-1], None)
        else:
            node[path[-1]] = new
    target = tmp_path / "fuzz.ckpt"
    target.write_text(json.dumps(state, allow_nan=True))
    w = world(coverage={"beta": 1.0, "min_visits": 2})
    try:
        loaded = load_checkpoint(target, w)
    except CheckpointError as exc:
        assert str(exc) and all(line.startswith(str(target)) for line in str(exc).splitlines())
        return
    # accepted: then restoring it must work too (what the controller does next)
    from swarmctl.core.rounds import RoundPlanner

    RoundPlanner(w.graph, w.mission.uav_ids, w.planner).restore(loaded["planner"])
