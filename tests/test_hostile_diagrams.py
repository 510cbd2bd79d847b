"""Diagram sources with hostile names: every name of a mission or scenario file is data in
DOT, Mermaid, TikZ and SVG, never a statement, an attribute, a directive or a command.

Each hostile name is put everywhere a file can put a name that a diagram shows: a state, the
assemblage it runs, a behaviour's label (with --detail), a trigger's region, the role, the
file of a sub-mission (a frame's title) and of the mission itself (the header), and in a
scenario its name, a role and a state another role watches (a note or a tooltip). Each output
is then read back by the format's own rules (a small lexer of each) and must hold nothing but
the syntax pushpull writes, with every name inside a label and decoding back to itself.
"""

from __future__ import annotations

import itertools
import json
import re
import xml.etree.ElementTree as ET
from functools import cache
from pathlib import Path

import networkx as nx
import pytest

from pushpull.errors import SpecError
from pushpull.spec.models import load_mission, load_scenario
from pushpull.views.diagram import Options, diagram_bytes, mission_graph, team_graph
from tests.hostile_names import HOSTILE_NAMES

# fonts lack glyphs for some scripts of the corpus: matplotlib says so, and draws a box
pytestmark = pytest.mark.filterwarnings("ignore:Glyph ")

# Names aimed at the diagram formats, beyond the shared list.
DIAGRAM_NAMES: list[str] = [
    # DOT: end the string, start an attribute or a statement, a comment, an HTML label
    'a" URL="javascript:alert(1)',
    '" href="javascript:alert(1)" x="',
    "x\\",
    "\\",
    '\\\\"; evil [image="/etc/passwd"]; "',
    "a\\\nb",  # a backslash before a newline continues a DOT string
    "\\N \\G \\E \\T \\H \\L \\l \\r",  # DOT's escapes in labels
    "<b>bold</b>",
    "<<table><tr><td>x</td></tr></table>>",
    "]; digraph evil { x",
    "/* comment",
    "*/ evil [shape=none]; /*",
    "// comment\nevil [URL=x]",
    "#line 1\nevil",
    "a -> b -- c",
    "subgraph cluster_evil { label=x }",
    "&lt;b&gt;&amp;",
    "__start",
    "__start.mark",
    # Mermaid: directives, keywords, notes, pseudo-states, styles, links
    "end note\nclick s0 call alert()",
    'end note click s0 href "javascript:alert(1)"',
    "END NOTE classDef evil fill:red",
    "x [[fork]]",
    "x <<choice>>",
    "state X {",
    "}",
    "classDef evil fill:#f00",
    "class s0 evil",
    "style s0 fill:#f00",
    "linkStyle 0 stroke:red",
    "accTitle: x",
    '%%{init: {"theme": "dark", "securityLevel": "loose"}}%%',
    "---\ntitle: x\n---",
    "[*]",
    "a:::evil",
    "#quot;#59;",
    "<br>",
    "callback",
    "click",
    "default",
    "defaultState",
    "note",
    "end",
    "s0",
    "s1",
    "role0",
    "role_mark",
    "stateDiagram-v2",
    # TikZ and LaTeX
    "\\write18{rm -rf ~}",
    "\\openout\\x=pwned \\write\\x{1}",
    "\\def\\x{1}\\x",
    "\\csname input\\endcsname{secret}",
    "^^5cinput{secret}",  # ^^5c is a backslash to TeX
    "\\\\ \\par",
    "a\n\nb",  # a blank line is a paragraph break
    "%\\input{secret}",
    "\\makeatletter\\@@input secret",
    "\\expandafter\\input\\string{x}",
    "}}}",
    "{{{",
    "$\\input{x}$",
    "\\verb|x|",
    "\\endinput",
    "\\end{document}",
    "\\usepackage{shellesc}\\ShellEscape{id}",
    '~ ^ _ & # $ % { } \\ < > | "',
    "≥ ≤ ≠ × →",
    # SVG and XML
    "]]><script>alert(1)</script>",
    "<![CDATA[x]]>",
    "&amp; &#x3C; &lt;",
    "$\\alpha$",  # mathtext
    "$x$ $y$",
    "<a xlink:href='javascript:alert(1)'>x</a>",
    # names whose parts a node's key joins ("role.state", "State/Inner")
    "a.b",
    "a_b",
    "x" * 200,
    "\u2028x\u2029y",
]

CORPUS = [*HOSTILE_NAMES, *DIAGRAM_NAMES]
KEY_LIMIT = 200  # the longest name a file may give as a key


def _key(name: str) -> str:
    return name[:KEY_LIMIT]


def _file_name(name: str) -> str:
    """A file name holding the name (a file name holds neither / nor NUL, and 255 bytes)."""
    text = name.replace("/", "|").replace("\x00", "")[:80]
    return f"{text}.yaml" if text not in ("", ".", "..") else "blank.yaml"


def _write(path: Path, data: object) -> Path:
    path.write_text(json.dumps(data, ensure_ascii=True))  # JSON is YAML
    return path


# --- the files -------------------------------------------------------------------------------
def mission_files(folder: Path, name: str, role: str = "mark") -> Path:
    """A mission with `name` as a state, its assemblage, a behaviour label, a region, a
    sub-mission's file and the mission's own file; returns the mission file."""
    key = _key(name)
    folder.mkdir(parents=True, exist_ok=True)
    _write(
        folder / "asm.yaml",
        {
            "assemblage": key or "Blank",
            "behaviors": [
                {"behavior": "Wander", "label": name, "gain": 1.0, "params": {"persistence": 1}}
            ],
        },
    )
    _write(folder / "still.yaml", {"assemblage": "Still", "behaviors": []})
    sub = _write(
        folder / _file_name(name),
        {
            "assemblages": ["still.yaml"],
            "initial": "In",
            "states": {
                "In": {"assemblage": "Still"},
                "Out": {"assemblage": "Still", "final": True},
            },
            "transitions": [{"from": "In", "to": "Out", "when": {"after": {"steps": 2}}}],
        },
    )
    other = "Done" if key != "Done" else "Finished"
    spec = {
        "role": role,
        "initial": key,
        "assemblages": ["asm.yaml", "still.yaml"],
        "states": {
            key: {"assemblage": key or "Blank"},
            "Sub": {"mission": sub.name, "exits": {"Out": other}},
            other: {"assemblage": "Still", "final": True},
        },
        "transitions": [
            {"from": key, "to": "Sub", "when": {"in_region": {"region": name}}},
            {"from": key, "to": other, "when": {"after": {"steps": 9}}},
        ],
    }
    if key == "Sub":
        spec["states"]["Sub2"] = spec["states"].pop("Sub")
        spec["transitions"][0]["to"] = "Sub2"
    return _write(folder / ("m-" + _file_name(name)), spec)


def scenario_files(folder: Path, name: str) -> Path:
    """A scenario named `name` whose role `name` runs a mission with a state `name`, which a
    second role watches (a cross-role link: a note in Mermaid, a tooltip in DOT)."""
    key = _key(name) or "Blank"
    role_mission = mission_files(folder / "role", name, role=key)
    _write(folder / "still.yaml", {"assemblage": "Still", "behaviors": []})
    watcher = _write(
        folder / "watcher.yaml",
        {
            "role": "watcher",
            "initial": "Wait",
            "assemblages": ["still.yaml"],
            "states": {
                "Wait": {"assemblage": "Still"},
                "Go": {"assemblage": "Still", "final": True},
            },
            "transitions": [
                {
                    "from": "Wait",
                    "to": "Go",
                    "when": {"role_state": {"role": key, "states": [_key(name)]}},
                }
            ],
        },
    )
    return _write(
        folder / "scenario.yaml",
        {
            "name": name,
            "arena": {"width": 100.0, "height": 60.0},
            "regions": {
                "start": {"center": [20.0, 30.0], "radius": 10.0},
                **({name: {"center": [80.0, 30.0], "radius": 10.0}} if name != "start" else {}),
            },
            "obstacles": [],
            "team": {
                key: {
                    "mission": str(role_mission.relative_to(folder)),
                    "count": 1,
                    "placement": {"uniform_in": "start"},
                },
                "watcher": {
                    "mission": watcher.name,
                    "count": 1,
                    "placement": {"uniform_in": "start"},
                },
            },
            "measure": {"role": key, "region": "start"},
            "steps": 10,
            "seed": 1,
        },
    )


@cache
def graphs(index: int, root: str) -> tuple[nx.DiGraph | None, nx.DiGraph | None]:
    """The mission and team graphs of the case (None where a loader refused the name: a
    located SpecError, which is handled well too)."""
    name = CORPUS[index]
    folder = Path(root) / f"case{index}"
    out: list[nx.DiGraph | None] = []
    for make, load, graph in (
        (mission_files, load_mission, mission_graph),
        (scenario_files, load_scenario, team_graph),
    ):
        try:
            out.append(graph(load(make(folder / make.__name__, name))))
        except SpecError as exc:
            assert exc.problems and all(p.message for p in exc.problems)
            out.append(None)
    return out[0], out[1]


@pytest.fixture(scope="module")
def root(tmp_path_factory) -> str:
    return str(tmp_path_factory.mktemp("hostile-diagrams"))


def _graph(root: str, index: int, kind: str) -> nx.DiGraph:
    m, s = graphs(index, root)
    g = m if kind == "mission" else s
    if g is None:
        pytest.skip("the loader refused the name with a located error (handled well too)")
    return g


def _one_line(name: str) -> str:
    """The name as a one-line label shows it (`mermaid_text`, `tikz_text` join lines)."""
    return " ".join(name.splitlines())


def test_the_corpus_is_drawn_not_refused(root):
    """A name the loader refuses is handled well, but the corpus is here to be drawn: if the
    files above stop loading, these tests would prove nothing."""
    loaded = [graphs(i, root) for i in range(len(CORPUS))]
    assert sum(m is not None for m, _ in loaded) >= 0.9 * len(CORPUS)
    assert sum(t is not None for _, t in loaded) >= 0.9 * len(CORPUS)


# --- DOT ---------------------------------------------------------------------------------------
_DOT_LEX = re.compile(
    r"""(?P<ws>\s+)
      |(?P<comment>//[^\n]*|/\*.*?\*/|(?<![^\n])\#[^\n]*)
      |(?P<string>"(?:\\.|[^"\\])*")
      |(?P<html><)
      |(?P<edgeop>->|--)
      |(?P<number>-?(?:\.[0-9]+|[0-9]+(?:\.[0-9]*)?))
      |(?P<id>[A-Za-z_\x80-\U0010ffff][A-Za-z_0-9\x80-\U0010ffff]*)
      |(?P<punct>[{}\[\];=,:+])""",
    re.X | re.S,
)
# The attributes and bare words pushpull writes; any other (URL, href, image, ...) is injected.
DOT_ATTRIBUTES = {
    "rankdir", "layout", "fontname", "nodesep", "ranksep", "label", "labelloc", "fontsize",
    "shape", "style", "fillcolor", "color", "margin", "arrowsize", "labeljust", "peripheries",
    "width", "height", "constraint", "arrowhead", "tooltip",
}  # fmt: skip
DOT_WORDS = {
    "digraph", "subgraph", "graph", "node", "edge", "LR", "TB", "circo", "t", "l", "box",
    "ellipse", "circle", "none", "false", "open", "dashed",
} | DOT_ATTRIBUTES  # fmt: skip


def dot_tokens(text: str) -> list[tuple[str, str]]:
    """(kind, text) of every token of DOT, by Graphviz's lexical rules; comments and blanks
    dropped. Fails on any character that no DOT token begins with."""
    out, pos = [], 0
    while pos < len(text):
        m = _DOT_LEX.match(text, pos)
        assert m, f"not DOT at {text[pos : pos + 40]!r}"
        kind = m.lastgroup or ""
        if kind == "comment":
            line = text.count("\n", 0, pos)
            assert line < 2 and m.group().startswith("//"), f"a comment on line {line + 1}"
        elif kind != "ws":
            out.append((kind, m.group()))
        pos = m.end()
    return out


def dot_value(token: str) -> str:
    """A quoted string's text as Graphviz shows it: \\" a quote, \\\\ a backslash, \\n a line
    break, a backslash before a newline nothing. Any other escape (\\N, \\G, \\l, ...) would be
    expanded by Graphviz, so none may be there."""
    body, out, i = token[1:-1], [], 0
    while i < len(body):
        if body[i] == "\\":
            nxt = body[i + 1]
            assert nxt in '"\\n', f"a DOT escape \\{nxt} that Graphviz would expand: {token!r}"
            out.append({"n": "\n"}.get(nxt, nxt))
            i += 2
        else:
            out.append(body[i])
            i += 1
    return "".join(out)


def read_dot(text: str) -> tuple[set[str], list[tuple[str, str]], list[str]]:
    """The nodes, edges and every string value of the DOT pushpull writes, read by a strict
    grammar: a statement is a node, an edge chain, an attribute list or a subgraph, and every
    node ID is a quoted string."""
    toks = dot_tokens(text)
    assert not [t for t in toks if t[0] == "html"], "an HTML string"
    assert ("punct", "+") not in toks, "a string concatenation"
    for kind, word in toks:
        if kind == "id":
            assert word in DOT_WORDS, f"a bare word pushpull does not write: {word!r}"
    nodes: set[str] = set()
    edges: list[tuple[str, str]] = []
    values: list[str] = []
    i = 0

    def take(kind: str | None = None, text: str | None = None) -> tuple[str, str]:
        nonlocal i
        tok = toks[i]
        assert kind is None or tok[0] == kind, (tok, kind, toks[i - 3 : i + 3])
        assert text is None or tok[1] == text, (tok, text, toks[i - 3 : i + 3])
        i += 1
        return tok

    def attrs() -> None:
        take("punct", "[")
        while toks[i] != ("punct", "]"):
            if toks[i] == ("punct", ","):
                take()
                continue
            _, key = take("id")
            assert key in DOT_ATTRIBUTES, f"an attribute pushpull does not write: {key!r}"
            take("punct", "=")
            kind, val = take()
            assert kind in ("string", "id", "number"), (key, val)
            if kind == "string":
                values.append(dot_value(val))
        take("punct", "]")

    def body() -> None:
        take("punct", "{")
        while toks[i] != ("punct", "}"):
            kind, word = toks[i]
            if (kind, word) == ("punct", ";"):
                take()
            elif kind == "id" and word in ("graph", "node", "edge"):
                take()
                attrs()
            elif kind == "id" and word == "subgraph":
                take()
                values.append(dot_value(take("string")[1]))
                body()
            elif kind == "id":  # a graph attribute: key=value
                assert word in DOT_ATTRIBUTES, f"an attribute pushpull does not write: {word!r}"
                take()
                take("punct", "=")
                kind, val = take()
                if kind == "string":
                    values.append(dot_value(val))
            else:
                chain = [dot_value(take("string")[1])]
                while toks[i] == ("edgeop", "->"):
                    take()
                    chain.append(dot_value(take("string")[1]))
                if toks[i] == ("punct", "["):
                    attrs()
                nodes.update(chain)
                edges.extend(itertools.pairwise(chain))
                values.extend(chain)
        take("punct", "}")

    take("id", "digraph")
    values.append(dot_value(take("string")[1]))
    body()
    assert i == len(toks), "text after the graph"
    return nodes, edges, values


def _dot_check(g: nx.DiGraph, name: str, text: str) -> None:
    nodes, edges, values = read_dot(text)
    starts = {n for n in nodes if n not in g}
    assert len(starts) == (len(g.graph["roles"]) if g.graph["kind"] == "team" else 1)
    assert nodes - starts == set(g.nodes)  # no node was added by a name, none lost
    drawn = {(u, v) for u, v, d in g.edges(data=True) if d.get("kind") != "watch"}
    watched = {(v, u) for u, v, d in g.edges(data=True) if d.get("kind") == "watch"}
    assert {e for e in edges if starts.isdisjoint(e)} == drawn | watched
    expected = name.replace("\r\n", "\n").replace("\r", "\n")
    assert any(expected in v for v in values), "the name is not a value"


@pytest.mark.parametrize("kind", ["mission", "team"])
@pytest.mark.parametrize("index", range(len(CORPUS)), ids=[repr(n)[:40] for n in CORPUS])
def test_dot_holds_names_only_in_quoted_strings(root, index, kind):
    g = _graph(root, index, kind)
    for options in (Options(), Options(detail=True, title=CORPUS[index] or "t")):
        text = diagram_bytes(g, "dot", options)[0].decode()
        _dot_check(g, CORPUS[index], text)


# --- Mermaid -----------------------------------------------------------------------------------
_ID = r"(?:[A-Za-z][A-Za-z0-9_]*)"
_LABEL = r"(?P<label>[^\"\n]*)"
MERMAID_LINES = [
    re.compile(p)
    for p in (
        r"stateDiagram-v2",
        r"direction (?:LR|TB)",
        rf'state "{_LABEL}" as (?P<id>{_ID})(?: \{{)?',
        r"\}",
        rf"(?P<id>{_ID}) : {_LABEL}",
        rf"(?P<u>{_ID}|\[\*\]) --> (?P<v>{_ID}|\[\*\])(?: : {_LABEL})?",
        rf"note right of (?P<id>{_ID})(?: : {_LABEL})?",
        r"end note",
    )
]
MERMAID_DIRECTIVES = re.compile(
    r"\s*(click|style|classDef|class|linkStyle|callback|call|href|accTitle|accDescr|%%\{|"
    r"\[\[|<<|scale|hide)\b",
    re.I,
)
MERMAID_RESERVED = {
    "state", "note", "end", "direction", "as", "classdef", "class", "style", "click", "href",
    "call", "callback", "link", "scale", "hide", "acctitle", "accdescr",
}  # fmt: skip


def mermaid_decode(label: str) -> str:
    """A label as Mermaid shows it: its entities (`#34;`, `#lt;`) as the characters."""
    import html

    def one(m: re.Match[str]) -> str:
        inner = m.group(1)
        return chr(int(inner)) if inner.isdigit() else html.unescape(f"&{inner};")

    return re.sub(r"#(\w+);", one, label)


def read_mermaid(text: str) -> tuple[str | None, list[str], list[str]]:
    """(the front matter's title, the labels, the IDs) of the Mermaid pushpull writes: every
    line one of its forms, no directive, no comment but the header, no `%` anywhere else."""
    lines = text.split("\n")
    assert lines[-1] == "", "the file ends with a newline"
    lines = lines[:-1]
    title = None
    if lines[0] == "---":
        assert lines[2] == "---" and lines[1].startswith("title: ")
        title = json.loads(lines[1][len("title: ") :])
        assert lines[1].isascii()
        lines = lines[3:]
    assert lines[0].startswith("%% FSA") and "%%{" not in lines[0] and "}%%" not in lines[0]
    labels, ids = [], []
    in_note = False
    for line in lines[1:]:
        s = line.strip()
        assert "%" not in s, f"a comment or directive: {line!r}"
        assert not MERMAID_DIRECTIVES.match(s), f"a directive: {line!r}"
        if in_note:  # the one line of a note, then its end
            if s == "end note":
                in_note = False
                continue
            assert "note" not in s.lower(), f"a note's text would end it: {line!r}"
            labels.append(s)
            continue
        m = next((p.fullmatch(s) for p in MERMAID_LINES if p.fullmatch(s)), None)
        assert m, f"not a line pushpull writes: {line!r}"
        if s.startswith("note right of") and " : " not in s:
            in_note = True
        found = m.groupdict()
        if found.get("label") is not None:
            labels.append(found["label"])
        ids += [found[k] for k in ("id", "u", "v") if found.get(k) and found[k] != "[*]"]
    assert not in_note
    for label in labels:
        bare = re.sub(r"#\d+;", "", label.replace("<br>", ""))
        assert not set(bare) & set("\"'#%&:;<>{}[]|`\\"), f"syntax in a label: {label!r}"
    for i in ids:
        low = i.lower()
        assert low not in MERMAID_RESERVED and not low.startswith("default"), i
    return title, [mermaid_decode(x) for x in labels], ids


@pytest.mark.parametrize("kind", ["mission", "team"])
@pytest.mark.parametrize("index", range(len(CORPUS)), ids=[repr(n)[:40] for n in CORPUS])
def test_mermaid_holds_names_only_in_labels(root, index, kind):
    name = CORPUS[index]
    g = _graph(root, index, kind)
    for options in (Options(), Options(detail=True, title=name or "t")):
        text = diagram_bytes(g, "mmd", options)[0].decode()
        title, labels, ids = read_mermaid(text)
        assert title == options.title
        shown = _one_line(name)
        assert any(shown in x.replace("\n", " ") for x in labels), "the name is not a label"
        # the state named `name` is declared with its name as the label, exactly
        if kind == "mission":
            key = _key(name)
            assert _one_line(key) in labels or key in ids or not key.strip()
        for n in g.nodes:  # no name that is not a plain identifier became one
            plain = re.fullmatch(r"[A-Za-z][A-Za-z0-9_]*", n.replace(".", "_").replace("/", "_"))
            if not plain:
                assert n not in ids
        if not re.fullmatch(r"[A-Za-z][A-Za-z0-9_]*", name):
            assert name not in ids


@pytest.mark.xfail(
    reason="escaping.mermaid_text keeps 'direction LR', which Mermaid's lexer "
    "reads anywhere in a line (the line is lost, nothing runs)",
    strict=False,
)
def test_mermaid_label_cannot_read_as_a_direction(root, tmp_path):
    g = mission_graph(load_mission(mission_files(tmp_path, "turn direction LR now")))
    text = diagram_bytes(g, "mmd", Options())[0].decode()
    lines = [s.strip() for s in text.splitlines()]
    assert not [
        s
        for s in lines
        if re.search(r"direction\s+(TB|BT|RL|LR)", s, re.I)
        and s not in ("direction LR", "direction TB")
    ]


# --- TikZ ----------------------------------------------------------------------------------------
TEX_WORDS = {
    "begin", "end", "definecolor", "draw", "node", "path", "fontsize", "selectfont", "bfseries",
    "itshape", "textbackslash", "textasciicircum", "textasciitilde", "textless", "textgreater",
    "textbar", "textquotedbl", "geq", "leq", "neq", "times", "rightarrow",
}  # fmt: skip
_TEX_MATH = {
    "$\\geq$": "≥",
    "$\\leq$": "≤",
    "$\\neq$": "≠",
    "$\\times$": "×",
    "$\\rightarrow$": "→",
}
_TEX_TEXT = {
    "\\textbackslash{}": "\\", "\\textasciicircum{}": "^", "\\textasciitilde{}": "~",
    "\\textless{}": "<", "\\textgreater{}": ">", "\\textbar{}": "|", "\\textquotedbl{}": '"',
    "\\{": "{", "\\}": "}", "\\$": "$", "\\&": "&", "\\#": "#", "\\_": "_", "\\%": "%",
}  # fmt: skip
_TEX_FONT = re.compile(r"(?:\\bfseries|\\itshape)?\\fontsize\{[\d.]+pt\}\{[\d.]+pt\}\\selectfont ?")
_TEX_NODE = re.compile(r"\s*\\node\[[^\]]*\](?: \(s\d+\))? at \(-?[\d.]+, -?[\d.]+\) \{(.*)\};")


def tex_body(text: str) -> list[str]:
    """The lines of a TikZ file after its header of comments, each checked by TeX's rules:
    braces balance, the only commands are pushpull's, no bare special character, no comment."""
    lines = text.split("\n")
    head = [ln for ln in lines if ln.startswith("%")]
    assert lines[: len(head)] == head and len(head) == 5, "comments only in the header"
    body = lines[len(head) :]
    depth = 0
    for line in body:
        i = 0
        while i < len(line):
            ch = line[i]
            if ch == "\\":
                word = re.match(r"\\([A-Za-z]+|.)", line[i:])
                assert word, line
                cs = word.group(1)
                assert cs in TEX_WORDS or cs in "{}$&#_%\\", f"a command: \\{cs} in {line!r}"
                i += len(word.group(0))
                continue
            assert ch not in "%^#&~_", f"a bare {ch!r} in {line!r}"
            depth += (ch == "{") - (ch == "}")
            assert depth >= 0, line
            i += 1
        if "$" in line:  # math mode only around pushpull's operators
            bare = re.sub(r"\\\$|\$\\(geq|leq|neq|times|rightarrow)\$", "", line)
            assert "$" not in bare, line
    assert depth == 0
    assert body[0].startswith("\\begin{tikzpicture}") and body[-2] == "\\end{tikzpicture}"
    return body


def tex_texts(body: list[str]) -> list[str]:
    """The text of every node, each line decoded from TeX back to the characters."""
    out = []
    for line in body:
        m = _TEX_NODE.fullmatch(line)
        if not m:
            continue
        text = _TEX_FONT.sub("", m.group(1))
        for part in text.split("\\\\"):
            decoded = re.sub(
                "|".join(re.escape(k) for k in sorted({**_TEX_MATH, **_TEX_TEXT}, key=len)[::-1])
                + r"|[{}]",
                lambda x: {**_TEX_MATH, **_TEX_TEXT}.get(x.group(0), ""),
                part,
            )
            out.append(decoded)
    return out


@pytest.mark.parametrize("index", range(len(CORPUS)), ids=[repr(n)[:40] for n in CORPUS])
def test_tikz_holds_names_only_as_text(root, index):
    name = CORPUS[index]
    g = _graph(root, index, "mission")
    for options in (Options(), Options(detail=True, title=name or "t")):
        text = diagram_bytes(g, "tex", options)[0].decode()
        texts = tex_texts(tex_body(text))
        shown = _one_line(name)
        assert any(shown in t for t in texts), "the name is not a node's text"
        assert _one_line(_key(name)) in texts or not name.strip()  # the state's own line


# the team view's layout takes seconds: a few names whose role, state and scenario carry them
TEAM_SAMPLE = [
    CORPUS.index(n)
    for n in (
        "}\\end{tikzpicture}\\input{secret}",
        "\\immediate\\write18{touch /tmp/pwned}",
        '~ ^ _ & # $ % { } \\ < > | "',
        "a\n\nb",
    )
]


@pytest.mark.slow
@pytest.mark.parametrize("index", TEAM_SAMPLE, ids=[repr(CORPUS[i])[:40] for i in TEAM_SAMPLE])
def test_tikz_of_a_team_holds_names_only_as_text(root, index):
    name = CORPUS[index]
    g = _graph(root, index, "team")
    texts = tex_texts(tex_body(diagram_bytes(g, "tex", Options())[0].decode()))
    assert _one_line(_key(name)) in texts  # the role's panel and the state


# --- SVG ---------------------------------------------------------------------------------------
SVG = "{http://www.w3.org/2000/svg}"
SVG_ACTIVE = {"script", "foreignObject", "iframe", "image", "a", "use", "animate", "set",
              "handler", "object", "embed"}  # fmt: skip
# names with what XML, SVG or matplotlib's mathtext read as markup
SVG_SAMPLE = [i for i, n in enumerate(CORPUS) if set(n) & set("<>&\"'$\\]") and len(n) < 100]


def read_svg(data: bytes) -> tuple[list[str], set[str]]:
    """(the text of every text element, every id) of an SVG, which must be well-formed XML
    with no element or attribute that runs or loads anything."""
    tree = ET.fromstring(data)
    for el in tree.iter():
        tag = el.tag.rsplit("}", 1)[-1]
        assert tag not in SVG_ACTIVE, f"a <{tag}> element"
        if tag == "style":  # matplotlib's one rule for every element, and nothing else
            assert re.fullmatch(r"\s*\*\{[-a-z: ;]*\}\s*", el.text or ""), el.text
        for key in el.attrib:
            local = key.rsplit("}", 1)[-1].lower()
            assert not local.startswith("on") and local != "href", f"an attribute {key}"
    texts = ["".join(t.itertext()) for t in tree.iter(f"{SVG}text")]
    return texts, {el.get("id", "") for el in tree.iter()}


@pytest.mark.parametrize("index", SVG_SAMPLE, ids=[repr(CORPUS[i])[:40] for i in SVG_SAMPLE])
def test_svg_holds_names_as_text(root, index):
    name = CORPUS[index]
    g = _graph(root, index, "mission")
    texts, ids = read_svg(diagram_bytes(g, "svg", Options(detail=True, title=name or "t"))[0])
    key = _key(name)
    for line in key.split("\n"):  # drawn as it is: no markup, no mathtext
        assert line in texts
    assert "state:" + re.sub(r"[\t\n\r]", " ", key) in ids  # the id reads back as the name


@pytest.mark.slow
@pytest.mark.parametrize(
    "index", TEAM_SAMPLE[:2], ids=[repr(CORPUS[i])[:40] for i in TEAM_SAMPLE[:2]]
)
def test_svg_of_a_team_holds_names_as_text(root, index):
    name = CORPUS[index]
    texts, _ = read_svg(diagram_bytes(_graph(root, index, "team"), "svg", Options())[0])
    assert name in texts  # the role's panel title and the state


# --- the command line --------------------------------------------------------------------------
CLI_SAMPLE = [
    '"; a -> b [URL="javascript:alert(1)"]; "',
    "A --> B\n    click A call alert()",
    "}\\end{tikzpicture}\\input{secret}",
]


@pytest.mark.parametrize("name", CLI_SAMPLE)
def test_cli_writes_every_text_format_with_names_as_data(tmp_path, capsys, name):
    from pushpull.cli.main import main

    mission = mission_files(tmp_path / "m", name)
    scenario = scenario_files(tmp_path / "s", name)
    g = mission_graph(load_mission(mission))
    for ext in ("dot", "mmd", "tex"):
        out = tmp_path / f"fig.{ext}"
        assert main(["mission", "diagram", str(mission), "-o", str(out), "--detail"]) == 0
        text = out.read_text()
        if ext == "dot":
            _dot_check(g, name, text)
        elif ext == "mmd":
            read_mermaid(text)
        else:
            tex_body(text)
    team = tmp_path / "team.mmd"
    assert main(["scenario", "diagram", str(scenario), "-o", str(team)]) == 0
    read_mermaid(team.read_text())
    team_dot = tmp_path / "team.dot"
    assert main(["scenario", "diagram", str(scenario), "-o", str(team_dot)]) == 0
    _dot_check(team_graph(load_scenario(scenario)), name, team_dot.read_text())
    assert "Traceback" not in capsys.readouterr().err


@pytest.mark.parametrize("title", ["\x1b]0;owned\x07", "a\x00b", "\ud800", "abc\u202edcba"])
def test_cli_refuses_a_title_no_file_can_hold(tmp_path, capsys, title):
    from pushpull.cli.main import main

    mission = mission_files(tmp_path / "m", "Go")
    for ext in ("dot", "mmd", "svg"):
        out = tmp_path / f"fig.{ext}"
        assert main(["mission", "diagram", str(mission), "-o", str(out), "--title", title]) == 2
        err = capsys.readouterr().err
        # (a NUL byte is refused with every other argument's, before the command runs)
        assert ("the title" in err or "NUL byte" in err) and "Traceback" not in err
        assert "\x1b" not in err and "\x00" not in err and "\u202e" not in err
        assert not out.exists()


def test_a_graph_with_a_lone_surrogate_is_refused_not_drawn(tmp_path):
    """The loaders refuse it in a file; a graph made otherwise gets the same clear error."""
    g = mission_graph(load_mission(mission_files(tmp_path, "Go")))
    g = nx.relabel_nodes(g, {"Go": "G\udc80o"})
    g.nodes["G\udc80o"]["state"] = "G\udc80o"
    for fmt in ("svg", "dot", "mmd", "tex"):
        with pytest.raises(SpecError, match="lone surrogate"):
            diagram_bytes(g, fmt, Options())


# --- the templates cannot print a name that skipped its escaping --------------------------------
def test_templates_print_only_escaped_text():
    from pushpull.views.diagram.formats import Escaped, env

    template = env().from_string("[{{ x }}]")
    assert template.render(x=Escaped('"a"')) == '["a"]'
    assert template.render(x=2.5) == "[2.5]"
    for raw in ("a", '"; evil', "\\input{x}", Path("x")):
        with pytest.raises(TypeError, match="no escaping function wrote"):
            template.render(x=raw)


@pytest.mark.parametrize("template", ["fsa.dot.j2", "fsa.mmd.j2", "fsa.tex.j2"])
def test_each_template_refuses_a_raw_name(root, template, monkeypatch):
    """Hand each template its real values with one label left raw: the render stops."""
    from pushpull.views.diagram import formats

    g = _graph(root, CORPUS.index("<script>alert(1)</script>"), "mission")
    fmt = {"fsa.dot.j2": "dot", "fsa.mmd.j2": "mmd", "fsa.tex.j2": "tex"}[template]
    if fmt == "dot":  # the DOT template escapes in its filter: take the filter away
        monkeypatch.setitem(formats.env().filters, "q", str)
    elif fmt == "mmd":  # IDs left as plain text
        monkeypatch.setattr(formats, "_ident", escaping_free)
    else:
        monkeypatch.setattr(formats, "_tex_line", escaping_free)
    with pytest.raises(TypeError, match="no escaping function wrote"):
        diagram_bytes(g, fmt, Options(detail=True))


def escaping_free(text: str) -> str:
    return str(text)
