"""The console's token and its rate limit: no web stack here, so both are tested without sockets.

Every request carries the run's token, as `Authorization: Bearer TOKEN` (scripts, the page's
own calls) or as `?token=TOKEN` (the first load of the page and the browser's WebSocket, which
cannot set headers). No cookie is ever set: a cross-site page has no ambient authority to ride
on, and it cannot read the token or send the header without a CORS preflight the console never
answers.
"""

from __future__ import annotations

import hmac
import secrets
import time
from collections.abc import Callable
from pathlib import Path

__all__ = ["new_token", "read_token_file", "TokenCheck", "RateLimit", "MIN_TOKEN_CHARS", "MAX_TOKEN_CHARS"]

MIN_TOKEN_CHARS = 16  # a token file with less is refused: guessable over a field network
MAX_TOKEN_CHARS = 256
TOKEN_BYTES = 24  # 32 URL-safe characters, 192 bits


def new_token() -> str:
    return secrets.token_urlsafe(TOKEN_BYTES)


def read_token_file(path: Path) -> str:
    """The token in `path` (its first line, stripped); ValueError with one line when it is unusable."""
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise ValueError(f"--console-token-file {path}: cannot read it: {exc}") from None
    token = text.strip().splitlines()[0].strip() if text.strip() else ""
    if not MIN_TOKEN_CHARS <= len(token) <= MAX_TOKEN_CHARS:
        raise ValueError(f"--console-token-file {path}: the token must be {MIN_TOKEN_CHARS}-{MAX_TOKEN_CHARS} "
                         f"characters (got {len(token)}); e.g. python3 -c 'import secrets; "
                         "print(secrets.token_urlsafe(24))' > FILE")
    if not token.isprintable() or " " in token:
        raise ValueError(f"--console-token-file {path}: the token must be printable characters without spaces")
    return token


class TokenCheck:
    """Compares a presented token with the run's in constant time and counts the refusals."""

    def __init__(self, token: str) -> None:
        self._token = token.encode("utf-8")
        self.refused = 0

    def accepts(self, authorization: str | None, query_token: str | None) -> bool:
        presented = None
        if authorization is not None:
            scheme, _, value = authorization.partition(" ")
            if scheme.lower() == "bearer":
                presented = value.strip()
        elif query_token is not None:
            presented = query_token
        ok = presented is not None and hmac.compare_digest(presented.encode("utf-8", "replace"), self._token)
        if not ok:
            self.refused += 1
        return ok


class RateLimit:
    """A token bucket: `burst` requests at once, `per_s` a second after that. One bucket for the
    whole console (it has one operator, or a few scripts): a flood is refused with 429 long
    before it can cost the round loop anything."""

    def __init__(self, per_s: float, burst: int, clock: Callable[[], float] = time.monotonic) -> None:
        self.per_s, self.burst = per_s, burst
        self._clock = clock
        self._tokens = float(burst)
        self._at = clock()
        self.limited = 0

    def allow(self) -> bool:
        now = self._clock()
        self._tokens = min(float(self.burst), self._tokens + (now - self._at) * self.per_s)
        self._at = now
        if self._tokens >= 1.0:
            self._tokens -= 1.0
            return True
        self.limited += 1
        return False
