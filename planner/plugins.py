"""Arm planners from other installed distributions: the `picksim.planners` entry-point group.

A distribution adds planners by declaring entry points in that group, `name = "module:factory"`,
where `factory(**options)` returns a Planner (`planner.arm.problem.Planner`). This module only
finds and imports them; the registry (`planner.registry`) decides what a name means when two
claim it and how a failure is reported.

Cheap and lazy: `discover` reads the distributions' metadata (their entry_points.txt, never a
plugin's module) once per process; `load` imports one plugin's module, on first use, and keeps
the outcome. Every process reads the metadata itself, so evaluation workers (fresh, spawned
processes) resolve plugin names as the parent does, as long as the plugin is installed or on
their sys.path. `clear_cache` forgets both (tests that put a distribution on sys.path).

Imports nothing of picksim: a plugin that fails must not take the built-in planners with it.
"""

from __future__ import annotations

import functools
import importlib.metadata
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

GROUP = "picksim.planners"
MAX_REASON_CHARS = 200


class PluginError(Exception):
    """A plugin that cannot be used; the message is one line saying why."""


@dataclass(frozen=True)
class Plugin:
    """One entry point of the group: its name, "module:attr" target and distribution."""

    name: str
    value: str
    dist: str
    version: str

    @property
    def origin(self) -> str:
        """Where it comes from, as `picksim planners` prints it: "<distribution> <version>"."""
        return f"{self.dist} {self.version}"


def one_line(exc: BaseException) -> str:
    """`Type: first line of the message`, cut to MAX_REASON_CHARS (a reason for one line)."""
    text = str(exc).strip().splitlines()
    line = f"{type(exc).__name__}: {text[0]}" if text else type(exc).__name__
    return line if len(line) <= MAX_REASON_CHARS else line[: MAX_REASON_CHARS - 3] + "..."


@functools.cache
def discover() -> tuple[Plugin, ...]:
    """Every entry point of the group, in sys.path order of their distributions (not loaded)."""
    out = []
    for ep in importlib.metadata.entry_points(group=GROUP):
        dist = ep.dist
        name = (dist.name or "?") if dist is not None else "?"
        version = (dist.version or "?") if dist is not None else "?"
        out.append(Plugin(ep.name, ep.value, name, version))
    return tuple(out)


@functools.cache
def _load(plugin: Plugin) -> tuple[Callable[..., Any] | None, str]:
    try:
        target = importlib.metadata.EntryPoint(plugin.name, plugin.value, GROUP).load()
    except Exception as exc:  # a third party's module: any failure is "broken", never a crash
        return None, f"cannot import {plugin.value}: {one_line(exc)}"
    if not callable(target):
        return None, f"{plugin.value} is a {type(target).__name__}, not a callable factory"
    return target, ""


def load(plugin: Plugin) -> Callable[..., Any]:
    """The plugin's factory, imported on first call; PluginError (one line) if it cannot be."""
    factory, reason = _load(plugin)
    if factory is None:
        raise PluginError(reason)
    return factory


def build(plugin: Plugin, options: dict[str, Any]) -> Any:
    """`factory(**options)`, checked to have a `plan` method; PluginError (one line) if the
    factory raises or returns something else (a wrong option included: the plugin says why)."""
    factory = load(plugin)
    call = f"{plugin.value}({', '.join(f'{k}={v!r}' for k, v in options.items())})"
    try:
        planner = factory(**options)
    except Exception as exc:
        raise PluginError(f"{call} failed: {one_line(exc)}") from None
    if not callable(getattr(planner, "plan", None)):
        what = type(planner).__name__
        raise PluginError(f"{call} returned {what}, not a Planner (no plan method)")
    return planner


def clear_cache() -> None:
    """Forget what `discover` and `load` found (the next call reads the metadata again)."""
    discover.cache_clear()
    _load.cache_clear()
