"""The round state machine: UAV states and observed nodes in, a RoundPlan out.

One round (the chapter's interleaved rounds):
  1. the master picks its next node: a busy master holds; else an operator's target; else the
     policy's step;
  2. the chain from the base to that node is solved with at most K hops, K = UAVs in the pool,
     on c_tot = c_comm + beta * count(destination) with the counts before the round;
     (the `reach` policy instead plans the chain and the spares together, core.tree_plan: the
     plan's solver is then "tree");
  3. relay and spare nodes are assigned to the other pool UAVs with the least travel;
  4. the caller flies (or, in the simulator, teleports) and reports which UAV reached which
     node; `commit` counts each distinct reached node once, runs busy timers and starts
     target tasks.

The planner is pure and deterministic for a given seed, holds no I/O, and its whole state
round-trips through `snapshot()` / `restore()` as plain JSON data, so the controller can
checkpoint it every round.

Speed (issue 12) lives behind three boundaries, each giving the plain code's results bit for
bit: a round's chains (round_chains.py: weights read per visited edge, one windowed layered
pass shared by the lookahead and the solve, per-map tables built once), the spare trees
(spares.py) and the frontier distance (graph.hops_to_nearest). tests/core/test_planner_golden.py
replays rounds recorded before them.
"""

from __future__ import annotations

import itertools
from collections.abc import Iterator, Sequence
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from . import patrol
from .assign import assign_nodes
from .coverage import VisitCounts
from .graph import MapGraph
from .idleness import Idleness
from .plan_events import (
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
from .policy import Policy, StepContext, make_policy
from .policy_reach import ReachPolicy
from .policy_reach_ahead import Jobs, ReachAheadPolicy
from .policy_reach_cheap import ReachCheapPolicy
from .roles import UavState, next_state
from .round_chains import ChainKernel, RoundChains
from .tree_plan import Tree
from .vocab import Solver

__all__ = ["PlannerConfig", "RoundPlan", "RoundOutcome", "RoundPlanner", "SHORT_CANDIDATES", "SHORT_KEPT",
           "SHORT_RUN", "SHORT_STEPS", "TRIAL_MAX_ROUNDS", "TargetSpec"]

SHORT_STEPS = 4  # rounds `short_steps` yields: the least travel few (each costs the flight a transition search)
SHORT_CANDIDATES = 16  # neighbours it solves a chain to, the nearest first
SHORT_RUN = 3  # short steps in a row at most: then the policy's round is flown as it is
SHORT_KEPT = 2  # steps keeping the chain flown, offered after the solved ones (they cover least)
TRIAL_MAX_ROUNDS = 5000  # a cover_trial's rounds at most when not told: the mission's default round cap


@dataclass(frozen=True)
class TargetSpec:
    node: int
    task_rounds: int | None  # None: the task lasts until the caller frees the UAV (flight: task_s)
    task_s: float = 0.0  # the task's time; the planner only passes it on (target_found) to the timer


@dataclass(frozen=True)
class PlannerConfig:
    beta: float = 1.0
    policy: str = "reach-cheap"  # the mission's default (mission.model.Planner)
    solver: Solver = "dual-ascent"
    seed: int = 0
    min_visits: int = 1
    normalise: bool = False
    window_rounds: int | None = None
    targets: tuple[TargetSpec, ...] = ()
    # long-term patrol (core.patrol): the mode, each node's revisit period (empty: none; inf: that
    # node has none) and what the policy and c_cov read in patrol mode ("idleness" levels, or the
    # visit "counts" as in visits mode)
    mode: str = "visits"
    revisit_s: tuple[float, ...] = ()
    patrol_term: str = "idleness"
    patrol_levels: int = patrol.LEVELS


@dataclass(frozen=True)
class RoundPlan:
    round: int
    master: str | None
    master_node: int | None
    chain: tuple[int, ...]  # base ... master_node; empty when nobody can fly
    assignment: dict[str, int]  # every UAV that flies this round -> its node
    relays: tuple[int, ...]
    spares: tuple[int, ...]
    available: tuple[str, ...]  # the chain pool (busy master included)
    comm_cost: float
    total_cost: float
    bottleneck_cost: float  # the worst single link of the chain (c_comm)
    solver: str  # the solver that produced the chain (after any fallback)
    events: tuple[PlanEvent, ...] = ()


@dataclass(frozen=True)
class RoundOutcome:
    round: int
    visits: tuple[int, ...]
    events: tuple[PlanEvent, ...]
    covered: bool


@dataclass
class _Busy:
    node: int
    rounds_left: int | None  # None: until freed


@dataclass
class RoundPlanner:
    graph: MapGraph
    uav_ids: tuple[str, ...]
    config: PlannerConfig = PlannerConfig()
    round: int = 0
    # where a policy makes what it computes ahead (reach-ahead's cycles): None, at the round that
    # first plays it; a flight hands a worker thread (control.cycle_jobs)
    jobs: Jobs | None = None
    states: dict[str, UavState] = field(init=False)
    master: str | None = field(init=False)
    last_master_node: int = field(init=False)
    last_nodes: dict[str, int] = field(init=False)
    busy: dict[str, _Busy] = field(init=False)  # insertion order = the busy queue
    targets_done: set[int] = field(init=False)
    operator_target: int | None = field(init=False)

    def __post_init__(self) -> None:
        if len(set(self.uav_ids)) != len(self.uav_ids) or not self.uav_ids:
            raise ValueError("uav_ids must be non-empty and unique")
        self.states = {u: UavState.ACTIVE for u in self.uav_ids}
        self.master = self.uav_ids[0]
        self.last_master_node = self.graph.base
        self.last_nodes = {u: self.graph.base for u in self.uav_ids}
        self.busy = {}
        self.targets_done = set()
        self.operator_target = None
        self.leaves = self.rejoins = 0  # applied leave and rejoin events (battery rotation)
        self.short_run = 0  # rounds flown in a row as short steps (short_steps stops at SHORT_RUN)
        self.counts = VisitCounts(
            self.graph.n_nodes, self.graph.base, self.config.normalise, self.config.window_rounds,
            self.graph.hop_from_base <= len(self.uav_ids),
        )
        periods_s = patrol.node_periods_s(self.config.revisit_s, self.graph.n_nodes)
        self.idleness = Idleness(self.counts.targets(), periods_s)
        self.rng = np.random.default_rng(self.config.seed)
        if self.config.policy == "reach":
            self.policy: Policy = ReachPolicy()
        elif self.config.policy == "reach-ahead":
            self.policy = ReachAheadPolicy(self.jobs)
        elif self.config.policy == "reach-cheap":
            # a visits run races its cycle against `lookahead`'s rounds (core.policy_reach_cheap)
            self.policy = ReachCheapPolicy(self.jobs, self.cover_trial if self.config.mode == "visits" else None)
        else:
            self.policy = make_policy(self.config.policy)
        prepare = getattr(self.policy, "prepare", None)
        if prepare is not None:  # a policy that makes something ahead for the starting pool
            prepare(self.graph, len(self.uav_ids), self.counts.targets())
        self._pending: list[PlanEvent] = []
        self._target_nodes = {t.node: t for t in self.config.targets}
        self._kernel: ChainKernel | None = None

    # --- events and operator calls -----------------------------------------------------------
    def apply_event(self, uav: str, kind: str, rounds: int | None = None, reason: str = "") -> bool:
        """Move `uav` through the state table. Returns False when the event does not apply."""
        if uav not in self.states:
            raise KeyError(f"unknown UAV {uav!r}")
        new = next_state(self.states[uav], kind)
        if new is None:
            self._pending.append(UavEvent(uav, kind, False, reason))
            return False
        old = self.states[uav]
        self.states[uav] = new
        self.leaves += kind == "leave"
        self.rejoins += kind == "rejoin"
        if new is UavState.BUSY:
            self.busy[uav] = _Busy(self.last_nodes[uav], rounds)
            self._pending.append(UavEvent(uav, kind, True, reason, self.last_nodes[uav], rounds))
            return True
        if old is UavState.BUSY:
            del self.busy[uav]
        self._pending.append(UavEvent(uav, kind, True, reason))
        return True

    def set_master(self, uav: str) -> None:
        """Operator: make `uav` the master (it must be ACTIVE; a busy queue still takes precedence)."""
        if self.states.get(uav) is not UavState.ACTIVE:
            raise ValueError(f"{uav} cannot be master: it is {self.states.get(uav)}")
        self.master = uav
        self._pending.append(MasterAssignment(uav))

    def set_master_target(self, node: int) -> None:
        """Operator: the master's next node (checked against the pool's reach when planned)."""
        if not 0 <= node < self.graph.n_nodes or node == self.graph.base:
            raise ValueError(f"node {node} is not a coverage node of this map")
        self.operator_target = int(node)

    def note_position(self, uav: str, node: int) -> None:
        self.last_nodes[uav] = int(node)

    # --- planning ------------------------------------------------------------------------------
    def pool(self) -> list[str]:
        return [u for u in self.uav_ids if self.states[u] is UavState.ACTIVE]

    def _choose_master(self, pool: list[str]) -> tuple[str | None, bool]:
        """(master, is_busy). Busy queue head first; a lost master goes to the nearest pool UAV."""
        if self.busy:
            return next(iter(self.busy)), True
        if self.master in pool:
            return self.master, False
        if not pool:
            return None, False
        ref = self.graph.xy_m[self.last_master_node]
        d = [float(np.linalg.norm(self.graph.xy_m[self.last_nodes[u]] - ref)) for u in pool]
        new = pool[int(np.argmin(d))]  # argmin keeps the first: mission order breaks ties
        if self.master is not None:
            self._pending.append(MasterChange(self.master, new, str(self.states[self.master].value)))
        return new, False

    def _nearest_uav(self, pool: list[str], node: int, prefer: str, events: list[PlanEvent]) -> str:
        """The pool UAV nearest `node` (the current master on ties) takes the master role."""
        xy = self.graph.xy_m
        d = {u: float(np.linalg.norm(xy[self.last_nodes[u]] - xy[node])) for u in pool}
        best = min(d.values())
        if d[prefer] <= best + 1e-9:
            return prefer
        new = next(u for u in pool if d[u] <= best + 1e-9)
        events.append(MasterChange(prefer, new, "handover"))
        self.master = new
        return new

    def _patrol_weighted(self) -> np.ndarray | None:
        """Every node's period-weighted idleness, whose staleness levels stand in for the counts
        (core.patrol) when patrolling on idleness; None otherwise."""
        if self.config.mode != "patrol" or self.config.patrol_term != "idleness" or self.config.policy == "chapter":
            return None  # the chapter's loop reads counts (its own long-term remedies: normalise, window)
        i = self.idleness
        return patrol.weighted_idleness(i.idle_s(), i.period_s, i.targets)

    def _chains(self, max_hops: int, levels: np.ndarray | None) -> RoundChains:
        """This round's chains (weights from the counts before the round, or from the patrol's
        staleness levels); see round_chains. c_tot = c_comm + beta * (count or level) of the head."""
        if self._kernel is None:
            self._kernel = ChainKernel(self.graph)  # once per planner: the graph never changes
        beta = self.config.beta
        if levels is None:
            term = self.counts.node_term(beta)
        else:
            term = beta * np.asarray(levels, dtype=np.float64) if beta else None
        return RoundChains(self._kernel, term, max_hops)

    def _round_terms(self, k: int) -> tuple[np.ndarray | None, np.ndarray | None, np.ndarray, RoundChains]:
        """(period-weighted idleness or None, its levels or None, what the policy reads as
        counts, the round's chains for a pool of k)."""
        weighted = self._patrol_weighted()
        levels = None if weighted is None else patrol.levels_of(weighted, self.idleness.targets,
                                                                 self.config.patrol_levels)
        counts = self.counts.total if levels is None else levels
        return weighted, levels, counts, self._chains(k, levels)

    def _chain_costs(self, chains: RoundChains, nodes: Sequence[int]) -> tuple[float, float, float]:
        """A round's chain costs as RoundPlan keeps them: (c_comm summed, c_tot, the dearest hop's c_comm)."""
        hop_costs = [self.graph.edge_cost(a, b) for a, b in itertools.pairwise(nodes)]
        return float(sum(hop_costs)), chains.path_cost(tuple(nodes)), float(max(hop_costs)) if hop_costs else 0.0

    def plan(self, uav_nodes: dict[str, int] | None = None) -> RoundPlan:
        """Plan the next round. `uav_nodes` gives observed nodes (missing entries: last known)."""
        for u, n in (uav_nodes or {}).items():
            self.note_position(u, n)
        g = self.graph
        pool = self.pool()
        master, master_busy = self._choose_master(pool)
        events = list(self._pending)
        self._pending.clear()
        holders = {u: b.node for u, b in self.busy.items() if u != master}
        if master is None:
            return RoundPlan(self.round, None, None, (), dict(holders), (), (), (), 0.0, 0.0, 0.0,
                             self.config.solver, tuple(events + [EmptyPool()]))
        if master != self.master and not master_busy:
            self.master = master
        elif master_busy and master != self.master:
            events.append(MasterChange(self.master, master, "busy"))
            self.master = master
        chain_pool = pool + ([master] if master_busy else [])
        k = len(chain_pool)
        weighted, levels, counts, chains = self._round_terms(k)
        here = self.last_nodes[master]
        tree: Tree | None = None

        if master_busy:
            master_node = self.busy[master].node
        elif self.operator_target is not None and g.hop_from_base[self.operator_target] <= k:
            master_node = self.operator_target
            self.operator_target = None
            events.append(OperatorTarget(master_node))
        else:
            if self.operator_target is not None:
                events.append(UnreachableOperatorTarget(self.operator_target))
                self.operator_target = None
            # one layered pass serves every candidate (and the solve below)
            others = tuple(self.last_nodes[u] for u in pool if u != master)
            ctx = StepContext(g, counts, self.counts.targets(), here, k, self.rng, chains.nodes_to, others,
                              chains.want, staleness=levels is not None, idleness=weighted)
            tree = self.policy.configuration(ctx) if isinstance(self.policy, ReachPolicy) else None
            master_node = tree.chain[-1] if tree is not None else int(self.policy.master_step(ctx))
            if getattr(self.policy, "hands_on_master", False):
                master = self._nearest_uav(pool, master_node, prefer=master, events=events)
                here = self.last_nodes[master]

        nodes: tuple[int, ...] | None
        if tree is not None:  # the policy planned chain and spares together (core.tree_plan)
            nodes, solver_used = tree.chain, "tree"
        else:
            nodes, solver_used = chains.solve(self.config.solver, master_node)
        if nodes is None:
            # cannot happen for reachable nodes; hold everyone where they are rather than guess
            events.append(NoChain(master_node))
            return RoundPlan(self.round, master, here, (), {u: self.last_nodes[u] for u in chain_pool} | holders,
                             (), (), tuple(chain_pool), 0.0, 0.0, 0.0, solver_used, tuple(events))
        relays = list(nodes[1:-1])
        n_spares = k - (len(nodes) - 1)
        ctx = StepContext(g, counts, self.counts.targets(), master_node, k, self.rng, lambda n: None)
        if tree is not None:
            spares = list(tree.spares) + [g.base] * (n_spares - len(tree.spares))
        else:
            spares = list(self.policy.spares(ctx, list(nodes[1:]), n_spares)) if n_spares > 0 else []
        positions = {u: self.last_nodes[u] for u in chain_pool}
        assignment = assign_nodes(g.xy_m, positions, master, master_node, relays + spares)
        assignment.update(holders)
        comm, total, bottleneck = self._chain_costs(chains, nodes)
        self.last_master_node = master_node
        return RoundPlan(
            round=self.round,
            master=master,
            master_node=master_node,
            chain=tuple(int(n) for n in nodes),
            assignment=assignment,
            relays=tuple(relays),
            spares=tuple(int(s) for s in spares),
            available=tuple(chain_pool),
            comm_cost=comm,
            total_cost=total,
            bottleneck_cost=bottleneck,
            solver=solver_used,
            events=tuple(events),
        )

    def short_steps(self, plan: RoundPlan, limit: int = SHORT_STEPS, kept: Sequence[int] = ()) -> Iterator[RoundPlan]:
        """Other rounds to fly instead of `plan` when its move cannot be flown with every UAV
        heard (the flight's transition rule says so; the simulator never asks): the master steps
        to a neighbour of the node it is at, the chapter's one-node step, instead of the
        policy's node; the chain is solved to it as `plan()` solves, the relays go to the UAVs
        nearest them (least travel), and every other UAV stays at the node it is at.

        Why: the policy may send the master, or hand the role to another UAV, far across the
        map; the swarm then swings across it, and with the spares spread on the far side no
        order of moves may keep them all in the mesh (a spare cut off is unheard, and PX4
        returns it home by itself). A one-node step is a small move from a joined configuration
        to a joined one, and the smaller the move the likelier the transition rule certifies it:
        of the master's neighbours (the `SHORT_CANDIDATES` nearest, none another UAV stands on),
        the rounds are yielded those nearer the policy's node first, then the least total travel
        (every UAV's straight way from its node to its new one), the least visited (the levels
        in patrol mode), the lowest id; at most `limit`. At most `SHORT_RUN` rounds in a row
        are short steps (`commit` counts them): a policy that keeps asking for the same far node
        would otherwise have the master step back and forth beside it forever (seen in a
        simulated flight: 2,000 rounds between two nodes); after that its round is flown as the
        transition rule grades it.
        Measured on a flown patrol round that nothing certified: of 13 neighbours, the one
        round that kept everyone was the least travel (46 m against 87-115 m) and the 11th in
        visit order. `kept`: the chain the swarm flies now (the last round's); each neighbour
        its last relay links to is also offered with that chain kept and the master's hop alone
        moved, the smallest move there is (where the cheapest chain to every neighbour runs on
        the other side of a box, a solved one swings the relays through its radio shadow,
        which no order of moves keeps joined); these come after the solved ones, at most
        `SHORT_KEPT` (they cover least: everyone else holds). None for a busy master (its node
        is its task's) or when `plan` has no master. Reads the planner's state and does not
        change it: `commit` takes whichever round is flown."""
        if plan.master is None or plan.master_node is None or plan.master in self.busy or not plan.chain \
                or self.short_run >= SHORT_RUN:
            return
        g = self.graph
        here = self.last_nodes[plan.master]
        k = len(plan.available)
        _, _, counts, chains = self._round_terms(k)
        xy = g.xy_m
        holders = {u: n for u, n in plan.assignment.items() if u not in plan.available}  # busy: at their task
        positions = {u: self.last_nodes[u] for u in plan.available}
        # a node another UAV stands on is not the master's to step to: that UAV holds (or relays) there
        taken = {n for u, n in positions.items() if u != plan.master} | set(holders.values())
        near = [int(n) for n in g.neighbors(here) if n != g.base and n != plan.master_node and n not in taken
                and g.hop_from_base[n] <= k]
        near.sort(key=lambda n: (float(np.linalg.norm(xy[n] - xy[here])), n))
        near = near[:SHORT_CANDIDATES]
        chains.want(near)
        ranked: list[tuple[bool, bool, float, float, int, RoundPlan]] = []
        tried: set[tuple[int, ...]] = set()
        keepable = len(kept) >= 2 and kept[0] == g.base and len(kept) - 1 <= k
        for node, keep in [(n, False) for n in near] + [(n, True) for n in near if keepable]:
            nodes: tuple[int, ...] | None
            if keep:
                if node in kept[:-1] or not g.has_edge(kept[-2], node):
                    continue
                nodes, solver_used = (*(int(n) for n in kept[:-1]), node), "kept"
            else:
                nodes, solver_used = chains.solve(self.config.solver, node)
            if nodes is None or len(nodes) - 1 > k or tuple(nodes) in tried:
                continue
            tried.add(tuple(nodes))
            relays = list(nodes[1:-1])
            assignment = assign_nodes(xy, positions, plan.master, node, relays)
            held = {u: positions[u] for u in plan.available if u not in assignment}
            assignment = assignment | held | holders
            comm, total, bottleneck = self._chain_costs(chains, nodes)
            travel_m = sum(float(np.linalg.norm(xy[n] - xy[positions[u]])) for u, n in assignment.items()
                           if u in positions)
            goal = xy[plan.master_node]
            closer = bool(np.linalg.norm(xy[node] - goal) < np.linalg.norm(xy[here] - goal))
            ranked.append((keep, not closer, round(travel_m, 6), float(counts[node]), node, replace(
                plan, master_node=node, chain=tuple(int(n) for n in nodes), assignment=assignment,
                relays=tuple(relays), spares=tuple(sorted(held.values())), comm_cost=comm, total_cost=total,
                bottleneck_cost=bottleneck, solver=solver_used,
                events=(*plan.events, ShortStep(plan.master, plan.master_node, node)))))
        ranked.sort(key=lambda r: r[:5])
        solved = [r[-1] for r in ranked if not r[0]]
        yield from solved[:limit]
        yield from [r[-1] for r in ranked if r[0]][:SHORT_KEPT]

    def commit(self, plan: RoundPlan, reached: dict[str, int], t_s: float | None = None) -> RoundOutcome:
        """Record the round: `reached` maps each UAV that got to a node to that node; `t_s` is the
        mission time the round ended at (idleness; without it a round counts as one second)."""
        for u, n in reached.items():
            self.note_position(u, n)
        if plan.chain and plan.master_node is not None:
            self.last_master_node = plan.master_node  # the round flown (a short step, say), as plan() set it
        self.short_run = self.short_run + 1 if any(isinstance(e, ShortStep) for e in plan.events) else 0
        visits = self.counts.add_round(list(reached.values()))
        self.idleness.visit(visits, float(self.round + 1) if t_s is None else t_s)
        events: list[PlanEvent] = []
        for u in list(self.busy):
            b = self.busy[u]
            if b.rounds_left is not None:
                b.rounds_left -= 1
                if b.rounds_left <= 0:
                    self.apply_event(u, "free", reason="task done")
        for n in visits:
            t = self._target_nodes.get(n)
            if t is None or n in self.targets_done:
                continue
            self.targets_done.add(n)
            finder = next((u for u in self.uav_ids if reached.get(u) == n), None)
            events.append(TargetDiscovery(n, finder, t.task_s))
            if finder is not None and self.states[finder] is UavState.ACTIVE:
                self.apply_event(finder, "busy", rounds=t.task_rounds, reason="target task")
        self.round += 1
        return RoundOutcome(plan.round, visits, tuple(events), self.counts.covered(self.config.min_visits))

    def covered(self) -> bool:
        return self.counts.covered(self.config.min_visits)

    def cover_trial(self, policy: Policy, within: int | None = None) -> int | None:
        """The rounds `policy` takes to cover from nothing on this planner's map, UAVs and
        settings, every round flown as planned (as the simulator flies a visits run; a task timed
        on a flight's clock lasts one round here); None when not covered within `within` rounds
        (None: TRIAL_MAX_ROUNDS). It reads only what a planner never changes (the map, the UAVs,
        the config), so a worker thread may run it while this planner plans."""
        targets = tuple(t if t.task_rounds is not None else replace(t, task_rounds=1) for t in self.config.targets)
        trial = RoundPlanner(self.graph, self.uav_ids, replace(self.config, policy="lookahead", targets=targets))
        trial.policy = policy
        cap = TRIAL_MAX_ROUNDS if within is None else within
        while not trial.covered():
            if trial.round >= cap:
                return None
            plan = trial.plan()
            trial.commit(plan, dict(plan.assignment))
        return trial.round

    # --- checkpointing ------------------------------------------------------------------------
    def snapshot(self) -> dict[str, Any]:
        return {
            "round": self.round,
            "states": {u: s.value for u, s in self.states.items()},
            "master": self.master,
            "last_master_node": self.last_master_node,
            "last_nodes": dict(self.last_nodes),
            "busy": [[u, b.node, b.rounds_left] for u, b in self.busy.items()],
            "targets_done": sorted(self.targets_done),
            "operator_target": self.operator_target,
            "counts": self.counts.snapshot(),
            "idleness": self.idleness.snapshot(),
            "leaves_rejoins": [self.leaves, self.rejoins],
            "short_run": self.short_run,
            "rng": self.rng.bit_generator.state,
            "pending": [e.record() for e in self._pending],  # the checkpoint keeps the log's form
        }

    def restore(self, snap: dict[str, Any]) -> None:
        if set(snap["states"]) != set(self.uav_ids):
            raise ValueError("checkpoint UAVs do not match the mission's UAVs")
        if len(snap["counts"]["total"]) != self.graph.n_nodes:
            raise ValueError("checkpoint map does not match the mission's map (node count differs)")
        self.round = int(snap["round"])
        self.states = {u: UavState(s) for u, s in snap["states"].items()}
        self.master = snap["master"]
        self.last_master_node = int(snap["last_master_node"])
        self.last_nodes = {u: int(n) for u, n in snap["last_nodes"].items()}
        self.busy = {u: _Busy(int(n), None if r is None else int(r)) for u, n, r in snap["busy"]}
        self.targets_done = set(int(n) for n in snap["targets_done"])
        self.operator_target = snap["operator_target"]
        self.counts.restore(snap["counts"])
        if snap.get("idleness") is not None:  # checkpoints from before patrol mode have none
            self.idleness.restore(snap["idleness"])
        self.leaves, self.rejoins = (int(v) for v in snap.get("leaves_rejoins") or (0, 0))
        self.short_run = int(snap.get("short_run") or 0)  # checkpoints from before short steps have none
        self.rng.bit_generator.state = snap["rng"]
        self._pending = [PlanEvent.from_record(d) for d in snap["pending"]]
