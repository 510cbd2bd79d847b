"""Mission parameters: `params:` with defaults, used as `${name}` in the rest of the file.

A value that is exactly `${name}` becomes the parameter's value with its type (a number stays a
number, a list a list); `${name}` inside a longer text is replaced by the value's text
(`Go_${region}`). The parameters' own defaults are not substituted. The replaced document keeps
every location of the original, so a problem with a substituted value is reported where
`${name}` was written.
"""

from __future__ import annotations

import re
from typing import Any

from pushpull.errors import Problem, did_you_mean
from pushpull.spec.yamlio import Located

_REF = re.compile(r"\$\{([^}]*)\}")


def substitute(
    doc: Located, values: dict[str, Any], problems: list[Problem], skip: tuple = ("params",)
) -> Located:
    """`doc` with every `${name}` replaced by `values[name]`; unknown names become problems.

    The subtree at the top-level key `skip` (the parameters' defaults) is left as written.
    """

    def walk(data: Any, path: tuple) -> Any:
        if isinstance(data, dict):
            return {
                k: v if path == () and k in skip else walk(v, (*path, k)) for k, v in data.items()
            }
        if isinstance(data, list):
            return [walk(v, (*path, i)) for i, v in enumerate(data)]
        if not isinstance(data, str) or "${" not in data:
            return data
        whole = _REF.fullmatch(data)
        names = [m.group(1) for m in _REF.finditer(data)]
        unknown = [n for n in names if n not in values]
        for name in unknown:
            hint = did_you_mean(name, values) if values else " (this file declares no params)"
            problems.append(
                doc.problem(
                    path,
                    f"unknown parameter '${{{name}}}'{hint}; declare it under 'params:' with a "
                    "default",
                )
            )
        if unknown:
            return data
        if whole:
            return values[whole.group(1)]
        return _REF.sub(lambda m: _text(values[m.group(1)]), data)

    return Located(doc.file, walk(doc.data, ()), doc.nodes, doc.keys)


def _text(value: Any) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float) and value.is_integer():
        return f"{value:g}"
    return str(value)


def check_given(
    given: dict[str, Any], declared: Any, at: Any, problems: list[Problem], file: str
) -> None:
    """Problems for values `given` (at the origin `at`) that the mission `file` does not declare."""
    names = declared if isinstance(declared, dict) else {}
    for name in given:
        if name not in names:
            known = did_you_mean(name, names) if names else " (it declares no params)"
            problems.append(
                at.problem(
                    f"the mission {file} has no parameter '{name}'{known}", (name,), key=True
                )
            )
