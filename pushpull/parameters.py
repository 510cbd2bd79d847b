"""How behaviours and triggers declare their parameters: frozen dataclasses of `param` fields.

A behaviour's `Params` is a plain dataclass (standard library only), so the run-time code
needs numpy and nothing else and can travel where pydantic is not installed (the Robotarium).
Validation happens once, when a file is loaded: `pushpull.spec.parammodels` turns each declaration
into a pydantic model (types, the constraints given to `param`, `extra="forbid"`), and a
declaration's `__post_init__` checks what spans several fields::

    @dataclass(frozen=True, kw_only=True)
    class RepelParams:
        sphere: float = param(gt=0, description="radius of the repulsion sphere (m)")
        roles: list[str] | None = param(None, description="roles that repel (all when omitted)")

        def __post_init__(self) -> None:  # optional: raise ValueError with the fix
            ...
"""

from __future__ import annotations

import copy
import dataclasses
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:  # annotations only: this module needs the standard library alone
    from _typeshed import DataclassInstance
    from typing_extensions import TypeIs

#: The constraints `param` accepts, as pydantic's `Field` names them.
CONSTRAINTS = frozenset({"gt", "ge", "lt", "le", "min_length", "max_length", "allow_inf_nan"})


def param(default: Any = dataclasses.MISSING, *, description: str = "", **constraints: Any) -> Any:
    """A parameter: its default (none: required), what it means, and its constraints
    (`gt`, `ge`, `lt`, `le`, `min_length`, `max_length`, `allow_inf_nan`)."""
    unknown = sorted(set(constraints) - CONSTRAINTS)
    if unknown:
        raise TypeError(
            f"param() takes the constraints {', '.join(sorted(CONSTRAINTS))}, not {unknown}"
        )
    metadata = {"description": description, **constraints}
    if isinstance(default, (list, dict, set)):  # a mutable default: a fresh copy each time
        return dataclasses.field(default_factory=lambda: copy.deepcopy(default), metadata=metadata)
    return dataclasses.field(default=default, metadata=metadata)


@dataclasses.dataclass(frozen=True, kw_only=True)
class NoParams:
    """For behaviours and triggers that take no parameters."""


def as_dict(params: Any) -> dict[str, Any]:
    """A declaration's values by field name (plain data: numbers, strings, lists)."""
    if dataclasses.is_dataclass(params) and not isinstance(params, type):
        return {f.name: copy.deepcopy(getattr(params, f.name)) for f in dataclasses.fields(params)}
    return params.model_dump()  # a pydantic model: the older form of declaration


def given(params: Any) -> dict[str, Any]:
    """The values that differ from their defaults (what a diagram or a summary shows)."""
    if dataclasses.is_dataclass(params) and not isinstance(params, type):
        return _given_fields(params)
    return params.model_dump(exclude_defaults=True)  # a pydantic model: the older form


def _given_fields(params: DataclassInstance) -> dict[str, Any]:
    """`given` for a dataclass declaration."""
    out = {}
    for f in dataclasses.fields(params):
        value = getattr(params, f.name)
        if f.default is not dataclasses.MISSING:
            default = f.default
        elif f.default_factory is not dataclasses.MISSING:
            default = f.default_factory()
        else:
            out[f.name] = value
            continue
        if value != default:
            out[f.name] = value
    return out


def is_declaration(cls: Any) -> TypeIs[type[DataclassInstance]]:
    """Whether `cls` declares parameters the way this module describes (a dataclass)."""
    return isinstance(cls, type) and dataclasses.is_dataclass(cls)
