"""One list of hostile names, used by every output's tests: each tries to end the value it is
written into and start code, markup, a directive, a formula or a terminal command."""

from __future__ import annotations

#: Names that are valid text (every file may hold them) and must come out as data everywhere.
HOSTILE_NAMES: list[str] = [
    # Python (the exported script)
    "x'); import os; os.system('echo pwned'); ('",
    'x"""; __import__("os").system("echo pwned"); """',
    "\\N{LATIN SMALL LETTER A}\\U0001f600\\x00",
    "{__import__('os').getcwd()}",
    "}}{{ config }}{%print(1)%}",
    # HTML and JavaScript (the replay page, SVG)
    "<img src=x onerror=alert(1)>",
    "<script>alert(1)</script>",
    "</script><script>alert(1)</script>",
    '" onmouseover="alert(1)',
    "' onmouseover='alert(1)",
    "<!--",
    "<svg onload=alert(1)>",
    "javascript:alert(1)",
    "\u2028\u2029",
    # Graphviz DOT
    '"; a -> b [URL="javascript:alert(1)"]; "',
    'a\\"] ; evil [label=x',
    'node [shape=none image="/etc/passwd"]',
    # Mermaid
    "A --> B\n    click A call alert()",
    '"] ; click s0 href "javascript:alert(1)"',
    "%%{init: {'securityLevel': 'loose'}}%%",
    "a : b ; c",
    "#35; #lt;b#gt;",
    # TikZ and LaTeX
    "\\input{/etc/passwd}",
    "\\immediate\\write18{touch /tmp/pwned}",
    "}\\end{tikzpicture}\\input{secret}",
    "$x^2_y$ & 100% ~ # {",
    "\\catcode`\\^^@=13",
    # Markdown and tables
    "a | b | c",
    "# heading",
    "[link](javascript:alert(1))",
    "**bold** _it_ `code`",
    "1. listed",
    # CSV and spreadsheets
    '=HYPERLINK("http://x","y")',
    "+cmd|' /C calc'!A0",
    "-2+3",
    "@SUM(A1)",
    # shells
    "x; rm -rf ~",
    "$(touch /tmp/pwned)",
    "`touch /tmp/pwned`",
    "a b\tc",
    # readers: look-alikes and invisible characters (allowed, shown escaped)
    "G\u03bf",  # Greek omicron
    "Go\u200b",  # zero-width space
    "direction TB",  # a Mermaid statement inside a label
    "&lt;not a tag&gt;",
    "\ufeffGo",
    "Ｇｏ",  # full-width
    "ünïcödé 中文 العربية",
    "",
    " ",
    "a" * 300,
]

#: Names no file may hold: each is refused when the file is read, with its line.
REFUSED_NAMES: list[str] = [
    "\x1b[2J\x1b[H",  # clear the screen
    "\x1b]0;owned\x07",  # set the window title
    "a\x00b",
    "\x07\x08",
    "abc\u202edcba",  # right-to-left override
    "\u2066isolate\u2069",
    "\ud800",  # lone surrogate
    "a\rb",
    "\ufffe",  # a noncharacter: no XML or SVG can hold it
]
