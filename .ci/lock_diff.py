"""Prints each installed package (`pip freeze` on stdin) whose version is not the one pinned in
requirements/: what an upgrade to the newest releases would change."""

import re
import sys

PIN = re.compile(r"^([A-Za-z0-9_.-]+)==([^\s;]+)")


def norm(name: str) -> str:
    return re.sub(r"[-_.]+", "-", name).lower()


locked: dict[str, set[str]] = {}
for path in ("requirements/test.txt", "requirements/mavproxy.txt"):
    with open(path) as f:
        for line in f:
            if m := PIN.match(line):
                locked.setdefault(norm(m[1]), set()).add(m[2])
for line in sys.stdin:
    m = PIN.match(line)
    if m and norm(m[1]) in locked and m[2] not in locked[norm(m[1])]:
        print(f"differs from the lock: {m[1]} {' / '.join(sorted(locked[norm(m[1])]))} -> {m[2]}")
    elif m and norm(m[1]) not in locked:
        print(f"not in the lock: {m[1]} {m[2]}")
