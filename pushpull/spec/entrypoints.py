"""The installed entry points of pushpull's groups, each with its distribution's name and
version, read through importlib.metadata."""

from __future__ import annotations

from collections.abc import Callable, Iterable
from dataclasses import dataclass
from typing import Any


@dataclass(frozen=True)
class EntryPoint:
    """One entry point, the distribution (name, version) that declares it, and how to load it."""

    name: str
    value: str
    group: str
    provider: str
    version: str
    load: Callable[[], Any]


def entry_points(groups: Iterable[str], eps: Any = None) -> list[EntryPoint]:
    """The entry points of `groups` among `eps` (default: importlib.metadata's), each with its
    distribution's name and version (each distribution's metadata read once)."""
    import importlib.metadata as md

    eps = md.entry_points() if eps is None else eps
    names: dict[int, tuple[str, str]] = {}  # id(distribution) -> (name, version)
    out = []
    for group in sorted(set(groups)):
        for ep in eps.select(group=group):
            dist = getattr(ep, "dist", None)
            if id(dist) not in names:
                names[id(dist)] = distribution_name(dist)
            out.append(EntryPoint(ep.name, ep.value, group, *names[id(dist)], ep.load))
    return out


def distribution_name(dist: Any) -> tuple[str, str]:
    """The name and version of an importlib.metadata distribution, from one reading."""
    if dist is None:
        return "(unknown distribution)", ""
    meta = dist.metadata
    return meta.get("Name") or "(unknown distribution)", meta.get("Version") or ""
