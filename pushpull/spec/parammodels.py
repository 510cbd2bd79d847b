"""The pydantic models that validate behaviours' and triggers' parameters at load time.

Parameters are declared as plain dataclasses (`pushpull.parameters`); this module derives, once
per declaration, the pydantic model that checks a file's values (types, each `param`'s
constraints, unknown names refused) and publishes the JSON Schema. `validate_params` returns
the declaration's own instance, which is all the run-time code sees.
"""

from __future__ import annotations

import dataclasses
import typing
from functools import cache
from typing import Any

from pydantic import BaseModel, ConfigDict, Field, create_model, model_validator

from pushpull.parameters import is_declaration


@cache
def params_model(declaration: type) -> type[BaseModel]:
    """The pydantic model of a `Params` declaration (a pydantic model is its own)."""
    if isinstance(declaration, type) and issubclass(declaration, BaseModel):
        return declaration
    if not is_declaration(declaration):
        raise TypeError(f"{declaration!r} is not a dataclass of parameters")
    hints = typing.get_type_hints(declaration)
    fields: dict[str, Any] = {}
    for f in dataclasses.fields(declaration):
        meta = dict(f.metadata)
        description = meta.pop("description", None) or None
        if f.default is not dataclasses.MISSING:
            info = Field(default=f.default, description=description, **meta)
        elif f.default_factory is not dataclasses.MISSING:
            info = Field(default_factory=f.default_factory, description=description, **meta)
        else:
            info = Field(description=description, **meta)
        fields[f.name] = (hints[f.name], info)

    def _checked(self: BaseModel) -> BaseModel:
        # The declaration's own checks across fields (its __post_init__) raise ValueError,
        # which pydantic reports at the parameters' location.
        declaration(**{name: getattr(self, name) for name in fields})
        return self

    return create_model(
        declaration.__name__,
        __config__=ConfigDict(extra="forbid", defer_build=True),
        __module__=declaration.__module__,
        # pydantic's stubs type __validators__ as plain callables, while its documented use
        # (and this one) passes what the decorators return, descriptor proxies.
        __validators__={"_checked": model_validator(mode="after")(_checked)},  # type: ignore[dict-item]
        **fields,
    )


def from_model(declaration: type, validated: BaseModel) -> Any:
    """The declaration's instance holding what its model validated."""
    if isinstance(declaration, type) and issubclass(declaration, BaseModel):
        return validated
    if not is_declaration(declaration):
        raise TypeError(f"{declaration!r} is not a dataclass of parameters")
    return declaration(
        **{f.name: getattr(validated, f.name) for f in dataclasses.fields(declaration)}
    )


def validate_params(declaration: type, data: Any, strict: bool = True) -> Any:
    """Validate `data` (a mapping) against a declaration; raises pydantic's ValidationError."""
    model = params_model(declaration)
    return from_model(declaration, model.model_validate(data, strict=strict))
