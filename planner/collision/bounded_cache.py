"""A dict with a size bound: the planners' memo of values that are pure functions of their key
(checkers of one world, a robot's packed parts, the start of a base plan)."""

from __future__ import annotations

from collections.abc import Callable, Hashable
from typing import Generic, TypeVar

V = TypeVar("V")
_MISSING = object()


class BoundedCache(Generic[V]):
    """At most `size` entries; past it the oldest goes (first in, or, with `lru`, the one
    least recently asked for)."""

    def __init__(self, size: int, lru: bool = False) -> None:
        self.size, self.lru = int(size), lru
        self._items: dict[Hashable, V] = {}

    def get(self, key: Hashable, build: Callable[[], V]) -> V:
        """The value cached under `key`, else `build()`, cached."""
        hit = self._items.pop(key, _MISSING) if self.lru else self._items.get(key, _MISSING)
        if hit is _MISSING:
            hit = build()
        elif not self.lru:
            return hit
        self._items[key] = hit
        while len(self._items) > self.size:
            self._items.pop(next(iter(self._items)))
        return hit

    def clear(self) -> None:
        self._items.clear()

    def __len__(self) -> int:
        return len(self._items)
