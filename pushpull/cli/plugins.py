"""`pushpull behaviors list|show`: what the registry holds, who provides it, and its parameters."""

from __future__ import annotations

import argparse
import json
import sys
import typing
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from pushpull.errors import UsageError, did_you_mean
from pushpull.spec.parammodels import params_model

# The parser (add_commands) is built for every command, `--help` included: pydantic and the
# registry are imported by the commands that use them.
if TYPE_CHECKING:
    from pydantic import BaseModel

    from pushpull.spec.registry import Entry, Registry


@dataclass(frozen=True)
class ParamInfo:
    """One parameter of a behaviour or trigger, as shown to users."""

    name: str
    type: str
    default: str  # "required" when there is none
    constraints: str
    description: str


def _type_name(tp: Any) -> str:
    if isinstance(tp, type) and not typing.get_args(tp):
        return tp.__name__
    return str(tp).replace("typing.", "").replace("NoneType", "None")


_OPS = {
    "gt": ">",
    "ge": ">=",
    "lt": "<",
    "le": "<=",
    "min_length": "min length",
    "max_length": "max length",
}


def describe_params(model: type[BaseModel]) -> list[ParamInfo]:
    """The parameters of a Params model: name, type, default, constraints, description."""
    from pydantic_core import PydanticUndefined

    out = []
    for name, f in model.model_fields.items():
        if f.default is not PydanticUndefined:
            default = repr(f.default)
        elif f.default_factory is not None:
            default = repr(f.get_default(call_default_factory=True))
        else:
            default = "required"
        limits = []
        for m in f.metadata:
            for attr, op in _OPS.items():
                value = getattr(m, attr, None)
                if value is not None:
                    limits.append(f"{op} {value}")
        out.append(
            ParamInfo(
                f.alias or name,
                _type_name(f.annotation),
                default,
                ", ".join(limits),
                f.description or "",
            )
        )
    return out


def _summary(entry: Entry) -> str:
    doc = (entry.obj.__doc__ or "").strip()
    return doc.splitlines()[0] if doc else ""


def _problem_lines(registry: Registry) -> list[str]:
    return [f"pushpull: error: {p}" for p in registry.problems]


def cmd_list(args: argparse.Namespace) -> int:
    """Print every behaviour and trigger with its provider; plugin problems go to stderr."""
    from pushpull.spec.registry import DISABLE_VARIABLE, default_registry

    registry = default_registry()
    entries = registry.entries()
    if args.json:
        print(
            json.dumps(
                {
                    "entries": [
                        {
                            "name": e.name,
                            "kind": e.kind,
                            "provider": e.provider,
                            "version": e.version,
                            "source": e.source,
                            "summary": _summary(e),
                        }
                        for e in entries
                    ],
                    "problems": [
                        {
                            "kind": p.kind,
                            "name": p.name,
                            "source": p.source,
                            "provider": p.provider,
                            "version": p.version,
                            "message": str(p),
                        }
                        for p in registry.problems
                    ],
                    "disabled": [
                        {"kind": k, "name": n, "provider": d} for k, n, d in registry.disabled
                    ],
                },
                indent=2,
            )
        )
    else:
        rows = [("NAME", "KIND", "PROVIDER", "VERSION")]
        rows += [(e.name, e.kind, e.provider, e.version) for e in entries]
        widths = [max(len(r[i]) for r in rows) for i in range(3)]
        for r in rows:
            print("  ".join(c.ljust(w) for c, w in zip(r, widths, strict=False)) + "  " + r[3])
    for line in _problem_lines(registry):
        print(line, file=sys.stderr)
    for kind, name, dist in registry.disabled:
        print(
            f"pushpull: note: {kind} '{name}' from {dist} is not loaded ({DISABLE_VARIABLE})",
            file=sys.stderr,
        )
    return 1 if registry.problems else 0


def cmd_show(args: argparse.Namespace) -> int:
    """Print one behaviour's or trigger's provider, documentation, formula and parameters."""
    from pushpull.spec.registry import default_registry

    registry = default_registry()
    kinds = [args.kind] if args.kind else ["behavior", "trigger"]
    found = [t[args.name] for t in (registry.behaviors, registry.triggers) if args.name in t]
    found = [e for e in found if e.kind in kinds]
    if not found:
        raise UsageError(_missing(registry, args.name, kinds))
    for i, e in enumerate(found):
        if i:
            print()
        print(_show_text(e))
    return 0


def _missing(registry: Registry, name: str, kinds: list[str]) -> str:
    """Why `name` is not there: a failed plugin or a clash if so, else 'did you mean'."""
    for kind in kinds:
        try:
            registry.get(kind, name)
        except KeyError as exc:
            if not str(exc.args[0]).startswith("unknown"):
                return str(exc.args[0])
    names = [e.name for e in registry.entries() if e.kind in kinds]
    what = "behaviour or trigger" if len(kinds) > 1 else kinds[0]
    return (
        f"no {what} named '{name}'{did_you_mean(name, names)}; if a plugin package provides "
        "it, check that the package is installed in this environment"
    )


def _show_text(e: Entry) -> str:
    doc = (e.obj.__doc__ or "(no documentation)").strip()
    lines = [
        f"{e.name} ({e.kind}) from {e.provider} {e.version}".rstrip(),
        f"  class: {e.source}",
        "",
        *[ln.strip() and "  " + ln.strip() for ln in doc.splitlines()],
    ]
    formula = getattr(e.obj, "formula", "")
    if formula:
        lines += ["", f"  formula: {formula}"]
    params = describe_params(params_model(e.obj.Params))
    lines += ["", "  parameters:" if params else "  parameters: none"]
    if params:
        rows = [("name", "type", "default", "constraints")]
        rows += [(p.name, p.type, p.default, p.constraints) for p in params]
        widths = [max(len(r[i]) for r in rows) for i in range(4)]
        for r, p in zip(rows, [None, *params], strict=True):
            text = "  ".join(c.ljust(w) for c, w in zip(r, widths, strict=True))
            lines.append("    " + text + ("  " + p.description if p else "  description"))
    return "\n".join(ln.rstrip() for ln in lines)


def add_commands(beh: argparse.ArgumentParser) -> None:
    """Add `list` and `show` to the `pushpull behaviors` command's parser."""
    bsub = beh.add_subparsers(dest="action", required=True)
    lst = bsub.add_parser("list", help="every behaviour and trigger, with provider and version")
    lst.add_argument("--json", action="store_true", help="print one JSON object")
    lst.set_defaults(func=cmd_list)
    show = bsub.add_parser("show", help="one behaviour's or trigger's parameters, docs and formula")
    show.add_argument("name", help="the name used in missions and assemblages")
    show.add_argument("--kind", choices=["behavior", "trigger"], help="look only at this kind")
    show.set_defaults(func=cmd_show)


def warn_problems() -> None:
    """Print a warning on stderr for each plugin that could not be registered."""
    from pushpull.spec.registry import default_registry

    for p in default_registry().problems:
        print(f"pushpull: warning: {p}", file=sys.stderr)
