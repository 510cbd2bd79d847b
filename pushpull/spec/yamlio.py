"""Safe YAML loading that keeps the line and column of every node.

Only the YAML 1.2 core schema is understood: `on`, `off`, `yes` and `no` stay strings, and any
tag outside the core schema (for example `!!python/object`) is refused, never constructed.

Every text of a document, keys included, is plain text: one holding what no file may hold
(`pushpull.escaping.text_problem`: a control character such as a terminal's escape sequence,
a lone surrogate, a bidirectional control), written raw or through a double-quoted escape
(`"\\e"`, `"\\ud800"`), is refused with its line and column and what it holds.
"""

from __future__ import annotations

import difflib
import re
from collections.abc import Iterable
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import yaml
from yaml.composer import Composer
from yaml.nodes import MappingNode, Node, ScalarNode, SequenceNode
from yaml.parser import Parser
from yaml.reader import Reader
from yaml.resolver import BaseResolver
from yaml.scanner import Scanner

from pushpull.errors import Problem, SpecError
from pushpull.escaping import printable, text_problem
from pushpull.spec.reading import DOCUMENT_LIMIT, article, display_path, read_text

if TYPE_CHECKING:
    from pydantic import BaseModel

Path_ = tuple[str | int, ...]

_STR = "tag:yaml.org,2002:str"
_INT = "tag:yaml.org,2002:int"
_FLOAT = "tag:yaml.org,2002:float"
_BOOL = "tag:yaml.org,2002:bool"
_NULL = "tag:yaml.org,2002:null"
_MAP = "tag:yaml.org,2002:map"
_SEQ = "tag:yaml.org,2002:seq"
_ALLOWED = {_STR, _INT, _FLOAT, _BOOL, _NULL, _MAP, _SEQ}


class _CoreResolver(BaseResolver):
    """The YAML 1.2 core schema's implicit types, nothing more."""


_CoreResolver.yaml_implicit_resolvers = {}
for _tag, _regex, _first in [
    (_BOOL, r"^(?:true|True|TRUE|false|False|FALSE)$", "tTfF"),
    (_NULL, r"^(?:~|null|Null|NULL|)$", ["~", "n", "N", ""]),
    (_INT, r"^(?:[-+]?[0-9]+|0o[0-7]+|0x[0-9a-fA-F]+)$", "-+0123456789"),
    (
        _FLOAT,
        r"^(?:[-+]?(?:\.[0-9]+|[0-9]+(?:\.[0-9]*)?)(?:[eE][-+]?[0-9]+)?"
        r"|[-+]?\.(?:inf|Inf|INF)|\.(?:nan|NaN|NAN))$",
        "-+0123456789.",
    ),
]:
    _CoreResolver.add_implicit_resolver(_tag, re.compile(_regex), list(_first))


#: The deepest nesting of mappings and lists read: far below Python's recursion limit, far
#: above any real document's nesting (a mission's deepest trigger is a dozen levels).
MAX_DEPTH = 64
#: The longest mapping key, in characters: keys are field and role names.
MAX_KEY = 200
#: The longest string value, in characters (descriptions included).
MAX_TEXT = 65_536
#: The most values (scalars, mappings, lists) a document may hold, aliases expanded.
_MAX_NODES = 100_000
_TOO_MANY = f"the document holds more than {_MAX_NODES:,} values (aliases expanded)"
#: The longest line read, in characters (a longer one is refused before parsing).
MAX_LINE = 100_000
#: The largest integer magnitude: a signed 64-bit one, enough for any count or seed.
MAX_INT = 2**63 - 1


def _too_deep(node_or_mark: Any, file: str) -> SpecError:
    mark = getattr(node_or_mark, "start_mark", node_or_mark)
    return SpecError(
        [
            Problem(
                file,
                mark.line + 1,
                mark.column + 1,
                f"the document nests too deeply (more than {MAX_DEPTH} levels of mappings and lists)",
            )
        ]
    )


class _Loader(Reader, Scanner, Parser, Composer, _CoreResolver):
    def __init__(self, stream: str, file: str):
        Reader.__init__(self, stream)
        Scanner.__init__(self)
        Parser.__init__(self)
        Composer.__init__(self)
        _CoreResolver.__init__(self)
        self._file = file
        self._depth = 0
        self._nodes = 0

    def compose_node(self, parent, index):
        # PyYAML composes recursively: bound the depth before Python's recursion limit does.
        self._depth += 1
        self._nodes += 1
        try:
            if self._depth > MAX_DEPTH:
                raise _too_deep(self.peek_event(), self._file)
            if self._nodes > _MAX_NODES:  # stop reading a huge document early, not at its end
                mark = self.peek_event().start_mark
                raise SpecError([Problem(self._file, mark.line + 1, mark.column + 1, _TOO_MANY)])
            return super().compose_node(parent, index)
        finally:
            self._depth -= 1


@dataclass
class Located:
    """A loaded YAML document: plain Python data plus the location of every node and key."""

    file: str
    data: Any
    nodes: dict[Path_, tuple[int, int]] = field(default_factory=dict)
    keys: dict[Path_, tuple[int, int]] = field(default_factory=dict)

    def where(self, path: Path_, key: bool = False) -> tuple[int, int]:
        """Line and column of the node at `path` (or of its key), else of its nearest parent."""
        path = tuple(path)
        if key and path in self.keys:
            return self.keys[path]
        while path:
            if path in self.nodes:
                return self.nodes[path]
            path = path[:-1]
        return self.nodes.get((), (1, 1))

    def problem(self, path: Path_, message: str, key: bool = False) -> Problem:
        line, col = self.where(path, key=key)
        return Problem(self.file, line, col, message)


def _pos(node: Node) -> tuple[int, int]:
    return node.start_mark.line + 1, node.start_mark.column + 1


class _Unreadable(Exception):
    """A scalar that is valid YAML but beyond what a document may hold."""


def _scalar(node: ScalarNode) -> Any:
    value = node.value
    if node.tag == _STR:
        if len(value) > MAX_TEXT:
            raise _Unreadable(
                f"a text of {len(value):,} characters; values are at most {MAX_TEXT:,} characters"
            )
        return value
    if node.tag == _NULL:
        return None
    if node.tag == _BOOL:
        return value.lower() == "true"
    if node.tag == _INT:
        too_big = f"an integer too large (at most {MAX_INT:,} in size)"
        if len(value) > 70:  # before int(): Python refuses to convert very long digit strings
            raise _Unreadable(f"{too_big}: {len(value):,} digits")
        if value.startswith("0o"):
            number = int(value[2:], 8)
        elif value.startswith("0x"):
            number = int(value[2:], 16)
        else:
            number = int(value)
        if abs(number) > MAX_INT:
            raise _Unreadable(too_big)
        return number
    if node.tag == _FLOAT:
        low = value.lower()
        if low.endswith(".inf"):
            return float("-inf") if low.startswith("-") else float("inf")
        if low == ".nan":
            return float("nan")
        return float(value)
    raise AssertionError(node.tag)


#: What the keys of these mappings name, for messages: a key under `states` is a state's name.
_KEY_NAMES = {
    "states": "state name",
    "regions": "region name",
    "team": "role name",
    "missions": "role name",
    "roles": "role name",
    "assemblages": "assemblage name",
    "behaviors": "behaviour label",
    "params": "parameter name",
    "attributes": "attribute name",
    "colors": "role name",
    "markers": "role name",
}
#: What the values of these fields name, for messages.
_VALUE_NAMES = {
    "initial": "state name",
    "from": "state name",
    "to": "state name",
    "state": "state name",
    "role": "role name",
    "region": "region name",
    "assemblage": "assemblage name",
    "behavior": "behaviour name",
    "label": "label",
    "name": "name",
}


def _what(path: Path_, key: bool) -> str:
    """How a message names the text at `path` (or the key ending it): 'state name', ..."""
    names = [p for p in path if isinstance(p, str)]
    if key:
        parent = path[-2] if len(path) >= 2 else None
        if isinstance(parent, str) and parent in _KEY_NAMES:
            return _KEY_NAMES[parent]
        return f"the key under '{printable(parent)}'" if isinstance(parent, str) else "a key"
    if path and isinstance(path[-1], str):
        return _VALUE_NAMES.get(path[-1], f"the value of '{printable(path[-1])}'")
    return f"an item of '{printable(names[-1])}'" if names else "a value"


def _plain_text(value: str, path: Path_, key: bool) -> str:
    """Why `value` cannot be text of a file (a whole message), or ''."""
    if value.isascii() and value.isprintable():  # the common case, quickly: nothing to refuse
        return ""
    why = text_problem(value)
    return f"{_what(path, key)} {why}" if why else ""


def _convert(node: Node, path: Path_, doc: Located, problems: list[Problem]) -> Any:
    if len(path) > MAX_DEPTH:
        # Only a recursive alias (`&a [*a]`) gets this deep: the composer bounds the rest.
        raise _too_deep(node, doc.file)
    if len(doc.nodes) >= _MAX_NODES:
        # Aliases can expand a small file into an enormous tree ("billion laughs").
        raise SpecError([Problem(doc.file, *_pos(node), _TOO_MANY)])
    doc.nodes[path] = _pos(node)
    if node.tag not in _ALLOWED:
        line, col = _pos(node)
        problems.append(
            Problem(doc.file, line, col, f"the tag '{node.tag}' is not allowed; remove it")
        )
        return None
    if isinstance(node, ScalarNode):
        try:
            value = _scalar(node)
        except _Unreadable as exc:
            problems.append(Problem(doc.file, *_pos(node), str(exc)))
            return None
        if isinstance(value, str):
            why = _plain_text(value, path, False)
            if why:
                problems.append(Problem(doc.file, *_pos(node), why))
                return None
        return value
    if isinstance(node, SequenceNode):
        return [_convert(item, (*path, i), doc, problems) for i, item in enumerate(node.value)]
    assert isinstance(node, MappingNode)
    out: dict[str, Any] = {}
    for key_node, value_node in node.value:
        line, col = _pos(key_node)
        if not isinstance(key_node, ScalarNode) or key_node.tag not in _ALLOWED:
            problems.append(Problem(doc.file, line, col, "a mapping key must be a plain name"))
            continue
        if len(key_node.value) > MAX_KEY:
            problems.append(
                Problem(
                    doc.file,
                    line,
                    col,
                    f"a key of {len(key_node.value):,} characters; keys are names of at most "
                    f"{MAX_KEY} characters",
                )
            )
            continue
        try:
            key = key_node.value if key_node.tag == _STR else str(_scalar(key_node))
        except _Unreadable as exc:
            problems.append(Problem(doc.file, line, col, str(exc)))
            continue
        why = _plain_text(key, (*path, key), True)
        if why:
            problems.append(Problem(doc.file, line, col, why))
            continue
        if key == "<<":
            problems.append(Problem(doc.file, line, col, "merge keys ('<<') are not supported"))
            continue
        if key in out:
            first = doc.keys[(*path, key)]
            problems.append(
                Problem(
                    doc.file, line, col, f"duplicate key '{key}' (first given at line {first[0]})"
                )
            )
            continue
        doc.keys[(*path, key)] = (line, col)
        out[key] = _convert(value_node, (*path, key), doc, problems)
    return out


def _long_line(text: str, file: str) -> None:
    """Refuse a line longer than `MAX_LINE` before parsing: PyYAML crawls through such lines,
    and no key or value of a document is that long. Says whether a key or a value is."""
    if len(text) <= MAX_LINE:
        return
    for number, line in enumerate(text.split("\n"), start=1):
        if len(line) > MAX_LINE:
            colon = line.find(":")
            if colon > MAX_KEY or (colon < 0 and line.lstrip()[:1] not in ("[", "{", "-", "#")):
                size = colon if colon > 0 else len(line)
                what = (
                    f"a key of {size:,} characters; keys are names of at most {MAX_KEY} characters"
                )
            else:
                what = f"a line of {len(line):,} characters; values are at most {MAX_TEXT:,} characters"
            raise SpecError([Problem(file, number, 1, what)])


def load_text(text: str, file: str) -> Located:
    """Parse YAML text into a `Located` document; raise `SpecError` for anything unreadable."""
    _long_line(text, file)
    doc = Located(file=file, data=None)
    problems: list[Problem] = []
    loader = None
    try:
        loader = _Loader(text, file)
        node = loader.get_single_node()
    except yaml.MarkedYAMLError as exc:
        mark = exc.problem_mark or exc.context_mark
        line, col = (mark.line + 1, mark.column + 1) if mark else (1, 1)
        raise SpecError([Problem(file, line, col, _yaml_message(exc, text))]) from None
    except yaml.YAMLError as exc:
        # The reader's errors (control characters, bad encoding) carry a position of their own.
        pos = getattr(exc, "position", None)
        message = getattr(exc, "reason", None) or str(exc).splitlines()[0]
        character = getattr(exc, "character", None)
        if isinstance(character, int):  # a raw character the reader refuses: say which
            why = text_problem(chr(character))
            message = f"the file {why}" if why else f"the character U+{character:04X} is refused"
        message = f"not a readable YAML text: {message}"
        line, col = 1, 1
        if isinstance(pos, int):
            before = text[:pos]
            line = before.count("\n") + 1
            col = pos - (before.rfind("\n") + 1) + 1
        raise SpecError([Problem(file, line, col, message)]) from None
    finally:
        if loader is not None:
            loader.dispose()
    if node is None:
        raise SpecError([Problem(file, 1, 1, "the file is empty; it must hold a YAML mapping")])
    doc.data = _convert(node, (), doc, problems)
    if problems:
        raise SpecError(problems)
    return doc


_NO_COLON = "could not find expected ':'"
_NO_VALUE = "mapping values are not allowed here"


def _yaml_message(exc: yaml.MarkedYAMLError, text: str) -> str:
    """PyYAML's complaint, without the file's own text (the file may not be ours to quote)."""
    mark = exc.problem_mark or exc.context_mark
    if mark is not None and exc.problem in (_NO_COLON, _NO_VALUE):
        # PyYAML gives up on a key longer than 1024 characters with a misleading complaint.
        start = text.rfind("\n", 0, mark.index) + 1
        end = text.find("\n", mark.index)
        if (end if end >= 0 else len(text)) - start > 1024:
            return (
                f"a key longer than 1024 characters (line {mark.line + 1}); keys are names of at "
                f"most {MAX_KEY} characters"
            )
    what = " ".join(x for x in (exc.context, exc.problem) if x)
    # Keep quoted tokens (':', '<scalar>'), drop quoted text (alias names, characters).
    what = re.sub(r"'(?!<)[^']{5,}'", "", what)
    return f"invalid YAML: {' '.join(what.split())}"


def load_file(path: str | Path, what: str = "YAML file") -> Located:
    """Read and parse one YAML file; every failure is a located `SpecError`.

    The file is read through `pushpull.spec.reading` (regular files of bounded size only); `what`
    names the kind of file expected in its messages ("mission file", ...).
    """
    return _parsed(read_text(path, DOCUMENT_LIMIT, what), display_path(path))


_CACHE: dict[tuple[str, str], Located] = {}
_CACHE_SIZE = 256


def _parsed(text: str, name: str) -> Located:
    """`load_text`, remembering recent results: a file read again unchanged is not parsed again.

    Keyed by the text itself, so a changed file is always parsed afresh. Each caller gets its
    own copy of the data; the location tables are shared and must not be changed.
    """
    hit = _CACHE.get((name, text))
    if hit is None:
        hit = load_text(text, name)
        if len(_CACHE) >= _CACHE_SIZE:
            _CACHE.pop(next(iter(_CACHE)))
        _CACHE[(name, text)] = hit
    return Located(hit.file, _copy(hit.data), hit.nodes, hit.keys)


def _copy(data: Any) -> Any:
    """A copy of loaded YAML data: new dicts and lists, the same (immutable) scalars."""
    if isinstance(data, dict):
        return {k: _copy(v) for k, v in data.items()}
    if isinstance(data, list):
        return [_copy(v) for v in data]
    return data


def load_document(path: str | Path, kind: str, fields: Iterable[str]) -> Located:
    """`load_file`, then refuse a file that is not a `kind` file, quoting nothing of it.

    A `kind` file is a YAML mapping holding at least one of `fields` (its required fields),
    or a near miss of one.
    Any other file (a YAML list, a stray text, a file of someone else's that happens to parse
    as a mapping) may hold anything, so the refusal names none of its keys or values.
    """
    doc = load_file(path, f"{kind} file")
    fields = list(fields)
    if not isinstance(doc.data, dict):
        got = type(doc.data).__name__ if doc.data is not None else "nothing"
        raise SpecError(
            [doc.problem((), f"{article(kind)} file must be a YAML mapping, not a {got}")]
        )
    if fields and not any(_near(k, fields) for k in doc.data):
        raise SpecError(
            [
                Problem(
                    doc.file,
                    1,
                    1,
                    f"not {article(kind)} file: {article(kind)} file is a YAML mapping with "
                    + ", ".join(f"'{f}'" for f in fields),
                )
            ]
        )
    return doc


def _near(key: str, fields: list[str]) -> bool:
    """Whether `key` is one of `fields` or a near miss of one (a typo worth pointing out)."""
    return key in fields or (
        len(key) <= 40 and bool(difflib.get_close_matches(key, fields, n=1, cutoff=0.8))
    )


def required_fields(model: type[BaseModel]) -> list[str]:
    """The names under which a pydantic model's required fields are written."""
    return [f.alias or n for n, f in model.model_fields.items() if f.is_required()]
