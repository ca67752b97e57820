"""The product's words, typed once: every value a run log, an event, a summary or a mission file
may carry for these fields. The writers (the flight, the simulator, the records) and the readers
(the report, the doors, the CLI's exit codes) use these types, so mypy holds a new word to all of
them at once."""

from __future__ import annotations

from typing import Literal, get_args

__all__ = ["EndReason", "END_REASONS", "RequestKind", "REQUEST_KINDS", "Role", "ROLES", "TransitionRule",
           "TRANSITION_RULES", "Links", "Slack", "Solver", "Policy", "POLICY_NAMES", "LinkModel"]

# why a run ended (RunSummary.reason, SimResult.reason, the log's `summary` record)
EndReason = Literal["covered", "round_limit", "time_limit", "unreachable", "no_uav", "aborted"]
# what the round loop is asked to do to a UAV (decide.requests)
RequestKind = Literal["missing", "leave", "rejoin", "busy", "free", "release", "add"]
# a UAV's part in a round as the log's rounds record it (runlog.reader.Run.roles)
Role = Literal["master", "relay", "spare", "busy", "out"]
# how a transition was planned (core.transition), how its links were judged, what slack it kept
TransitionRule = Literal["direct", "staged", "sequential", "retracted", "routed", "walked", "folded", "uncertified"]
Links = Literal["3d", "horizontal", "none"]
Slack = Literal["full", "motion", "schedule"]
# the mission's planner settings (mission.model)
Solver = Literal["dual-ascent", "exact"]
Policy = Literal["lookahead", "chapter", "reach", "reach-ahead", "reach-cheap"]
LinkModel = Literal["horizontal", "3d"]

END_REASONS: tuple[EndReason, ...] = get_args(EndReason)
REQUEST_KINDS: frozenset[RequestKind] = frozenset(get_args(RequestKind))
ROLES: tuple[Role, ...] = get_args(Role)
TRANSITION_RULES: tuple[TransitionRule, ...] = get_args(TransitionRule)
POLICY_NAMES: tuple[Policy, ...] = get_args(Policy)
