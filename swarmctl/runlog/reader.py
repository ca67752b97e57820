"""A run log (simulator or flight) read once into what the report, GeoJSON and MCAP exports
need: the map, the rounds, and what follows from them (counts after each round, coverage, each
UAV's role per round). Only the log is read: a report needs no mission file.

Older logs lack `area`, `targets` and (simulator) `origin`: the area is then the nodes' extent,
there are no targets to draw and no WGS84 output.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..core.geo import LocalFrame
from ..core.graph import bfs_hops
from ..core.vocab import ROLES
from ..errors import ExitCode, SwarmctlError
from .writer import read_log

__all__ = ["Run", "RunFileError", "load_run", "ROLES"]

# what a UAV does in a round, as the report colours it


class RunFileError(SwarmctlError, ValueError):
    """Not a run log we can read: one line naming the file and what is wrong."""

    exit_code = ExitCode.INPUT


@dataclass
class Run:
    path: Path
    header: dict[str, Any]
    rounds: list[dict[str, Any]] = field(default_factory=list)
    samples: list[dict[str, Any]] = field(default_factory=list)
    events: list[dict[str, Any]] = field(default_factory=list)  # flight `event` lines
    commands: list[dict[str, Any]] = field(default_factory=list)
    summary: dict[str, Any] | None = None
    other: dict[str, int] = field(default_factory=dict)  # counts of other line types (resume, ...)

    @property
    def mode(self) -> str:
        return str(self.header.get("mode", "simulate"))

    @property
    def name(self) -> str:
        return str(self.header.get("mission", self.path.stem))

    @property
    def uavs(self) -> list[str]:
        return [str(u) for u in self.header["uavs"]]

    @property
    def xy_m(self) -> NDArray[np.float64]:
        return np.asarray([[n[1], n[2]] for n in self.header["nodes"]], dtype=np.float64).reshape(-1, 2)

    @property
    def base(self) -> int:
        return int(self.header["base"])

    @property
    def boxes(self) -> list[list[float]]:
        return [list(map(float, b)) for b in self.header.get("obstacles", [])]

    @property
    def polygons(self) -> list[list[list[float]]]:
        return [[list(map(float, v)) for v in p["vertices"]] for p in self.header.get("obstacle_polygons", [])]

    @property
    def targets(self) -> list[int]:
        return [int(t) for t in self.header.get("targets", [])]

    @property
    def spacing_m(self) -> float:
        """The grid spacing: the least distance between two nodes."""
        xy = self.xy_m
        if len(xy) < 2:
            return 1.0
        from scipy.spatial import cKDTree

        d = np.asarray(cKDTree(xy).query(xy, k=2)[0], dtype=np.float64)
        return float(np.min(d[:, 1]))

    @property
    def area(self) -> list[list[float]]:
        if "area" in self.header:
            return [list(map(float, v)) for v in self.header["area"]]
        xy, half = self.xy_m, self.spacing_m / 2
        x0, y0 = xy.min(axis=0) - half
        x1, y1 = xy.max(axis=0) + half
        return [[float(x0), float(y0)], [float(x1), float(y0)], [float(x1), float(y1)], [float(x0), float(y1)]]

    @property
    def frame(self) -> LocalFrame | None:
        o = self.header.get("origin")
        return None if not isinstance(o, dict) else LocalFrame(float(o["lat_deg"]), float(o["lon_deg"]),
                                                               float(o.get("alt_amsl_m", 0.0)))

    @property
    def hops(self) -> NDArray[np.int64]:
        n = len(self.header["nodes"])
        edges = np.asarray([[e[0], e[1]] for e in self.header["edges"]], dtype=np.int64).reshape(-1, 2)
        order = np.lexsort((edges[:, 1], edges[:, 0]))
        indptr = np.zeros(n + 1, dtype=np.int64)
        np.cumsum(np.bincount(edges[:, 0], minlength=n), out=indptr[1:])
        return bfs_hops(indptr, edges[order, 1], self.base)

    @property
    def coverage_targets(self) -> NDArray[np.bool_]:
        """The nodes a chain of all the UAVs can reach (within K hops), the base excepted."""
        hops = self.hops
        mask = (hops >= 1) & (hops <= len(self.uavs))
        return np.asarray(mask, dtype=bool)

    def counts_after(self) -> NDArray[np.int64]:
        """(R, N) visits per node after each round."""
        n = len(self.header["nodes"])
        per = np.zeros((len(self.rounds), n), dtype=np.int64)
        for i, r in enumerate(self.rounds):
            per[i, [int(v) for v in r.get("visits", [])]] += 1
        start = np.zeros(n, dtype=np.int64)
        for k, v in (self.header.get("counts") or {}).items():  # a resumed flight's restored counts
            start[int(k)] = int(v)
        return np.cumsum(per, axis=0) + start

    def final_counts(self) -> NDArray[np.int64]:
        if self.summary is not None and "counts" in self.summary:
            c = np.zeros(len(self.header["nodes"]), dtype=np.int64)
            for k, v in self.summary["counts"].items():
                c[int(k)] = int(v)
            return c
        after = self.counts_after()
        return after[-1] if len(after) else np.zeros(len(self.header["nodes"]), dtype=np.int64)

    def coverage(self) -> NDArray[np.float64]:
        """(R,) fraction of coverage targets with min_visits after each round."""
        mask = self.coverage_targets
        if not mask.any() or not self.rounds:
            return np.zeros(len(self.rounds))
        goal = int(self.header.get("min_visits", 1))
        return np.asarray((self.counts_after()[:, mask] >= goal).mean(axis=1), dtype=np.float64)

    def roles(self) -> dict[str, list[str]]:
        """Each UAV's role in each round (ROLES)."""
        out: dict[str, list[str]] = {u: [] for u in self.uavs}
        for r in self.rounds:
            assignment = r.get("assignment", {})
            relays, spares = set(r.get("relays", [])), set(r.get("spares", []))
            available = set(r.get("available", []))
            for u in self.uavs:
                node = assignment.get(u)
                if u == r.get("master"):
                    role = "master"
                elif node is None:
                    role = "out"
                elif u not in available:
                    role = "busy"
                elif node in relays:
                    role = "relay"
                elif node in spares:
                    role = "spare"
                else:
                    role = "relay" if node in r.get("chain", []) else "spare"
                out.setdefault(u, []).append(role)
        return out

    def round_times_s(self) -> list[float] | None:
        """Mission seconds of each round (flight logs), else None."""
        if not self.rounds or "t_s" not in self.rounds[0]:
            return None
        return [float(r.get("t_s") or 0.0) for r in self.rounds]


def load_run(path: str | Path) -> Run:
    p = Path(path)
    try:
        records = list(read_log(p))
    except OSError as exc:
        raise RunFileError(f"{p}: cannot read: {exc.strerror} (a run log written with --log)") from None
    except (ValueError, UnicodeDecodeError) as exc:
        raise RunFileError(f"{exc} (a run log written with --log)") from None
    if not records or not isinstance(records[0], dict) or records[0].get("type") != "header":
        raise RunFileError(f"{p}: the first line is not a run log header (a log written with --log)")
    header = records[0]
    for key in ("nodes", "edges", "base", "uavs"):
        if key not in header:
            raise RunFileError(f"{p}: the header has no {key!r} (a log written by swarmctl simulate/run --log)")
    run = Run(p, header)
    for rec in records[1:]:
        kind = rec.get("type") if isinstance(rec, dict) else None
        if kind == "round":
            run.rounds.append(rec)
        elif kind == "sample":
            run.samples.append(rec)
        elif kind == "event":
            run.events.append(rec)
        elif kind == "command":
            run.commands.append(rec)
        elif kind == "summary":
            run.summary = rec
        else:
            run.other[str(kind)] = run.other.get(str(kind), 0) + 1
    return run
