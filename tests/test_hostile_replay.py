"""The replay page with hostile names: every name is data, never markup or code.

A team whose roles, states, regions, behaviour labels, mission descriptions and scenario name
are hostile text is run, and its page is checked three ways: parsed (html.parser) to prove no
element or attribute came from a name and that the data block reads back; its
Content-Security-Policy checked against the page's own inline script and styles; and loaded in
headless Chromium (the machinery of tests/test_replay.py) to prove that no injected script ran,
that the page still works and shows each name as text, and that with the escaping taken out
the policy alone still runs nothing.
"""

from __future__ import annotations

import base64
import contextlib
import copy
import hashlib
import html as htmllib
import io
import json
import re
import textwrap
from dataclasses import dataclass, field
from html.parser import HTMLParser
from pathlib import Path

import pytest
from hostile_names import HOSTILE_NAMES, REFUSED_NAMES

from pushpull.errors import SpecError
from pushpull.outputs.trace import Trace
from pushpull.outputs.vectors import Term, Vectors
from pushpull.views.replay import SVG_ATTRIBUTES, SVG_ELEMENTS, render_replay, replay_data

ROOT = Path(__file__).resolve().parent.parent

#: This page's own cases: markup and script in every context of an HTML page (element content,
#: attributes, the JSON block, the SVG, comments, raw-text elements), JavaScript's object keys,
#: and names that break a CSS selector or an id. Each one that would run sets window.__pwned.
REPLAY_NAMES: list[str] = [
    '<img src=x onerror="window.__pwned=1">',
    "<script>window.__pwned=2</script>",
    "</script><script>window.__pwned=3</script>",
    '"><svg onload="window.__pwned=4">',
    "'><img src=x onerror='window.__pwned=5'>",
    "]]><script>window.__pwned=6</script>",
    "<!--<script>window.__pwned=7</script>-->",
    "--><img src=x onerror=window.__pwned=8>",
    '<a href="javascript:window.__pwned=9" id=pwn>x</a>',
    "<iframe srcdoc='<script>parent.__pwned=10</script>'></iframe>",
    "<math><mtext><table><mglyph><style><img src=x onerror=window.__pwned=11>",
    '<noscript><p title="</noscript><img src=x onerror=window.__pwned=12>">',
    "</style><script>window.__pwned=13</script>",
    "</title><script>window.__pwned=14</script>",
    "</textarea><script>window.__pwned=15</script>",
    "<svg><script>window.__pwned=16</script></svg>",
    "<base href='https://example.invalid/'>",
    "<meta http-equiv=refresh content='0;url=javascript:window.__pwned=17'>",
    "<form action=javascript:window.__pwned=18><button id=pwn>go</button></form>",
    "<style>*{display:none}</style>",
    "<link rel=stylesheet href='data:text/css,*{display:none}'>",
    "&lt;script&gt;window.__pwned=19&lt;/script&gt;",  # entities: must stay these characters
    "\\u003cscript\\u003ewindow.__pwned=20\\u003c/script\\u003e",  # JSON escapes as text
    "${window.__pwned=21}",
    "');window.__pwned=22;('",
    '");window.__pwned=23;("',
    "\u2028window.__pwned=24\u2029",
    "__proto__",
    "constructor",
    "toString",
    "hasOwnProperty",
    '"] , * , [id="',  # a CSS selector breaker
    "a\\",
    "x:y:inner",  # the separator of the diagram's ids
    "fsa-x-state:y",
    "url(#p0) expression(alert(1))",
    "a\nb\tc",
    "$\\foo$",  # mathematics, to matplotlib: drawn as text
]
#: Names with which a role has no diagram (the page lists the role's states instead): none of
#: the valid names (a noncharacter, which no SVG can hold, is refused with the file).
NO_DIAGRAM: set[str] = set()
NAMES = list(dict.fromkeys(HOSTILE_NAMES + REPLAY_NAMES))
SVG_TAGS = {t.lower() for t in SVG_ELEMENTS}  # html.parser gives names in lower case
SVG_ATTRS = {name.lower() for name in SVG_ATTRIBUTES.values()}


# --- a team of plain names, run once; hostile names are put in its trace in their place ---------


def write_team(folder: Path, roles: int) -> tuple[Path, Path]:
    """A scenario of `roles` roles of 2 robots, each with its own mission (two states, one
    assemblage, one labelled behaviour heading for its own region), every name a token
    (role0, state0a, region0, ...) that `rename` replaces. Returns (mission, scenario)."""
    teams, regions = [], []
    for k in range(roles):
        (folder / f"behaviours{k}.yaml").write_text(
            textwrap.dedent(f"""\
                assemblage: asm{k}
                behaviors:
                  - behavior: GoToGoal
                    label: label{k}
                    gain: 1.0
                    params: {{goal: region{k}}}
                """)
        )
        (folder / f"mission{k}.yaml").write_text(
            textwrap.dedent(f"""\
                role: role{k}
                description: desc{k}
                initial: state{k}a
                assemblages: [behaviours{k}.yaml]
                states:
                  state{k}a: {{assemblage: asm{k}}}
                  state{k}b: {{assemblage: asm{k}, final: true}}
                transitions:
                  - from: state{k}a
                    to: state{k}b
                    when: {{after: {{steps: {3 + 2 * k}}}}}
                """)
        )
        y = 4.0 + 12.0 * k
        regions.append(f"  region{k}: {{center: [50.0, {y + 2}], radius: 3.0}}")
        teams.append(
            f"  role{k}:\n    mission: mission{k}.yaml\n    count: 2\n"
            f"    placement: {{at: [[5.0, {y}], [5.0, {y + 4}]]}}"
        )
    scenario = folder / "s.yaml"
    scenario.write_text(
        f"name: scenario\narena: {{width: 60.0, height: {12.0 * roles + 4}}}\n"
        "regions:\n" + "\n".join(regions) + "\nteam:\n" + "\n".join(teams) + "\n"
        "steps: 12\nseed: 1\nmeasure: {role: role0, region: region0}\n"
    )
    return folder / "mission0.yaml", scenario


def run_team(folder: Path, roles: int) -> Trace:
    from pushpull.spec.models import load_scenario
    from pushpull.targets.simulate import simulate

    _, scenario = write_team(folder, roles)
    team, result = simulate(load_scenario(scenario), record=True, vectors=list(range(2 * roles)))
    return Trace.from_run(team, result)


def slots(roles: int) -> list[str]:
    """The tokens of a team's names, one list: each may be given a name of its own."""
    out = ["scenario"]
    for k in range(roles):
        out += [f"role{k}", f"state{k}a", f"state{k}b", f"region{k}", f"label{k}", f"desc{k}"]
    return out


def rename(trace: Trace, names: dict[str, str]) -> Trace:
    """`trace` with each token string (a key or a value anywhere in its world, its vectors'
    terms, its title) replaced by its name; an assemblage asmK is named after role K."""
    names = {**names}
    for tok, name in list(names.items()):
        if tok.startswith("role"):
            names["asm" + tok[4:]] = name + " assemblage"

    def walk(x):
        if isinstance(x, str):
            return names.get(x, x)
        if isinstance(x, dict):
            return {walk(k): walk(v) for k, v in x.items()}
        if isinstance(x, list):
            return [walk(v) for v in x]
        return x

    out = copy.deepcopy(trace)
    out.world = walk(out.world)
    title = trace.title.split(":", 1)
    out.title = names.get(title[0], title[0]) + ":" + title[1]
    v = out.vectors
    assert v is not None
    out.vectors = Vectors(
        v.agents,
        [
            Term(walk(t.role), walk(t.assemblage), walk(t.label), t.behavior, t.gain)
            for t in v.terms
        ],
        v.values,
        v.total,
        walk(v.assemblages),
    )
    return out


@pytest.fixture(scope="module")
def one_role(tmp_path_factory) -> Trace:
    return run_team(tmp_path_factory.mktemp("one"), 1)


@pytest.fixture(scope="module")
def three_roles(tmp_path_factory) -> Trace:
    return run_team(tmp_path_factory.mktemp("three"), 3)


def all_slots(name: str, roles: int = 1) -> dict[str, str]:
    """Every name of role 0 (and the scenario's) is `name`; its second state `name` + "2"."""
    out = {tok: name for tok in slots(roles) if tok == "scenario" or tok.endswith("0")}
    out.update({"state0a": name, "state0b": name + "2"})
    return out


#: The names JavaScript objects have already (Object.prototype's), as roles and states.
JS_KEYS = {
    "scenario": "__proto__",
    "role0": "__proto__",
    "state0a": "constructor",
    "state0b": "__proto__",
    "region0": "toString",
    "label0": "__proto__",
    "desc0": "hasOwnProperty",
    "role1": "constructor",
    "state1a": "__proto__",
    "state1b": "hasOwnProperty",
    "label1": "constructor",
    "role2": "toString",
    "state2a": "valueOf",
    "state2b": "__defineGetter__",
    "label2": "toString",
}


def packed(roles: int) -> list[dict[str, str]]:
    """NAMES spread over the team's names, each name in one of them, as few pages as can be."""
    free = slots(roles)
    return [
        dict(zip(free, NAMES[k : k + len(free)], strict=False))
        for k in range(0, len(NAMES), len(free))
    ]


# --- reading a page ---------------------------------------------------------------------------


@dataclass
class Page:
    """What html.parser reads in a page."""

    outside: list[tuple[str, tuple[str, ...]]] = field(default_factory=list)  # not in an SVG
    svg: list[tuple[str, dict[str, str]]] = field(default_factory=list)
    text: dict[str, list[str]] = field(default_factory=dict)  # element -> its texts
    svg_text: list[str] = field(default_factory=list)
    scripts: list[tuple[dict[str, str], str]] = field(default_factory=list)
    styles: list[str] = field(default_factory=list)  # <style> elements' text
    style_attributes: list[str] = field(default_factory=list)
    policies: list[str] = field(default_factory=list)
    drawn: list[str] = field(default_factory=list)  # the roles with a diagram
    first_active: int | None = None  # index in `outside` of the first script or style


class Reader(HTMLParser):
    VOID = frozenset({"meta", "link", "input", "br", "img", "hr", "source", "area", "base", "wbr"})

    def __init__(self):
        super().__init__(convert_charrefs=True)
        self.page = Page()
        self.stack: list[str] = []
        self.svg_depth = 0
        self.raw: str | None = None  # the element whose raw text is being read
        self.raw_text: list[str] = []
        self.raw_attrs: dict[str, str] = {}

    def handle_starttag(self, tag, attrs, closed=False):
        a = {k: v or "" for k, v in attrs}
        p = self.page
        if tag == "svg":
            self.svg_depth += 1
        if self.svg_depth:
            p.svg.append((tag, a))
        else:
            p.outside.append((tag, tuple(sorted(a))))
            if tag in ("script", "style") and p.first_active is None:
                p.first_active = len(p.outside) - 1
        if "style" in a:
            p.style_attributes.append(a["style"])
        if "data-role" in a:
            p.drawn.append(a["data-role"])
        if tag == "meta" and a.get("http-equiv", "").lower() == "content-security-policy":
            p.policies.append(a.get("content", ""))
        if tag in ("script", "style") and not closed:
            self.raw, self.raw_text, self.raw_attrs = tag, [], a
        if not closed and tag not in self.VOID:
            self.stack.append(tag)
        if closed and tag == "svg":
            self.svg_depth -= 1

    def handle_startendtag(self, tag, attrs):
        self.handle_starttag(tag, attrs, closed=True)

    def handle_endtag(self, tag):
        if tag == self.raw:
            text = "".join(self.raw_text)
            if tag == "script":
                self.page.scripts.append((self.raw_attrs, text))
            else:  # in an SVG, a style element's text is read as text: references decoded
                self.page.styles.append(htmllib.unescape(text) if self.svg_depth else text)
            self.raw = None
        if self.stack and self.stack[-1] == tag:
            self.stack.pop()
        if tag == "svg":
            self.svg_depth -= 1

    def handle_data(self, data):
        if self.raw:
            self.raw_text.append(data)
        elif self.svg_depth:
            self.page.svg_text.append(data)
        elif self.stack:
            self.page.text.setdefault(self.stack[-1], []).append(data)


def read(page: str) -> Page:
    r = Reader()
    r.feed(page)
    r.close()
    return r.page


def sha(text: str) -> str:
    return "'sha256-" + base64.b64encode(hashlib.sha256(text.encode()).digest()).decode() + "'"


def policy(page: Page) -> dict[str, list[str]]:
    assert len(page.policies) == 1
    out = {}
    for part in page.policies[0].split(";"):
        name, *values = part.split()
        assert name not in out
        out[name] = values
    return out


def check_policy(page: Page) -> None:
    """The page's CSP: in its head before any script or style; nothing loads; only its own
    inline script and style element, by their hashes, run and apply."""
    assert page.outside[0][0] == "html" and page.outside[1][0] == "head"
    meta = next(
        k for k, (tag, attrs) in enumerate(page.outside) if tag == "meta" and "http-equiv" in attrs
    )
    assert page.first_active is not None and meta < page.first_active
    p = policy(page)
    assert p["default-src"] == ["'none'"]
    code = [text for attrs, text in page.scripts if attrs.get("type") != "application/json"]
    assert len(code) == 1 and code[0].strip()
    assert p["script-src"] == [sha(t) for t in code]
    assert len(page.styles) == 1 and p["style-src"] == [sha(page.styles[0])]
    assert page.style_attributes == []  # (the policy would refuse them)
    assert p["img-src"] == ["data:"]
    assert p["require-trusted-types-for"] == ["'script'"] and p["trusted-types"] == ["'none'"]
    words = " ".join(w for values in p.values() for w in values)
    assert "unsafe" not in words
    assert "http" not in words and "*" not in words


def data_block(page: Page) -> object:
    (text,) = [t for attrs, t in page.scripts if attrs.get("type") == "application/json"]
    assert "<" not in text and ">" not in text and "&" not in text
    return json.loads(text)


def check_svg(page: Page) -> None:
    """Every diagram element and attribute is one the diagrams are drawn with; nothing runs,
    loads or links out."""
    for tag, attrs in page.svg:
        assert tag in SVG_TAGS, tag
        for key, value in attrs.items():
            assert key in SVG_ATTRS, (tag, key)
            if key.endswith("href"):
                assert value.startswith("#"), value
            if key == "type":
                assert (tag, value) == ("style", "text/css")
            assert "javascript:" not in value.lower() or key in ("id",), (tag, key, value)


DIAGRAM = ("div", ("class", "data-role", "hidden"))  # a role's diagram, in the page


def same_elements(got: list, want: list, diagram: object = DIAGRAM) -> bool:
    """The same elements with the same attributes in the same order, but for roles' diagrams
    (`check_drawn` says which roles have one)."""
    return [e for e in got if e != diagram] == [e for e in want if e != diagram]


def check_drawn(drawn: list[str], trace: Trace, names: dict[str, str]) -> None:
    """Every role has its diagram but those with a name the diagram cannot draw."""
    for k, role in enumerate(trace.world["roles"]):
        mine = {name for tok, name in names.items() if re.fullmatch(rf"[a-z]+{k}[ab]?", tok)}
        assert (role in drawn) or (mine & NO_DIAGRAM), role


def ids(page: Page) -> set[str]:
    return {a["id"] for _, a in page.svg if "id" in a}


def names_ids(page: Page) -> set[str]:
    """The diagram's ids named after its role: all but the clip paths' (numbered)."""
    return {i for i in ids(page) if i.startswith("fsa-")}


@pytest.fixture(scope="module")
def plain_one(one_role) -> tuple[Trace, str, Page]:
    trace = rename(one_role, all_slots("Plain"))
    text = render_replay(trace)
    return trace, text, read(text)


# --- the page, parsed ------------------------------------------------------------------------


def test_a_plain_page_passes_the_checks_too(plain_one):
    _, _, page = plain_one
    check_policy(page)
    check_svg(page)
    assert page.svg and page.svg_text
    # nothing of the diagram is left out (but its metadata and its one style rule, expected)
    from pushpull.views.diagram import Options, diagram_bytes
    from pushpull.views.diagram.graph import graph_from_data
    from pushpull.views.replay import inline_svg

    svg, _ = diagram_bytes(
        graph_from_data(plain_one[0].world["fsa"]["Plain"]), "svg", Options(colors=True)
    )
    assert inline_svg(svg, "Plain", 0).left_out == set()


@pytest.mark.parametrize("name", NAMES, ids=[ascii(n)[:40] for n in NAMES])
def test_a_hostile_name_in_every_place_is_only_text(name, one_role, plain_one):
    """The name as role, state, region, label, mission description and scenario name."""
    _, _, plain = plain_one
    trace = rename(one_role, all_slots(name))
    text = render_replay(trace)
    page = read(text)
    # No element and no attribute came from the name: the page's elements and their
    # attributes outside the diagram are those of a plain page, one for one ...
    assert same_elements(page.outside, plain.outside)
    assert page.drawn == ([] if name in NO_DIAGRAM else [name])
    # ... and the diagram holds only the elements and attributes diagrams are drawn with,
    # with the plain page's ids, the name in place of "Plain".
    check_svg(page)
    drawn = name not in NO_DIAGRAM
    assert bool(page.svg) == drawn
    if drawn:
        assert names_ids(page) == {i.replace("Plain", name) for i in names_ids(plain)}
    if any(c in name for c in "<>&"):
        assert name not in text
    # The name is shown as text: the title, the heading, the robots' list, the diagram.
    title = f"{name}: seed 1, trial 0"
    assert page.text["title"] == [title] and page.text["h1"] == [title]
    assert page.text["option"][-2:] == [f"0 · {name}", f"1 · {name}"]
    if drawn and name.count("$") < 2:  # the diagram draws $...$ as mathematics
        shown = "".join("".join(page.svg_text).split())
        assert "".join(name.split()) in shown
    # The data block reads back as the run's data, names and all.
    data = data_block(page)
    assert data == json.loads(json.dumps(replay_data(trace)))
    assert data["world"]["states"] == {name: [name, name + "2"]}
    assert data["vectors"]["terms"][name][name + " assemblage"][0][0] == name
    check_policy(page)


@pytest.mark.parametrize("names", [*packed(3), JS_KEYS], ids=lambda n: f"{len(n)} names")
def test_a_team_of_hostile_names_is_only_text(names, three_roles):
    plain = read(render_replay(three_roles))
    trace = rename(three_roles, names)
    page = read(render_replay(trace))
    assert same_elements(page.outside, plain.outside)
    check_drawn(page.drawn, trace, names)
    check_svg(page)
    check_policy(page)
    assert data_block(page) == json.loads(json.dumps(replay_data(trace)))
    assert len(page.scripts) == 2


@pytest.mark.parametrize("name", REFUSED_NAMES, ids=ascii)
def test_a_name_that_is_not_text_is_refused_with_an_error(name, one_role):
    """A trace read from files it was not written with (a hand-edited summary.json) may hold
    any string: one that no file may hold is a clear error, not a traceback or a page."""
    with pytest.raises(SpecError) as err:
        render_replay(rename(one_role, all_slots(name)))
    (problem,) = err.value.problems
    assert "U+" in problem.message and name not in problem.message


def test_a_nan_in_the_world_is_an_error_not_a_traceback(one_role):
    trace = copy.deepcopy(one_role)
    trace.world["bounds"][2] = float("nan")
    with pytest.raises(SpecError, match="not a finite number"):
        render_replay(trace)


# --- what the page's own script and template may do -----------------------------------------

TEMPLATES = ROOT / "pushpull" / "templates" / "replay"
SINKS = [
    r"\.innerHTML\b",
    r"\.outerHTML\b",
    r"insertAdjacentHTML",
    r"document\.write",
    r"\beval\s*\(",
    r"\bFunction\s*\(",
    r"set(Timeout|Interval)\s*\(\s*['\"`]",
    r"srcdoc",
    r"createContextualFragment",
    r"DOMParser",
    r"\.setAttribute\s*\(\s*['\"](on|style|href|src)",
    r"\.on[a-z]+\s*=(?!=)",  # handlers as properties (el.onclick = ...): addEventListener
    r"\blocation\b",
    r"\.(src|href|action)\s*=",
    r"querySelector(All)?\([^)\"']*\+",  # a selector built from data
    r"\binsertAdjacentElement|\.html\(",
]


def test_the_script_puts_names_into_the_page_only_as_text():
    js = (TEMPLATES / "replay.js").read_text()
    code = re.sub(r"//[^\n]*", "", js)
    for sink in SINKS:
        assert not re.search(sink, code), sink
    assert "JSON.parse" in code and "textContent" in code


def test_the_template_has_no_handlers_styles_or_unescaped_values():
    t = (TEMPLATES / "replay.html.j2").read_text()
    assert not re.search(r"\son[a-z]+\s*=", t, re.I)
    assert not re.search(r"\sstyle\s*=", t, re.I)
    assert not re.search(r"\|\s*safe|autoescape\s+false|\|\s*tojson", t)


# --- the page in Chromium ---------------------------------------------------------------------

WATCH = """
window.__violations = [];
document.addEventListener("securitypolicyviolation", (e) => window.__violations.push(
  {directive: e.effectiveDirective, sample: e.sample, blocked: e.blockedURI}));
for (const f of ["alert", "confirm", "prompt", "print"]) window[f] = () => { window.__pwned = f; };
"""


@pytest.fixture(scope="module")
def browser(tmp_path_factory):
    from test_replay import Browser, _chromium

    exe = _chromium()
    folder = tmp_path_factory.mktemp("hostile-browser")
    b = Browser(exe, folder / "profile")
    try:
        b.call("Page.addScriptToEvaluateOnNewDocument", session=True, source=WATCH)
        b.folder = folder
        yield b
    finally:
        b.close()


def load(browser, text: str, name: str) -> None:
    path = browser.folder / name
    path.write_text(text, encoding="utf-8")
    with browser._cv:
        browser.events.clear()
    browser.open(path.as_uri())
    browser.js("new Promise((ok) => requestAnimationFrame(() => ok(true)))")


ELEMENTS = """[...document.querySelectorAll('*')].filter((e) => !e.closest('svg'))
  .map((e) => [e.localName, ...[...e.attributes].map((a) => a.name).sort()].join(' '))"""
HANDLERS = """[...document.querySelectorAll('*')].flatMap((e) => [...e.attributes]
  .filter((a) => a.name.startsWith('on') || /^\\s*javascript:/i.test(a.value))
  .map((a) => e.localName + ' ' + a.name))"""
DIAGRAMS = """[...document.querySelectorAll('svg *')].map((e) => e.localName)"""
DRAWN = """[...document.querySelectorAll('.fsa-svg')].map((e) => e.dataset.role)"""


def nothing_ran(browser) -> None:
    assert browser.js("window.__pwned === undefined"), browser.js("String(window.__pwned)")
    assert not [e for e in browser.events if e["method"] == "Page.javascriptDialogOpening"]


def since(trace: Trace, t: int, agent: int) -> int:
    k = t
    while k > 0 and trace.state[k - 1, agent] == trace.state[t, agent]:
        k -= 1
    return k


@pytest.mark.slow
def test_hostile_pages_run_nothing_in_chromium_and_show_the_names_as_text(browser, three_roles):
    plain = render_replay(three_roles)
    load(browser, plain, "plain.html")
    want = browser.js(ELEMENTS)
    assert browser.errors() == [] and browser.js("window.__violations") == []
    for n, names in enumerate([*packed(3), JS_KEYS]):
        trace = rename(three_roles, names)
        load(browser, render_replay(trace), f"hostile{n}.html")
        nothing_ran(browser)
        assert browser.js("window.__violations") == []
        assert browser.errors() == []
        assert all(u.startswith(("file:", "data:", "about:")) for u in browser.requested())
        # The same elements and attributes as the plain page's; none is a handler or a link.
        assert same_elements(browser.js(ELEMENTS), want, "div class data-role hidden")
        check_drawn(browser.js(DRAWN), trace, names)
        assert browser.js(HANDLERS) == []
        assert set(browser.js(DIAGRAMS)) <= set(SVG_ELEMENTS)
        # The page works: a frame on, each robot selected shows its names as text.
        assert browser.js("document.querySelector('h1').textContent") == trace.title
        browser.js("replay.setFrame(6)")
        last = trace.n_steps - 1
        assert browser.js("document.getElementById('step').textContent") == f"step 6 / {last}"
        roles = trace.agent_roles
        states = trace.world["states"]
        for i in range(trace.n_agents):
            browser.js(f"replay.select({i})")
            role, state = roles[i], trace.state_name(6, i)
            assert browser.js(f"replay.state({i})") == state
            assert browser.js("document.getElementById('selected-text').textContent") == (
                f"Robot {i} ({role}): {state}, since step {since(trace, 6, i)}."
            )
            assert (
                browser.js("[...document.querySelectorAll('#fsa li')].map((li) => li.textContent)")
                == states[role]
            )
            lit = browser.js("replay.fsaLit()")
            if browser.js("!document.querySelector('.fsa-svg:not([hidden]) svg')"):
                assert lit is None and {role, *states[role]} & NO_DIAGRAM
            else:
                assert lit["states"][0] == f"state:{state}", (lit, state)
            label = trace.vectors.terms[[t.role for t in trace.vectors.terms].index(role)].label
            assert browser.js(
                "[...document.querySelectorAll('#bars tr')].map((r) => r.dataset.label)"
            ) == [label, "sum"]
            assert browser.js("document.querySelector('#bars td').textContent") == label
        legend = [f"{r} {s}" for r, names in trace.role_states().items() for s in names]
        assert (
            browser.js("[...document.querySelectorAll('#legend span')].map((s) => s.textContent)")
            == legend
        )
        options = browser.js(
            "[...document.querySelectorAll('#agent option')].map((o) => o.textContent)"
        )
        assert options[1:] == [f"{i} · {r}" for i, r in enumerate(roles)]
        # Clicking a state in the diagram finds it by its hostile name.
        for i in range(0, trace.n_agents, 2):
            browser.js(f"replay.select({i}); replay.setFrame(0)")
            target = trace.state_name(trace.n_steps - 1, i)
            found = browser.js(
                "document.getElementById("
                + json.dumps(f"fsa-{roles[i]}-state:{target}")
                + ")?.dispatchEvent(new MouseEvent('click', {bubbles: true})) && replay.state("
                + str(i)
                + ")"
            )
            assert found == target or {roles[i], *states[roles[i]]} & NO_DIAGRAM
        nothing_ran(browser)
        assert browser.errors() == []


def test_html_written_from_strings_is_refused_by_the_page(browser, three_roles):
    load(browser, render_replay(three_roles), "plain.html")
    refused = browser.js(
        """(() => { try { document.body.insertAdjacentHTML("beforeend", "<b id=tt>x</b>");
          return "written"; } catch (e) { return e.name; } })()"""
    )
    assert refused == "TypeError" and browser.js("document.getElementById('tt')") is None


@pytest.fixture
def no_escaping(monkeypatch):
    """A planted bug: the page written with every escaping taken out (autoescape off, names
    pasted into the diagrams and the data block as they are)."""
    import jinja2

    import pushpull.views.replay as replay

    environment = jinja2.Environment

    def careless(**kw):
        return environment(**{**kw, "autoescape": False})

    monkeypatch.setattr(jinja2, "Environment", careless)
    monkeypatch.setattr(replay, "html", str)
    monkeypatch.setattr(replay, "json_for_script", lambda d: json.dumps(d, ensure_ascii=False))


#: What the policy may refuse on a page whose escaping was taken out: scripts, handlers,
#: styles and loads that came from names.
REFUSED_DIRECTIVES = {
    "script-src-elem",
    "script-src-attr",
    "style-src-elem",
    "style-src-attr",
    "img-src",
    "frame-src",
    "base-uri",
    "form-action",
    "object-src",
    "trusted-types-sink",
}


@pytest.mark.slow
def test_without_its_escaping_the_page_still_runs_nothing(browser, three_roles, no_escaping):
    """The policy alone: the injected markup is in the page (the bug is live), and none of it
    runs or loads; the same page without its policy does run it."""
    injected = 0
    raw = 0
    for n, names in enumerate(packed(3)):
        text = render_replay(rename(three_roles, names))
        raw += sum(name in text for name in names.values() if "<" in name)
        if n == 2:  # the control: without the policy, this page's names run
            load(browser, re.sub(r'<meta http-equiv="Content-Security-Policy"[^>]*>', "", text),
                 "careless-no-policy.html")  # fmt: skip
            assert browser.js("window.__pwned") is not None
        load(browser, text, f"careless{n}.html")
        nothing_ran(browser)
        injected += len(browser.js(HANDLERS))
        # mouse over and click every injected element: no handler runs either
        browser.js(
            """for (const e of document.querySelectorAll('[onmouseover], [onerror], [onload]')) {
                 for (const t of ['mouseover', 'error', 'load']) e.dispatchEvent(new Event(t));
               }
               for (const e of document.querySelectorAll('a[href^=javascript], button')) e.click();
            """
        )
        nothing_ran(browser)
        violations = browser.js("window.__violations")
        assert {v["directive"] for v in violations} <= REFUSED_DIRECTIVES, violations
    assert raw >= 20  # the names' markup is in the pages as it is (the bug is live) ...
    assert injected >= 5  # ... with handlers, which without the policy would have run


# --- the commands -----------------------------------------------------------------------------


# Names with a "." are left out: trace.csv cannot be read back with one in a role's name (the
# run folder's writer splits "role.state" at the first dot).
CLI_NAMES = [n for n in [*HOSTILE_NAMES[5:12], "__proto__", "a\nb\tc"] if "." not in n]


@pytest.mark.parametrize("name", CLI_NAMES, ids=ascii)
def test_mission_run_animate_and_trace_animate_write_safe_pages(name, tmp_path):
    """The whole way: hostile names in the YAML files, `mission run --animate run.html`, and
    `trace animate DIR -o run.html` from the run's folder."""
    from pushpull.cli.main import main

    mission, scenario = write_team(tmp_path, 1)
    names = {**all_slots(name), "asm0": name + " assemblage"}
    for f in tmp_path.glob("*.yaml"):  # each token written as a YAML (JSON) quoted string
        text = re.sub(r"\b(scenario|role0|state0a|state0b|region0|label0|desc0|asm0)\b",
                      lambda m: json.dumps(names[m.group(0)]), f.read_text())  # fmt: skip
        f.write_text(text)
    out = io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(out):
        rc = main(["mission", "run", str(mission), "--scenario", str(scenario),
                   "--animate", str(tmp_path / "run.html"), "--out", str(tmp_path / "run"),
                   "--quiet"])  # fmt: skip
        assert rc == 0, out.getvalue()
        rc = main(["trace", "animate", str(tmp_path / "run"), "-o", str(tmp_path / "again.html")])
        assert rc == 0, out.getvalue()
    for page_file in ("run.html", "again.html"):
        page = read((tmp_path / page_file).read_text(encoding="utf-8"))
        check_policy(page)
        check_svg(page)
        assert f"fsa-{name}-state:{name}" in ids(page)
        assert page.text["h1"] == [f"{name}: seed 1, trial 0"]
        assert data_block(page)["world"]["states"] == {name: [name, name + "2"]}
