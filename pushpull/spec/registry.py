"""The one registry of behaviours and triggers, built-in and plugin alike.

Behaviours and triggers are found through the entry-point groups `pushpull.behaviors` and
`pushpull.triggers` of the installed distributions (pushpull declares its own built-ins there
too), and loaded only when `Registry.load_entry_points` is called; importing a module never
registers anything. Each entry records the distribution and version that supplied it.

A plugin that fails to import, or supplies something that is not a valid behaviour or trigger,
becomes a `PluginProblem` naming the entry point, its distribution and the cause; the other
entries load as usual. Whatever an import raises is caught (`SystemExit` too: a plugin's
`sys.exit()` is that plugin failing, not the command ending; only KeyboardInterrupt passes),
and what an import prints goes to stderr, so that a command's standard output (`--json`)
holds only what the command writes. A name supplied by two distributions is registered by
neither: using it is an error naming both.
"""

from __future__ import annotations

import contextlib
import os
import re
import sys
from collections.abc import Callable, Iterable, Iterator
from dataclasses import dataclass
from functools import cache
from typing import TYPE_CHECKING, Any

from pydantic import BaseModel

from pushpull import DISTRIBUTION
from pushpull.errors import PushpullError, did_you_mean
from pushpull.escaping import printable
from pushpull.parameters import is_declaration
from pushpull.runtime.failures import note_origin, raised
from pushpull.spec.entrypoints import EntryPoint, entry_points

if TYPE_CHECKING:
    import importlib.metadata as md

    from pushpull.behaviors.base import Behavior
    from pushpull.triggers import Trigger

GROUPS = {"behavior": "pushpull.behaviors", "trigger": "pushpull.triggers"}
KINDS = tuple(GROUPS)
COMBINATOR_NAMES = ("any_of", "all_of", "not")  # reserved in trigger expressions
_NAME = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*$")


@dataclass(frozen=True)
class Entry:
    """A registered behaviour or trigger class and who supplied it."""

    name: str
    kind: str  # "behavior" or "trigger"
    obj: Any
    provider: str  # the distribution's name
    version: str
    source: str = ""  # "module:attribute" the class was loaded from

    def describe_origin(self) -> str:
        """'DIST VERSION (module:attr)', for messages."""
        where = f" ({self.source})" if self.source else ""
        return f"{self.provider} {self.version}".strip() + where


@dataclass(frozen=True)
class PluginProblem:
    """An entry point that could not be registered, and why."""

    kind: str
    name: str  # the entry point's name
    source: str  # the entry point's value, "module:attribute"
    provider: str
    version: str
    cause: str

    def __str__(self) -> str:
        return printable(
            f"{self.kind} plugin '{self.name}' ({self.source}) from "
            f"{self.provider} {self.version}: {self.cause}"
        ).replace("  ", " ")


class InvalidPlugin(PushpullError, ValueError):
    """An object offered to the registry does not fulfil the behaviour or trigger contract."""

    exit_code = 2


class NameClash(PushpullError, ValueError):
    """Two providers offer the same behaviour or trigger name."""

    exit_code = 2


class UnknownName(PushpullError, KeyError):
    """No usable entry of that name; `message` says why and how to fix it."""

    exit_code = 2

    @property
    def message(self) -> str:
        return str(self.args[0])


def contract_problems(kind: str, obj: Any) -> list[str]:
    """What is wrong with `obj` as a `kind` ('behavior' or 'trigger') class; empty when fine."""
    from pushpull.behaviors.base import Behavior
    from pushpull.triggers import Combined, Trigger

    base = Behavior if kind == "behavior" else Trigger
    what = "pushpull.behaviors.Behavior" if kind == "behavior" else "pushpull.triggers.Trigger"
    if not isinstance(obj, type):
        return [f"it is {type(obj).__name__} {obj!r}, not a class (subclass {what})"]
    if (
        not issubclass(obj, base)
        or obj is base
        or (kind == "trigger" and issubclass(obj, Combined))
    ):
        return [f"class {obj.__qualname__} is not a subclass of {what}"]
    out = []
    name = getattr(obj, "name", None)
    if not isinstance(name, str) or not _NAME.match(name):
        out.append(
            f"class {obj.__qualname__} must set `name` to an identifier (letters, digits, _), "
            f"got {name!r}"
        )
    elif kind == "trigger" and name in COMBINATOR_NAMES:
        out.append(f"the name '{name}' is reserved for combining triggers")
    params = getattr(obj, "Params", None)
    if isinstance(params, type) and issubclass(params, BaseModel):  # the older declaration
        if params.model_config.get("extra") != "forbid":
            out.append(
                f"`Params` of {obj.__qualname__} must set model_config = "
                "ConfigDict(extra='forbid') so that a misspelt parameter is an error"
            )
    elif not is_declaration(params):
        out.append(
            f"`Params` of {obj.__qualname__} must be a dataclass of pushpull.parameters.param "
            "fields (see docs/plugins.md)"
        )
    if obj.__call__ is base.__call__:
        out.append(f"class {obj.__qualname__} must define __call__(self, percepts)")
    return out


class Registry:
    """Maps behaviour and trigger names to their classes and providers."""

    def __init__(self) -> None:
        self.behaviors: dict[str, Entry] = {}
        self.triggers: dict[str, Entry] = {}
        self.problems: list[PluginProblem] = []
        self.disabled: list[tuple[str, str, str]] = []  # (kind, name, distribution) not loaded
        self._unusable: dict[tuple[str, str], str] = {}  # (kind, name) -> why it is missing

    def _table(self, kind: str) -> dict[str, Entry]:
        if kind not in GROUPS:
            raise ValueError(f"kind must be one of {', '.join(KINDS)}, not {kind!r}")
        return self.behaviors if kind == "behavior" else self.triggers

    def entries(self) -> list[Entry]:
        """Every registered entry, behaviours first, each kind sorted by name."""
        return [e for kind in KINDS for _, e in sorted(self._table(kind).items())]

    def register(
        self, kind: str, obj: Any, provider: str = DISTRIBUTION, version: str = "", source: str = ""
    ) -> Entry:
        """Add one class; raise InvalidPlugin if it breaks the contract, NameClash if taken."""
        reasons = contract_problems(kind, obj)
        if reasons:
            raise InvalidPlugin("; ".join(reasons))
        table = self._table(kind)
        entry = Entry(obj.name, kind, obj, provider, version, source or _source(obj))
        if entry.name in table:
            raise NameClash(_clash_message(kind, entry.name, [table[entry.name], entry]))
        table[entry.name] = entry
        note_origin(obj, provider, version, entry.source)
        return entry

    def load_entry_points(
        self, eps: md.EntryPoints | None = None, disable: Iterable[str] | None = None
    ) -> int:
        """Load every entry point of the pushpull groups; return how many were registered.

        Failures are recorded in `problems`, never raised. A name offered more than once (by
        two distributions, or already registered) is registered by none. Built-ins that the
        installed pushpull metadata does not declare (a checkout run without installing it)
        are added from `pushpull.behaviors` and `pushpull.triggers` through the same checks.
        The distributions named in `disable` (default: the environment variable
        PUSHPULL_DISABLE_PLUGINS, names separated by commas) are not imported at all; pushpull
        itself cannot be disabled.
        """
        installed = entry_points(GROUPS.values(), eps)
        off = disabled_distributions(disable)
        added = 0
        for kind, group in GROUPS.items():
            offers: dict[str, list[Entry]] = {}
            declared_by_pushpull: set[str] = set()
            mine = [ep for ep in installed if ep.group == group]
            for ep in sorted(mine, key=lambda e: (e.name, e.provider)):
                provider = ep.provider
                if _normalized(provider) == _normalized(DISTRIBUTION):
                    declared_by_pushpull.add(ep.name)
                elif _normalized(provider) in off:
                    self.disabled.append((kind, ep.name, provider))
                    self._unusable.setdefault(
                        (kind, ep.name),
                        f"its distribution {provider} is disabled by {DISABLE_VARIABLE}",
                    )
                    continue
                entry = self._load_one(kind, ep)
                if entry is not None:
                    offers.setdefault(entry.name, []).append(entry)
            for obj in _builtins(kind):
                if obj.name not in declared_by_pushpull:
                    ep = EntryPoint(
                        obj.name, _source(obj), group, DISTRIBUTION, _own_version(), _at_hand(obj)
                    )
                    entry = self._load_one(kind, ep)
                    if entry is not None:
                        offers.setdefault(obj.name, []).append(entry)
            table = self._table(kind)
            for name, offered in sorted(offers.items()):
                found = [table.pop(name), *offered] if name in table else offered
                if len(found) == 1:
                    table[name] = found[0]
                    added += 1
                    continue
                message = _clash_message(kind, name, found)
                self._unusable[(kind, name)] = message
                for e in found:
                    self.problems.append(
                        PluginProblem(kind, name, e.source, e.provider, e.version, message)
                    )
        return added

    def _load_one(self, kind: str, ep: EntryPoint) -> Entry | None:
        """The checked entry for one entry point, or None (and a recorded problem).

        Importing it, and reading the class it gives, runs the plugin's code: anything that
        raises (SystemExit included; KeyboardInterrupt passes) is recorded as its problem, and
        what it prints goes to stderr.
        """

        def fail(cause: str) -> None:
            problem = PluginProblem(kind, ep.name, ep.value, ep.provider, ep.version, cause)
            self.problems.append(problem)
            self._unusable.setdefault((kind, ep.name), f"its plugin could not be loaded: {problem}")

        with _output_to_stderr():
            try:
                obj = ep.load()
            except KeyboardInterrupt:
                raise
            except BaseException as exc:  # a plugin's import may fail in any way
                fail(f"failed to import: {raised(exc)}")
                return None
            try:
                reasons = contract_problems(kind, obj)
                named = None if reasons else obj.name
                if named is not None and not isinstance(named, str):
                    reasons = [f"`name` must be a string, not {type(named).__name__}"]
            except KeyboardInterrupt:
                raise
            except BaseException as exc:  # reading the class ran its code (a metaclass's)
                fail(f"failed when its class was read: {raised(exc)}")
                return None
        if reasons:
            fail(f"is not a valid {kind}: " + "; ".join(reasons))
            return None
        if type(named) is not str or type(ep.name) is not str or named != ep.name:
            fail(
                f"the entry point is named '{ep.name}' but the class's name is '{named}'; "
                "missions use the class's name, so make the two the same"
            )
            return None
        note_origin(obj, ep.provider, ep.version, ep.value)
        return Entry(named, kind, obj, ep.provider, ep.version, ep.value)

    def get(self, kind: str, name: str, also_known: Iterable[str] = ()) -> Entry:
        """The entry for `name`, or UnknownName with a message that names the fix.

        `also_known` adds names that are valid in the caller's context to the suggestions.
        """
        table = self._table(kind)
        if name in table:
            return table[name]
        if (kind, name) in self._unusable:
            raise UnknownName(f"{kind} '{name}' is unavailable: {self._unusable[(kind, name)]}")
        raise UnknownName(
            f"unknown {kind} '{name}'{did_you_mean(name, [*table, *also_known])}; if a plugin "
            "package provides it, check that the package is installed in this environment "
            "(`pushpull behaviors list` shows what is)"
        )


@contextlib.contextmanager
def _output_to_stderr() -> Iterator[None]:
    """Within it, what is written to standard output goes to standard error: by Python code
    (sys.stdout) and by anything writing to file descriptor 1 (a C extension, a subprocess)."""
    _flush(sys.stdout)
    saved = None
    try:
        saved = os.dup(1)
        os.dup2(2, 1)
    except OSError:  # no such descriptors (an embedded interpreter): sys.stdout alone
        if saved is not None:
            os.close(saved)
            saved = None
    try:
        with contextlib.redirect_stdout(sys.stderr):
            yield
    finally:
        _flush(sys.stderr)
        if saved is not None:
            os.dup2(saved, 1)
            os.close(saved)


def _flush(stream: Any) -> None:
    with contextlib.suppress(Exception):  # closed, None, or a stand-in without flush
        stream.flush()


def _at_hand(obj: object) -> Callable[[], object]:
    """An entry point's `load` for an object already imported."""
    return lambda: obj


def _source(obj: Any) -> str:
    return f"{obj.__module__}:{obj.__qualname__}"


def _own_version() -> str:
    import importlib.metadata as md

    try:
        return md.version(DISTRIBUTION)
    except md.PackageNotFoundError:
        return "(not installed)"


def _builtins(kind: str) -> list[type[Behavior[Any]]] | list[type[Trigger[Any]]]:
    if kind == "behavior":
        from pushpull.behaviors import BUILTIN_BEHAVIORS

        return list(BUILTIN_BEHAVIORS)
    from pushpull.triggers import BUILTIN_TRIGGERS

    return list(BUILTIN_TRIGGERS)


def _clash_message(kind: str, name: str, found: list[Entry]) -> str:
    who = " and ".join(e.describe_origin() for e in found)
    return (
        f"{kind} '{name}' is provided by more than one distribution: {who}; uninstall all but "
        f"one of them, or name the others in {DISABLE_VARIABLE} (or rename it in one)"
    )


DISABLE_VARIABLE = "PUSHPULL_DISABLE_PLUGINS"


def _normalized(distribution: str) -> str:
    """A distribution name as packaging compares them (PEP 503: case, '-', '_', '.' alike)."""
    return re.sub(r"[-_.]+", "-", distribution).lower()


def disabled_distributions(names: Iterable[str] | None = None) -> set[str]:
    """The normalized names of the distributions not to load: `names`, or the environment's."""
    if names is None:
        names = os.environ.get(DISABLE_VARIABLE, "").split(",")
    return {_normalized(n.strip()) for n in names if n.strip()}


@cache
def default_registry() -> Registry:
    """The registry of every installed behaviour and trigger (loaded once, on first use)."""
    reg = Registry()
    reg.load_entry_points()
    return reg
