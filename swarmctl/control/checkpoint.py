"""Atomic checkpoints of a flight, bound to what they depend on, and checked whole before use.

Written to a temporary file in the same folder, flushed to disk, then renamed over the old one:
a crash at any instant leaves either the previous checkpoint or the new one, never half of one.
The run log is append-only beside it, so a resumed run continues both.

A checkpoint carries a fingerprint of everything its counts and states mean something for: the
map's nodes, links and link costs, the targets, the coverage and planner settings, the UAVs. A
resume against a mission whose fingerprint differs is refused, naming what differs: visit counts
of one map must never land on another's nodes. Loading validates the whole file (types, every
UAV id and node) before anything connects, so a bad file is one clear line and exit code 2.
"""

from __future__ import annotations

import hashlib
import json
import math
import os
from pathlib import Path
from typing import Any

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, ValidationError

from ..core.plan_events import PlanEvent
from ..core.roles import UavState
from ..errors import ExitCode, SwarmctlError
from ..world import World

__all__ = ["save_checkpoint", "load_checkpoint", "CheckpointError", "CHECKPOINT_VERSION", "fingerprint"]

CHECKPOINT_VERSION = 2  # 2: a fingerprint of the world it belongs to
MAX_CHECKPOINT_BYTES = 64 * 1024 * 1024


class CheckpointError(SwarmctlError):
    """A checkpoint that cannot be resumed from (or written): found before anything flies."""

    exit_code = ExitCode.INPUT


def _digest(value: Any) -> str:
    return hashlib.sha256(json.dumps(value, separators=(",", ":"), sort_keys=True).encode()).hexdigest()[:16]


def fingerprint(world: World) -> dict[str, str]:
    """One short digest per thing a checkpoint depends on (so a mismatch can say which)."""
    g, p, m = world.graph, world.planner, world.mission
    return {
        "nodes": _digest([[round(float(x), 6), round(float(y), 6)] for x, y in g.xy_m] + [int(g.base)]),
        "links": _digest([g.indptr.tolist(), g.indices.tolist()]),
        "link_costs": _digest([round(float(c), 9) for c in g.c_comm]),
        "targets": _digest([[t.node, t.task_s] for t in p.targets]),
        "coverage": _digest([p.beta, p.min_visits, p.normalise, p.window_rounds]),
        "planner": _digest([p.policy, p.solver, p.seed]),
        "uavs": _digest([[u.id, u.sysid] for u in m.uavs]),
    }


def save_checkpoint(path: Path, state: dict[str, Any]) -> None:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(path.name + ".tmp")
    try:
        with open(tmp, "w", encoding="utf-8") as f:
            json.dump({"version": CHECKPOINT_VERSION, **state}, f, separators=(",", ":"))
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)  # never leave a half-written .tmp behind
        raise


# --- the file's shape ----------------------------------------------------------------------------
class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True, strict=True)


Node = int
FiniteS = float


class _Counts(_Strict):
    total: list[int]
    recent: list[list[int]]


class _Idleness(_Strict):
    last_round: list[int]
    last_s: list[float]
    rounds: int = Field(ge=0)
    now_s: float = Field(ge=0, allow_inf_nan=False)
    seen: list[bool]
    whole: list[float] = Field(min_length=8, max_length=8)
    steady: list[float] | None = Field(min_length=8, max_length=8)


class _Planner(_Strict):
    round: int = Field(ge=0)
    states: dict[str, UavState]
    master: str | None
    last_master_node: Node
    last_nodes: dict[str, Node]
    busy: list[tuple[str, Node, int | None]]
    targets_done: list[Node]
    operator_target: Node | None
    counts: _Counts
    idleness: _Idleness | None = None  # written since patrol mode
    leaves_rejoins: tuple[int, int] | None = None
    short_run: int | None = Field(default=None, ge=0)  # written since the flight's short steps
    rng: dict[str, Any]
    pending: list[dict[str, Any]]


class _Checkpoint(_Strict):
    version: int
    mission: str
    t_s: float = Field(ge=0, allow_inf_nan=False)
    fingerprint: dict[str, str]
    planner: _Planner
    tasks: dict[str, float]
    released: list[str]


def _read(path: Path) -> tuple[str, Any]:
    try:
        size = path.stat().st_size
        if size > MAX_CHECKPOINT_BYTES:
            raise CheckpointError(f"{path}: {size} bytes is no checkpoint of ours (at most {MAX_CHECKPOINT_BYTES})")
        text = path.read_text(encoding="utf-8")
        return text, json.loads(text)
    except FileNotFoundError:
        raise CheckpointError(f"{path}: no checkpoint to resume from (run once with --checkpoint {path})") from None
    except UnicodeDecodeError:
        raise CheckpointError(f"{path}: not a checkpoint (not UTF-8 text)") from None
    except (OSError, json.JSONDecodeError, RecursionError) as exc:
        raise CheckpointError(f"{path}: unreadable checkpoint: {exc}") from None


def load_checkpoint(path: Path, world: World) -> dict[str, Any]:
    """The checkpoint at `path`, checked whole against `world`; CheckpointError (one line per
    problem, naming the field) when it cannot be resumed from."""
    path = Path(path)
    text, raw = _read(path)
    if not isinstance(raw, dict):
        raise CheckpointError(f"{path}: not a checkpoint (a JSON object written by --checkpoint)")
    if raw.get("version") != CHECKPOINT_VERSION:
        raise CheckpointError(f"{path}: checkpoint version {raw.get('version')!r} "
                              f"(this swarmctl reads {CHECKPOINT_VERSION}); start without --resume")
    if raw.get("mission") != world.mission.name:
        raise CheckpointError(f"{path}: checkpoint is of mission {raw.get('mission')!r}, not {world.mission.name!r}")
    try:
        ck = _Checkpoint.model_validate_json(text)  # JSON mode: arrays are tuples, strings enums
    except ValidationError as exc:
        lines = [f"{'.'.join(str(p) for p in e['loc'])}: {e['msg']}" for e in exc.errors()[:10]]
        raise CheckpointError("\n".join(f"{path}: {_printable(line)}" for line in lines)) from None
    problems = _fingerprint_problems(ck, world) or _semantic_problems(ck, world)
    if problems:
        raise CheckpointError("\n".join(f"{path}: {_printable(p)}" for p in problems))
    return raw


def _printable(text: str) -> str:
    """One line, whatever names the file put in it (a key may hold a newline)."""
    return "".join(c if c.isprintable() else repr(c)[1:-1] for c in text)


def _fingerprint_problems(ck: _Checkpoint, world: World) -> list[str]:
    now = fingerprint(world)
    differ = [k for k in now if ck.fingerprint.get(k) != now[k]] + [k for k in ck.fingerprint if k not in now]
    if not differ:
        return []
    return [f"fingerprint: the mission's {', '.join(differ)} differ from the checkpoint's; its counts belong "
            "to another map or setting (resume with the mission it was written for, or start without --resume)"]


def _semantic_problems(ck: _Checkpoint, world: World) -> list[str]:
    n, base = world.graph.n_nodes, world.graph.base
    ids = set(world.mission.uav_ids)
    p = ck.planner
    out: list[str] = []

    def node(where: str, v: int, *, coverage: bool = False) -> None:
        if not 0 <= v < n or (coverage and v == base):
            out.append(f"{where}: node {v} is not a {'coverage ' if coverage else ''}node of this map (0..{n - 1})")

    def uav(where: str, u: str | None) -> None:
        if u is not None and u not in ids:
            out.append(f"{where}: unknown UAV {u!r} (one of {sorted(ids)})")

    if set(p.states) != ids:
        out.append(f"planner.states: UAVs {sorted(p.states)} are not the mission's {sorted(ids)}")
    uav("planner.master", p.master)
    node("planner.last_master_node", p.last_master_node)
    for u, v in p.last_nodes.items():
        uav(f"planner.last_nodes.{u}", u)
        node(f"planner.last_nodes.{u}", v)
    for i, (u, v, left) in enumerate(p.busy):
        uav(f"planner.busy[{i}]", u)
        node(f"planner.busy[{i}]", v)
        if u in p.states and p.states[u] is not UavState.BUSY:
            out.append(f"planner.busy[{i}]: {u} is queued as busy but its state is {p.states[u].value}")
        if left is not None and left < 0:
            out.append(f"planner.busy[{i}]: {left} rounds left (>= 0)")
    for v in p.targets_done:
        node("planner.targets_done", v)
    if p.operator_target is not None:
        node("planner.operator_target", p.operator_target, coverage=True)
    if len(p.counts.total) != n or any(c < 0 for c in p.counts.total):
        out.append(f"planner.counts.total: {len(p.counts.total)} non-negative counts expected {n}")
    if p.idleness is not None:
        i_ = p.idleness
        if not len(i_.last_round) == len(i_.last_s) == len(i_.seen) == n:
            out.append(f"planner.idleness: {n} nodes expected in last_round, last_s and seen")
        if any(not math.isfinite(v) for v in [*i_.last_s, *i_.whole, *(i_.steady or [])]):
            out.append("planner.idleness: times must be finite")
    for i, r in enumerate(p.counts.recent):
        for v in r:
            node(f"planner.counts.recent[{i}]", v)
    try:
        np.random.default_rng().bit_generator.state = p.rng
    except (TypeError, ValueError, KeyError, OverflowError) as exc:
        out.append(f"planner.rng: not a generator state of this numpy ({exc})")
    for i, d in enumerate(p.pending):
        try:
            PlanEvent.from_record(d)
        except (KeyError, ValueError, TypeError) as exc:
            out.append(f"planner.pending[{i}]: not a planner event ({type(exc).__name__}: {exc})")
    for u, until in ck.tasks.items():
        uav(f"tasks.{u}", u)
        if not math.isfinite(until):
            out.append(f"tasks.{u}: {until} is no mission time")
    for u in ck.released:
        uav("released", u)
    return out
