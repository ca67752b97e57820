"""The seed lists of a sweep, as the command line and the benchmarks write them."""

from __future__ import annotations

from ..errors import UsageError

__all__ = ["parse_seeds"]


def parse_seeds(text: str) -> list[int]:
    """'3' -> [3]; '0-9' -> [0..9]; '0,2,5' -> [0, 2, 5]."""
    seeds: list[int] = []
    try:
        for part in text.split(","):
            part = part.strip()
            if "-" in part[1:]:
                lo, hi = part.split("-", 1) if not part.startswith("-") else part[1:].split("-", 1)
                lo_i, hi_i = int(lo), int(hi)
                if hi_i < lo_i:
                    raise ValueError
                seeds.extend(range(lo_i, hi_i + 1))
            else:
                seeds.append(int(part))
    except ValueError:
        raise UsageError(f"--seeds: {text!r} is not a seed list (e.g. 3, 0-9, 0,2,5)") from None
    if any(s < 0 for s in seeds):
        raise UsageError(f"--seeds: {text!r} has a negative seed (seeds are >= 0)")
    if len(set(seeds)) != len(seeds):
        # two runs of one seed would write the same log file and count twice in the medians
        raise UsageError(f"--seeds: {text!r} names a seed twice (each seed once)")
    return seeds
