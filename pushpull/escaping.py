"""How any text from a user's file is written into each output format: the one place the
escaping rules live.

A name in a mission file (a state, role, region, mission, label, parameter value) may be any
text; it is data in every output and never code or markup. Each function below takes text and
returns it escaped for one format, such that the result, placed where the format expects a
value of that kind, reads back as the same text (or, for a terminal, as its visible `repr`)
and cannot end the value, start a statement, directive or element, or run anything.
tests/test_escaping.py checks every function against one list of hostile names.
"""

from __future__ import annotations

import json
import re
import shlex
import unicodedata

# --- terminals and messages -------------------------------------------------------------------

#: Characters that change what a terminal shows (control characters, escape sequences), the
#: order text is shown in (bidirectional overrides and isolates) or hide text (zero-width
#: and other invisible format characters); printed as `repr` prints them.
_UNSAFE_CATEGORIES = {"Cc", "Cf", "Cs", "Co", "Cn", "Zl", "Zp"}


def _unsafe(ch: str) -> bool:
    return ch not in "\n" and unicodedata.category(ch) in _UNSAFE_CATEGORIES


def printable(text: str) -> str:
    """`text` with every character that would act on a terminal, reorder the line or be
    invisible written as Python writes it in a `repr` (\\x1b, \\u202e, \\u200b, ...); other
    characters, accents and scripts included, as they are. Newlines become \\n too."""
    text = str(text)
    if not any(_unsafe(ch) or ch == "\n" for ch in text):
        return text
    out = []
    for ch in text:
        if ch == "\n" or _unsafe(ch):
            out.append(repr(ch)[1:-1])
        else:
            out.append(ch)
    return "".join(out)


#: Bidirectional embeddings, overrides and isolates: they reorder how a line is shown, so that
#: text reads differently from what it is ("Trojan Source", CVE-2021-42574).
BIDI_CONTROLS = frozenset(
    "\u202a\u202b\u202c\u202d\u202e\u2066\u2067\u2068\u2069\u200e\u200f\u061c"
)


def text_problem(text: str) -> str | None:
    """Why `text` cannot be a value of a user's file (a name, a label, any string), or None.

    Refused: control characters other than tab and newline (terminal escape sequences, NUL),
    lone surrogates (not text: no file or font can hold them), noncharacters (U+FFFE, ...) and
    bidirectional controls.
    Other invisible characters are allowed and shown escaped (`printable`), and a name that
    differs from a known one only by them is said to (`confusable_skeleton`).
    """
    for ch in str(text):
        code = ord(ch)
        if ch in "\t\n":
            continue
        category = unicodedata.category(ch)
        if category == "Cc":
            what = "a control character"
        elif category == "Cs":
            what = "a lone surrogate (half of a UTF-16 pair, not a character)"
        elif ch in BIDI_CONTROLS:
            what = "a bidirectional control, which changes the order text is shown in"
        elif 0xFDD0 <= code <= 0xFDEF or code & 0xFFFE == 0xFFFE:
            what = "a noncharacter, which no XML or SVG file can hold"
        else:
            continue
        return f"holds {what} (U+{code:04X}); write names and labels as plain text"
    return None


def terminal_text(text: str) -> str:
    """`printable`, keeping the line breaks, carriage returns and tabs of text written to a
    terminal (pushpull's own output is laid out with them; names cannot hold them but tab)."""
    text = str(text)
    if not any(_unsafe(ch) and ch not in "\r\t" for ch in text):
        return text
    return "".join(repr(ch)[1:-1] if _unsafe(ch) and ch not in "\r\t" else ch for ch in text)


def confusable_skeleton(text: str) -> str:
    """A form of `text` in which names a reader cannot tell apart are equal: compatibility
    forms folded (NFKC), invisible characters dropped, case folded, and the letters of other
    scripts that look like Latin ones read as those (a small table of the common ones)."""
    folded = unicodedata.normalize("NFKC", str(text))
    folded = "".join(ch for ch in folded if not _unsafe(ch))
    return folded.casefold().translate(_LOOKALIKES)


# Letters of Greek and Cyrillic that are drawn like Latin letters (after case folding).
_LOOKALIKES = str.maketrans(
    {
        "α": "a", "β": "b", "ε": "e", "ι": "i", "κ": "k", "ν": "v", "ο": "o", "ρ": "p",
        "τ": "t", "υ": "u", "χ": "x", "а": "a", "в": "b", "е": "e", "к": "k", "м": "m",
        "н": "h", "о": "o", "р": "p", "с": "c", "т": "t", "у": "y", "х": "x", "ѕ": "s",
        "і": "i", "ј": "j", "ԁ": "d", "ɡ": "g", "ⅰ": "i", "０": "0", "ℓ": "l",
    }
)  # fmt: skip


# --- HTML, XML and JavaScript -------------------------------------------------------------------


def html(text: str) -> str:
    """Text for HTML or XML element content or a double- or single-quoted attribute value."""
    return (
        str(text)
        .replace("&", "&amp;")
        .replace("<", "&lt;")
        .replace(">", "&gt;")
        .replace('"', "&quot;")
        .replace("'", "&#x27;")
    )


def json_for_script(data: object) -> str:
    """`data` as JSON to embed in an HTML `<script>` element: no `<`, `>` or `&` (so neither
    `</script>` nor `<!--` can appear), and the line separators JavaScript once refused."""
    text = json.dumps(data, ensure_ascii=False, allow_nan=False, separators=(",", ":"))
    return (
        text.replace("<", "\\u003c")
        .replace(">", "\\u003e")
        .replace("&", "\\u0026")
        .replace("\u2028", "\\u2028")
        .replace("\u2029", "\\u2029")
    )


# --- diagram sources ------------------------------------------------------------------------------


def dot_string(text: str) -> str:
    """A Graphviz DOT double-quoted string, for an ID; newlines become centred line breaks.

    Inside quotes DOT gives meaning only to `\\` and `"`; both are escaped, so no text can end
    the string and begin a statement or an attribute (URL=, href=, ...).
    """
    body = str(text).replace("\\", "\\\\").replace('"', '\\"')
    body = body.replace("\r\n", "\n").replace("\r", "\n").replace("\n", "\\n")
    return f'"{body}"'


def dot_label(text: str) -> str:
    """A `dot_string` for a label (or tooltip): Graphviz decodes HTML entities in labels, so
    `&` is written as one and a name `&lt;` is shown as written."""
    return dot_string(str(text).replace("&", "&amp;"))


def mermaid_id(index: int, prefix: str = "s") -> str:
    """A Mermaid identifier made by pushpull (names never become identifiers)."""
    return f"{prefix}{int(index)}"


def mermaid_text(text: str) -> str:
    """Text for a Mermaid label (inside the double quotes of `state "..." as id`, or after
    `id : ` / `a --> b : `): every character that could end the label, start a comment or a
    directive, or be read as markup is written as a numeric entity (`#34;`), which Mermaid
    shows as the character."""

    def entity(m: re.Match[str]) -> str:
        return f"#{ord(m.group(0))};"

    one_line = " ".join(str(text).splitlines())
    escaped = _MERMAID_SPECIAL.sub(entity, one_line)
    # Mermaid's lexer reads "direction TB" anywhere in a line as a statement.
    return _MERMAID_DIRECTION.sub(lambda m: m.group(1) + "#32;", escaped)


# Quotes, entity and comment starts, markup, and the punctuation Mermaid's grammar reads in
# labels (`:` `;` `{` `}` `[` `]` `|` `%` `<` `>` `&` `#` `\``, `\\`); parentheses mean
# nothing in a state diagram and stay as they are.
_MERMAID_SPECIAL = re.compile(r"[\"'#%&:;<>{}\[\]|`\\]")
_MERMAID_DIRECTION = re.compile(r"(direction)[ \t]", re.IGNORECASE)


def tikz_text(text: str) -> str:
    """Text for TikZ/LaTeX: each special character written as the command that prints it, so
    no `\\input`, `\\write18`, catcode change or unbalanced brace can come through."""
    return "".join(_TEX.get(ch, ch) for ch in " ".join(str(text).splitlines()))


_TEX = {
    "\\": r"\textbackslash{}",
    "{": r"\{",
    "}": r"\}",
    "$": r"\$",
    "&": r"\&",
    "#": r"\#",
    "^": r"\textasciicircum{}",
    "_": r"\_",
    "%": r"\%",
    "~": r"\textasciitilde{}",
    "<": r"\textless{}",
    ">": r"\textgreater{}",
    "|": r"\textbar{}",
    '"': r"\textquotedbl{}",
}


# --- reports, tables and shells -------------------------------------------------------------------


def markdown_text(text: str) -> str:
    """Text for Markdown (a heading, a paragraph or a table cell): one line, no raw HTML, no
    cell separator, and no character Markdown would read as emphasis, a link, code or (at the
    start) a heading, list or quote marker."""
    one_line = " ".join(str(text).splitlines())
    escaped = _MARKDOWN_SPECIAL.sub(lambda m: "\\" + m.group(0), html(one_line))
    if escaped[:1] in ("#", "+", "-", "="):  # a heading, a list item, a setext underline
        return "\\" + escaped
    number = re.match(r"\d{1,9}(?=[.)](?:[ \t]|$))", escaped)  # an ordered list item
    if number:
        return escaped[: number.end()] + "\\" + escaped[number.end() :]
    return escaped


# Markdown's escapable punctuation that acts anywhere in a line (`&` `<` `>` are entities).
_MARKDOWN_SPECIAL = re.compile(r"[\\`*_\[\]|~]")


def csv_cell(value: object) -> object:
    """A value for a CSV cell that a spreadsheet shows as text: a string that a spreadsheet
    would evaluate as a formula (beginning with `=`, `+`, `-`, `@`, a tab or a carriage return)
    gets a leading `'`, as OWASP advises, and so does one that begins with `'` (so no two texts
    share a cell: a reader compares a cell with `csv_cell` of the names it expects); numbers
    are left as numbers."""
    if isinstance(value, str) and value[:1] in ("=", "+", "-", "@", "\t", "\r", "'"):
        return "'" + value
    return value


def shell_word(text: str) -> str:
    """`text` as one word of a POSIX shell command line."""
    return shlex.quote(str(text))


def python_literal(value: object) -> str:
    """A Python literal of `value` (str, int, float, bool, None, and lists, tuples and dicts
    of them) for generated code: data, never code."""
    text = repr(value)
    _check_literal(text, value)
    return text


def _check_literal(text: str, value: object) -> None:
    import ast

    try:
        same = ast.literal_eval(text) == value
    except (SyntaxError, ValueError):
        same = False
    if not same:
        raise ValueError(f"not a plain data value: {type(value).__name__}")


__all__ = [
    "BIDI_CONTROLS",
    "confusable_skeleton",
    "csv_cell",
    "dot_label",
    "dot_string",
    "html",
    "json_for_script",
    "markdown_text",
    "mermaid_id",
    "mermaid_text",
    "printable",
    "python_literal",
    "shell_word",
    "terminal_text",
    "text_problem",
    "tikz_text",
]
