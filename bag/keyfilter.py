"""Choosing keys by Zenoh key expression: include some, exclude others."""

from __future__ import annotations

from collections.abc import Sequence

import zenoh

from lagr.hosting.host import HostError


class KeyFilter:
    """Include/exclude by key expression (a key passes when it intersects an include and no exclude)."""

    def __init__(self, include: Sequence[str] = (), exclude: Sequence[str] = ()) -> None:
        try:
            self.include = [zenoh.KeyExpr(e) for e in include]
            self.exclude = [zenoh.KeyExpr(e) for e in exclude]
        except Exception as exc:
            raise HostError(f"not a valid key expression: {exc}") from None
        self._cache: dict[str, bool] = {}

    def __call__(self, key: str) -> bool:
        if key not in self._cache:
            k = zenoh.KeyExpr(key)
            self._cache[key] = ((not self.include or any(e.intersects(k) for e in self.include))
                                and not any(e.intersects(k) for e in self.exclude))
        return self._cache[key]
