"""`swarmctl run` as a user runs it: a real process, real signals, the stub on loopback."""

from __future__ import annotations

import asyncio
import json
import os
import signal
import sys
from pathlib import Path

import pytest
import yaml

from swarmctl.control.sitl import fleet_for_mission
from swarmctl.mission import Mission

from ..harness import check_log, make_mission, read

pytestmark = [pytest.mark.slow, pytest.mark.timeout(300)]
REPO = Path(__file__).resolve().parents[3]


def _write(mission: Mission, path: Path) -> Path:
    path.write_text(yaml.safe_dump(mission.model_dump(mode="json"), sort_keys=False))
    return path


async def _swarmctl(*args: str) -> asyncio.subprocess.Process:
    env = {**os.environ, "PYTHONPATH": str(REPO)}
    return await asyncio.create_subprocess_exec(
        sys.executable, "-m", "swarmctl", *args, cwd=REPO, env=env,
        stdout=asyncio.subprocess.PIPE, stderr=asyncio.subprocess.PIPE)


async def _wait_for(predicate, timeout_s: float, what: str) -> None:  # type: ignore[no-untyped-def]
    async def poll() -> None:
        while not predicate():
            await asyncio.sleep(0.1)

    try:
        await asyncio.wait_for(poll(), timeout_s)
    except TimeoutError:
        raise AssertionError(f"timed out waiting for {what}") from None


async def test_resume_after_kill_continues_with_the_same_counts(tmp_path):
    mission = make_mission(3, coverage={"beta": 1.0, "min_visits": 3})
    path = _write(mission, tmp_path / "m.yaml")
    ckpt, log = tmp_path / "ck.json", tmp_path / "run.jsonl"
    async with fleet_for_mission(mission, speed_factor=10):
        proc = await _swarmctl("run", str(path), "--speed-factor", "10", "--checkpoint", str(ckpt),
                               "--log", str(log), "--quiet")

        def checkpoint_round() -> int:
            try:
                return json.loads(ckpt.read_text())["planner"]["round"]
            except (OSError, ValueError, KeyError):
                return -1

        await _wait_for(lambda: checkpoint_round() >= 3, 90, "three checkpointed rounds")
        proc.kill()  # SIGKILL: no landing, no summary, no goodbye
        await proc.wait()
        saved = json.loads(ckpt.read_text())
        saved_round = saved["planner"]["round"]
        saved_counts = saved["planner"]["counts"]["total"]

        proc = await _swarmctl("run", str(path), "--speed-factor", "10", "--checkpoint", str(ckpt),
                               "--log", str(log), "--resume", "--quiet")
        out, err = await asyncio.wait_for(proc.communicate(), 200)
    assert proc.returncode == 0, err.decode()[-2000:]
    recs = check_log(log, mission)
    assert sum(r["type"] == "header" for r in recs) == 1
    marker = next(i for i, r in enumerate(recs) if r["type"] == "resume")
    assert recs[marker]["round"] == saved_round
    before = [r for r in recs[:marker] if r["type"] == "round" and r["round"] < saved_round]
    after = [r for r in recs[marker:] if r["type"] == "round"]
    assert [r["round"] for r in before] == list(range(saved_round))
    assert after[0]["round"] == saved_round
    counts = [0] * len(saved_counts)
    for r in before:
        for n in r["visits"]:
            counts[n] += 1
    assert counts == saved_counts  # nothing lost, nothing counted twice at the kill
    for r in after:
        for n in r["visits"]:
            counts[n] += 1
    summary = recs[-1]
    assert summary["type"] == "summary" and summary["covered"]
    assert [summary["counts"][str(i)] for i in range(len(counts))] == counts


# SIGHUP takes the same handler (tests/control/test_signals.py proves it is installed and
# aborts the swarm); a real process is flown here for Ctrl-C and for a service manager's TERM
@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM], ids=lambda s: s.name)
async def test_stop_signals_land_everyone_and_exit_130(tmp_path, sig):
    mission = make_mission(3, coverage={"beta": 1.0, "min_visits": 50})
    path = _write(mission, tmp_path / "m.yaml")
    log = tmp_path / "run.jsonl"
    proc = await _swarmctl("run", str(path), "--sitl", "--speed-factor", "10", "--log", str(log))

    def rounds() -> int:
        try:
            return sum(r["type"] == "round" for r in read(log))
        except (OSError, ValueError):
            return 0

    await _wait_for(lambda: rounds() >= 2, 90, "two rounds")
    proc.send_signal(sig)
    out, err = await asyncio.wait_for(proc.communicate(), 120)
    assert proc.returncode == 130, err.decode()[-2000:]
    summary = read(log)[-1]
    assert summary["type"] == "summary" and summary["reason"] == "aborted"
    assert sorted(summary["landed"]) == sorted(mission.uav_ids)
    assert "aborted" in out.decode()
    assert "round 0" in err.decode()  # the live status was shown


async def test_round_limit_exits_3_with_a_summary(tmp_path):
    mission = make_mission(3, coverage={"beta": 1.0, "min_visits": 50})
    path = _write(mission, tmp_path / "m.yaml")
    proc = await _swarmctl("run", str(path), "--sitl", "--speed-factor", "10", "--max-rounds", "2", "--quiet")
    out, err = await asyncio.wait_for(proc.communicate(), 120)
    assert proc.returncode == 3, err.decode()[-2000:]
    assert "round_limit: 2 rounds" in out.decode()


async def test_bad_invocations_exit_2_with_one_clear_line(tmp_path):
    mission = make_mission(2)
    path = _write(mission, tmp_path / "m.yaml")
    proc = await _swarmctl("run", str(path), "--resume")
    _, err = await asyncio.wait_for(proc.communicate(), 60)
    assert proc.returncode == 2 and "--resume needs --checkpoint" in err.decode()
    proc = await _swarmctl("run", str(path), "--resume", "--checkpoint", str(tmp_path / "none.json"), "--sitl",
                           "--speed-factor", "10")
    _, err = await asyncio.wait_for(proc.communicate(), 60)
    assert proc.returncode == 2 and "no checkpoint to resume from" in err.decode()
    for flag in ("--log", "--checkpoint"):  # a folder where a file belongs: refused before any flight
        proc = await _swarmctl("run", str(path), flag, str(tmp_path), "--sitl", "--speed-factor", "10")
        _, err = await asyncio.wait_for(proc.communicate(), 60)
        lines = [x for x in err.decode().splitlines() if x.startswith("swarmctl run:")]
        assert proc.returncode == 2 and len(lines) == 1 and f"{flag} {tmp_path}: is a folder" in lines[0], err
        assert "Traceback" not in err.decode()
    (tmp_path / "ck.json").write_text(json.dumps({"version": 2, "mission": mission.name, "planner": []}))
    proc = await _swarmctl("run", str(path), "--resume", "--checkpoint", str(tmp_path / "ck.json"))
    _, err = await asyncio.wait_for(proc.communicate(), 60)
    assert proc.returncode == 2 and "Traceback" not in err.decode() and "ck.json: " in err.decode()
