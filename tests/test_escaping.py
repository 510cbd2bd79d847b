"""pushpull.escaping: every function against every hostile name, each read back by the
format's own rules (a parser where one is at hand)."""

from __future__ import annotations

import ast
import csv
import html.parser
import io
import json
import re
import shlex

import pytest

from pushpull import escaping
from tests.hostile_names import HOSTILE_NAMES, REFUSED_NAMES

ALL = HOSTILE_NAMES + REFUSED_NAMES


class _Text(html.parser.HTMLParser):
    def __init__(self) -> None:
        super().__init__(convert_charrefs=True)
        self.text, self.tags = "", 0

    def handle_data(self, data: str) -> None:
        self.text += data

    def handle_starttag(self, tag, attrs) -> None:
        self.tags += 1


@pytest.mark.parametrize("name", ALL)
def test_html_is_text_in_content_and_attributes(name):
    out = escaping.html(name)
    parser = _Text()
    parser.feed(f"<p>{out}</p>")
    parser.close()
    assert (
        parser.tags == 1 and parser.text == name.replace("\r", "\n").replace("\x00", "\ufffd")
    ) or parser.text == name
    assert not set("<>\"'") & set(out)


@pytest.mark.parametrize("name", ALL)
def test_json_for_script_cannot_close_the_script(name):
    out = escaping.json_for_script({"name": name, "list": [name]})
    assert json.loads(out) == {"name": name, "list": [name]}
    assert "<" not in out and ">" not in out and "\u2028" not in out


def _dot_read(quoted: str) -> str:
    """The value of a DOT quoted string, by DOT's rules (only \\" is an escape; \\n a break)."""
    assert quoted[0] == quoted[-1] == '"'
    body, out, i = quoted[1:-1], [], 0
    while i < len(body):
        ch = body[i]
        if ch == '"':
            raise AssertionError(f"an unescaped quote ends the string early: {quoted!r}")
        if ch == "\\" and i + 1 < len(body):
            nxt = body[i + 1]
            out.append({"n": "\n", '"': '"', "\\": "\\"}.get(nxt, "\\" + nxt))
            i += 2
            continue
        out.append(ch)
        i += 1
    return "".join(out)


@pytest.mark.parametrize("name", ALL)
def test_dot_strings_read_back(name):
    expected = name.replace("\r\n", "\n").replace("\r", "\n")
    assert _dot_read(escaping.dot_string(name)) == expected
    # Graphviz decodes entities in labels: a label's own `&` is one
    assert _dot_read(escaping.dot_label(name)).replace("&amp;", "&") == expected
    assert "&" not in _dot_read(escaping.dot_label(name)).replace("&amp;", "")


@pytest.mark.parametrize("name", ALL)
def test_mermaid_text_has_no_syntax(name):
    out = escaping.mermaid_text(name)
    assert not re.search(r"[\"'%:;<>{}\[\]|`\\\n\r]", re.sub(r"#\d+;", "", out)), out
    assert not re.search(r"direction\s", out, re.IGNORECASE)
    decoded = re.sub(r"#(\d+);", lambda m: chr(int(m.group(1))), out)
    assert decoded == " ".join(name.splitlines())


@pytest.mark.parametrize("name", ALL)
def test_tikz_text_has_no_command_of_its_own(name):
    out = escaping.tikz_text(name)
    # every backslash begins one of the table's commands; no brace or special is bare
    commands = set(re.findall(r"\\[A-Za-z]+\{\}|\\[{}$&#_%]", out))
    assert commands <= set(escaping._TEX.values())
    bare = re.sub(r"\\[A-Za-z]+\{\}|\\[{}$&#_%]", "", out)
    assert not set(bare) & set("\\{}$&#^_%~")


@pytest.mark.parametrize("name", ALL)
def test_markdown_text_is_one_cell_without_html(name):
    out = escaping.markdown_text(name)
    assert "\n" not in out and "<" not in out
    assert not re.search(r"(?<!\\)\|", out)  # no bare cell separator


@pytest.mark.parametrize("name", ALL)
def test_csv_cells_are_never_formulas(name):
    buf = io.StringIO()
    csv.writer(buf).writerow([escaping.csv_cell(name)])
    cell = next(csv.reader(io.StringIO(buf.getvalue())))[0]
    assert cell[:1] not in ("=", "+", "-", "@", "\t", "\r")
    assert cell in (name, "'" + name)
    assert escaping.csv_cell(-2.5) == -2.5


@pytest.mark.parametrize("name", [n for n in ALL if "\x00" not in n])
def test_shell_words_are_one_word(name):
    assert shlex.split(f"echo {escaping.shell_word(name)}") == ["echo", name]


@pytest.mark.parametrize("name", ALL)
def test_python_literals_are_constants(name):
    out = escaping.python_literal({"name": name, "n": [1, 2.5, None, True]})
    tree = ast.parse(out, mode="eval")
    assert all(
        isinstance(n, ast.Constant | ast.Dict | ast.List | ast.Load) for n in ast.walk(tree.body)
    )
    assert ast.literal_eval(out) == {"name": name, "n": [1, 2.5, None, True]}
    with pytest.raises(ValueError):
        escaping.python_literal(object())


@pytest.mark.parametrize("name", ALL)
def test_printable_text_has_no_control_bidi_or_invisible_character(name):
    out = escaping.printable(name)
    assert out.isprintable() or all(ch.isprintable() or ch == " " for ch in out)
    out.encode("utf-8")  # raises if a lone surrogate were left


def test_printable_leaves_plain_text_alone():
    for name in ("Go", "ünïcödé 中文 العربية", "a | b"):
        assert escaping.printable(name) == name


@pytest.mark.parametrize("name", REFUSED_NAMES)
def test_names_no_file_may_hold_are_named(name):
    problem = escaping.text_problem(name)
    assert problem is not None and "U+" in problem


@pytest.mark.parametrize("name", HOSTILE_NAMES)
def test_hostile_but_valid_names_are_allowed(name):
    assert escaping.text_problem(name) is None


@pytest.mark.parametrize(
    ("name", "known"), [("G\u03bf", "Go"), ("Go\u200b", "Go"), ("Ｇｏ", "Go"), ("\ufeffGo", "Go")]
)
def test_look_alikes_have_the_same_skeleton(name, known):
    assert name != known
    assert escaping.confusable_skeleton(name) == escaping.confusable_skeleton(known)


def test_csv_cells_of_two_texts_differ():
    assert escaping.csv_cell("=x") != escaping.csv_cell("'=x")
    assert escaping.csv_cell("'") == "''"


def test_markdown_numbers_are_not_list_markers_unless_they_are():
    assert escaping.markdown_text("0.000") == "0.000"
    assert escaping.markdown_text("1. go") == "1\\. go"


def test_noncharacters_are_refused_in_every_plane():
    for ch in ("\ufdd0", "\ufffe", "\uffff", "\U0001fffe", "\U0010ffff"):
        assert "noncharacter" in escaping.text_problem(f"a{ch}")
    assert escaping.text_problem("\U0001f600") is None
