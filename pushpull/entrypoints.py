"""The installed entry points of pushpull's groups, read as importlib.metadata reads them.

`importlib.metadata.entry_points()` imports the email package and builds a distribution object
for every installed distribution: more time than the rest of `pushpull mission validate` spends
starting. Plugins are looked up on every mission command, so this module reads the same files
the same way without it: each `sys.path` folder in order, its `*.dist-info` and `*.egg-info`
folders, the first distribution of each (normalized) name, its `entry_points.txt`; and the
name and version from its METADATA (PKG-INFO) only for the distributions that offer something
to pushpull. Where the environment could hold distributions this reading would not see (a
zip file or an egg on `sys.path`, a finder of distributions of its own on `sys.meta_path`), it
asks importlib.metadata itself.
"""

from __future__ import annotations

import importlib
import importlib.machinery
import os
import re
import sys
from collections.abc import Iterable
from dataclasses import dataclass
from functools import reduce
from typing import Any

#: `module`, `module:attr` or `module:attr.sub`, with optional extras (importlib.metadata's).
_VALUE = re.compile(r"(?P<module>[\w.]+)\s*(:\s*(?P<attr>[\w.]+)\s*)?((?P<extras>\[.*\])\s*)?$")
_INFO = (".dist-info", ".egg-info")


@dataclass(frozen=True)
class EntryPoint:
    """One entry point and the distribution (name, version) that declares it."""

    name: str
    value: str
    group: str
    provider: str
    version: str

    def load(self) -> Any:
        """Import the object the entry point names, as importlib.metadata's `load` does."""
        match = _VALUE.match(self.value)
        if match is None:
            raise ValueError(f"'{self.value}' is not 'module' or 'module:attribute'")
        module = importlib.import_module(match.group("module"))
        attrs = filter(None, (match.group("attr") or "").split("."))
        return reduce(getattr, attrs, module)


def _normalize(name: str) -> str:
    """A distribution name as importlib.metadata keys them (PEP 503, '-' as '_')."""
    return re.sub(r"[-_.]+", "-", name).lower().replace("-", "_")


def _plain() -> bool:
    """Whether every distribution lies in a `*-info` folder of a `sys.path` folder."""
    for finder in sys.meta_path:
        # The importlib_metadata backport's finder searches sys.path as the standard one does.
        same = finder is importlib.machinery.PathFinder or (
            type(finder).__module__ == "importlib_metadata"
            and type(finder).__name__ == "MetadataPathFinder"
        )
        if not same and hasattr(finder, "find_distributions"):
            return False
    for root in sys.path:
        path = root or "."
        if os.path.isfile(path) or path.rstrip("/\\").lower().endswith(".egg"):
            return False
    return True


def _read(path: str) -> str | None:
    try:
        with open(path, encoding="utf-8") as f:
            return f.read()
    except (FileNotFoundError, IsADirectoryError, NotADirectoryError):
        return None


def _sections(text: str) -> Iterable[tuple[str, str, str]]:
    """(group, name, value) of each `name = value` line of an entry_points.txt."""
    group = None
    for line in map(str.strip, text.splitlines()):
        if not line or line.startswith("#"):
            continue
        if line.startswith("[") and line.endswith("]"):
            group = line.strip("[]")
        elif group is not None and "=" in line:
            name, value = (part.strip() for part in line.split("=", 1))
            yield group, name, value


def _headers(info: str, fallback: str) -> tuple[str, str]:
    """Name and Version from the METADATA (or PKG-INFO) header of a distribution folder."""
    text = _read(os.path.join(info, "METADATA")) or _read(os.path.join(info, "PKG-INFO")) or ""
    found: dict[str, str] = {}
    for line in text.splitlines():
        if not line.strip():
            break
        key, sep, value = line.partition(":")
        if sep and key.strip().lower() in ("name", "version"):
            found.setdefault(key.strip().lower(), value.strip())
    return found.get("name") or fallback, found.get("version", "")


def _infos() -> Iterable[str]:
    """Each distribution's info folder, the first of each normalized name, in sys.path order."""
    seen: set[str] = set()
    for root in sys.path:
        try:
            children = os.listdir(root or ".")
        except OSError:
            continue
        by_name: dict[str, list[str]] = {}
        for child in children:
            low = child.lower()
            if low.endswith(_INFO):
                name = _normalize(low.rpartition(".")[0].partition("-")[0])
                by_name.setdefault(name, []).append(os.path.join(root, child))
        for paths in by_name.values():
            for path in paths:
                stem = os.path.splitext(os.path.basename(path))[0]
                key = _normalize(stem.partition("-")[0])
                if key not in seen:
                    seen.add(key)
                    yield path


def entry_points(groups: Iterable[str]) -> list[EntryPoint]:
    """The installed entry points of `groups`, as `importlib.metadata.entry_points()` has them."""
    groups = set(groups)
    if not _plain():
        return from_metadata(groups)
    out = []
    for info in _infos():
        text = _read(os.path.join(info, "entry_points.txt"))
        if not text or not any(f"[{g}]" in text for g in groups):
            continue
        stem = os.path.splitext(os.path.basename(info))[0].partition("-")[0]
        provider, version = _headers(info, stem)
        out += [
            EntryPoint(name, value, group, provider, version)
            for group, name, value in _sections(text)
            if group in groups
        ]
    return out


def from_metadata(groups: Iterable[str], eps: Any = None) -> list[EntryPoint]:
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
            out.append(EntryPoint(ep.name, ep.value, group, *names[id(dist)]))
    return out


def distribution_name(dist: Any) -> tuple[str, str]:
    """The name and version of an importlib.metadata distribution, from one reading."""
    if dist is None:
        return "(unknown distribution)", ""
    meta = dist.metadata
    return meta.get("Name") or "(unknown distribution)", meta.get("Version") or ""
