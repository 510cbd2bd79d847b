"""FSA diagrams: the graph of a mission or team, its layouts and every output format."""

from __future__ import annotations

import itertools
import os
import re
import shutil
import struct
import subprocess
import sys
import tomllib
import xml.etree.ElementTree as ET
from pathlib import Path

import networkx as nx
import pytest
from figures import svg_figure

from pushpull.cli.main import main
from pushpull.spec.compile import compile_team
from pushpull.spec.models import load_mission, load_scenario
from pushpull.views.diagram import (
    Options,
    describe_trigger,
    diagram_bytes,
    draw,
    mission_graph,
    team_graph,
)
from pushpull.views.diagram.geometry import edge_lines
from pushpull.views.diagram.nodes import node_content

MISSIONS = ("mark", "shill", "pusher")
SHILL_LABEL = "pusher: PushToGoal or (no pusher and after 50 steps)"

# a mission with every feature a layout must handle: 12 states, two-way transitions, self-loops,
# long forward and backward edges, two transitions between one pair of states, combinators
BIG = """
role: mark
initial: Idle
assemblages: [{assemblages}]
states:
  Idle: {{assemblage: Hold}}
  Wander: {{assemblage: AnchoredWander}}
  Follow: {{assemblage: FollowShill, urges: true}}
  Push: {{assemblage: PushToGoal, urges: true}}
  Regroup: {{assemblage: AnchoredWander}}
  Return: {{assemblage: GoToGoal}}
  Scout: {{assemblage: AnchoredWander}}
  Guard: {{assemblage: Hold}}
  Escort: {{assemblage: FollowShill}}
  Rest: {{assemblage: Hold}}
  Recover: {{assemblage: AnchoredWander}}
  Finished: {{assemblage: Hold, final: true}}
transitions:
  - {{from: Idle, to: Wander, when: {{after: {{steps: 10}}}}}}
  - {{from: Wander, to: Follow, when: {{urged: {{threshold: 2}}}}}}
  - {{from: Follow, to: Wander, when: {{not: {{urged: {{threshold: 1}}}}}}}}
  - {{from: Follow, to: Push, when: {{in_region: {{region: goal}}}}}}
  - {{from: Push, to: Regroup, when: {{after: {{steps: 100}}}}}}
  - {{from: Regroup, to: Push, when: {{urged: {{threshold: 3}}}}}}
  - {{from: Regroup, to: Regroup, when: {{after: {{steps: 5}}}}}}
  - {{from: Regroup, to: Return, when: {{all_in_region: {{role: mark, region: goal}}}}}}
  - {{from: Return, to: Idle, when: {{in_region: {{region: start}}}}}}
  - {{from: Wander, to: Scout, when: {{after: {{steps: 300}}}}}}
  - {{from: Scout, to: Guard, when: {{role_state: {{role: shill, states: [GoToGoal]}}}}}}
  - {{from: Guard, to: Escort, when: {{urged: {{threshold: 1}}}}}}
  - {{from: Escort, to: Rest, when: {{after: {{steps: 20}}}}}}
  - {{from: Rest, to: Recover, when: {{after: {{steps: 30}}}}}}
  - {{from: Recover, to: Finished, when: {{all_of: [{{in_region: {{region: goal}}}}, {{after: {{steps: 5}}}}]}}}}
  - {{from: Guard, to: Finished, when: {{role_absent: {{role: pusher}}}}}}
  - {{from: Escort, to: Escort, when: {{urged: {{threshold: 4}}}}}}
  - {{from: Rest, to: Scout, when: {{after: {{steps: 99}}}}}}
  - {{from: Rest, to: Scout, when: {{in_region: {{region: start}}}}}}
"""


@pytest.fixture(scope="module")
def paper(request) -> dict[str, nx.DiGraph]:
    root = Path(request.config.rootpath)
    return {m: mission_graph(load_mission(root / f"missions/{m}.yaml")) for m in MISSIONS}


@pytest.fixture(scope="module")
def big(tmp_path_factory, request) -> nx.DiGraph:
    root = Path(request.config.rootpath)
    p = tmp_path_factory.mktemp("big") / "big.yaml"
    p.write_text(BIG.format(assemblages=root / "assemblages"))
    return mission_graph(load_mission(p))


@pytest.fixture(scope="module")
def team(request) -> nx.DiGraph:
    root = Path(request.config.rootpath)
    return team_graph(load_scenario(root / "scenarios/default.yaml"))


def _drawn(g: nx.DiGraph) -> list[tuple[str, str, str]]:
    """(source, target, label) of every transition, as drawn."""
    return sorted(
        (u, v, "\n".join(edge_lines(d["label"])))
        for u, v, d in g.edges(data=True)
        if d.get("kind", "transition") == "transition"
    )


# --- the graph -------------------------------------------------------------------------------
def test_paper_missions_graph_structure(paper):
    mark, shill, pusher = paper["mark"], paper["shill"], paper["pusher"]
    assert list(mark.nodes) == ["AnchoredWander", "FollowShill"]
    assert list(mark.edges(data="label")) == [
        ("AnchoredWander", "FollowShill", "urged >= threshold")
    ]
    assert list(shill.nodes) == ["AnchoredWander", "GoToGoal"]
    assert list(shill.edges(data="label")) == [("AnchoredWander", "GoToGoal", SHILL_LABEL)]
    assert list(pusher.nodes) == ["Pause", "PushToGoal", "Done"]
    assert list(pusher.edges(data="label")) == [
        ("Pause", "PushToGoal", "after 50 steps"),
        ("PushToGoal", "Done", "every mark in goal"),
    ]
    for g, initial, finals in (
        (mark, "AnchoredWander", {"FollowShill"}),
        (shill, "AnchoredWander", {"GoToGoal"}),
        (pusher, "Pause", {"Done"}),
    ):
        assert g.graph["initial"] == initial
        assert {n for n, f in g.nodes(data="final") if f} == finals
        assert [n for n, i in g.nodes(data="initial") if i] == [initial]
    assert [pusher.nodes[n]["assemblage"] for n in pusher] == ["Hold", "PushToGoal", "Hold"]
    assert mark.nodes["AnchoredWander"]["behaviors"] == [
        ("StayNear", 1.0),
        ("AvoidObstacle", 1.0),
        ("Repel(robots)", 1.0),
        ("Wander", 0.75),
    ]
    assert pusher.nodes["Pause"]["behaviors"] == []
    assert [n for n, u in shill.nodes(data="urges") if u] == ["GoToGoal"]
    assert shill.edges["AnchoredWander", "GoToGoal"]["watches"] == [("pusher", "PushToGoal")]


def test_trigger_texts_from_the_parsed_tree(write):
    write("assemblages/hold.yaml", "assemblage: Hold\n")
    cases = {
        "{urged: {threshold: 2}}": "urged >= 2",
        "{urged: {threshold_from: threshold}}": "urged >= threshold",
        "{role_state: {role: pusher, states: [PushToGoal, Pause]}}": "pusher: PushToGoal | Pause",
        "{role_absent: {role: pusher}}": "no pusher",
        "{after: {steps: 50}}": "after 50 steps",
        "{in_region: {region: goal}}": "in goal",
        "{all_in_region: {role: mark, region: goal}}": "every mark in goal",
        "{not: {in_region: {region: start}}}": "not (in start)",
        "{all_of: [{role_absent: {role: pusher}}, {after: {steps: 50}}]}": (
            "no pusher and after 50 steps"
        ),
        "{any_of: [{after: {steps: 5}}, {all_of: [{in_region: {region: goal}}, "
        "{not: {urged: {threshold: 1}}}]}]}": "after 5 steps or (in goal and not (urged >= 1))",
    }
    for i, (when, text) in enumerate(cases.items()):
        p = write(
            f"missions/m{i}.yaml",
            f"""
            role: mark
            initial: A
            states: {{A: {{assemblage: Hold}}, B: {{assemblage: Hold, final: true}}}}
            transitions: [{{from: A, to: B, when: {when}}}]
            """,
        )
        m = load_mission(p)
        assert describe_trigger(m.triggers[0]) == text


def test_parsed_labels_match_the_compiled_triggers(root, paper):
    team = compile_team(load_scenario(root / "scenarios/default.yaml"))
    for role in team.roles:
        g = paper[role.name]
        for t in role.transitions:
            u, v = team.state_names[t.source], team.state_names[t.target]
            label = g.edges[u.split(".")[1], v.split(".")[1]]["label"]
            assert label == t.trigger.describe()


def test_parallel_transitions_share_an_edge_and_show_priorities(big):
    rest = big.edges["Rest", "Scout"]
    assert rest["triggers"] == ["after 99 steps", "in start"]
    assert rest["priorities"] == [2, 3]
    assert rest["label"] == "(2) after 99 steps\n(3) in start"
    assert big.edges["Rest", "Recover"]["label"] == "(1) after 30 steps"
    assert big.edges["Idle", "Wander"]["label"] == "after 10 steps"  # only way out: no number
    assert big.has_edge("Regroup", "Regroup")


def test_team_graph_links_roles(team):
    assert team.graph["roles"] == ["mark", "shill", "pusher"]
    assert team.graph["initial"] == {
        "mark": "mark.AnchoredWander",
        "shill": "shill.AnchoredWander",
        "pusher": "pusher.Pause",
    }
    assert len(team) == 7
    watch = [(u, v, d) for u, v, d in team.edges(data=True) if d["kind"] == "watch"]
    assert watch == [
        (
            "pusher.PushToGoal",
            "shill.AnchoredWander",
            {
                "kind": "watch",
                "transitions": [("shill.AnchoredWander", "shill.GoToGoal")],
            },
        )
    ]
    assert team.edges["shill.AnchoredWander", "shill.GoToGoal"]["label"] == SHILL_LABEL


def test_mission_graph_method_is_the_full_graph(root):
    m = load_mission(root / "missions/pusher.yaml")
    g = m.graph()
    assert g.edges["Pause", "PushToGoal"]["label"] == "after 50 steps"
    assert g.nodes["Pause"]["assemblage"] == "Hold"


# --- layout quality ----------------------------------------------------------------------------
@pytest.mark.parametrize(
    "options",
    [
        Options(),
        Options(direction="TB"),
        Options(layout="circular"),
        Options(detail=True),
        Options(detail=True, direction="TB"),
        Options(detail=True, layout="circular"),
        Options(shape="circle"),
    ],
    ids=lambda o: f"{o.layout}-{o.direction}-{'detail' if o.detail else o.shape}",
)
def test_nothing_overlaps(paper, big, options):
    for name, g in [*paper.items(), ("big", big)]:
        d = draw(g, options)
        assert d.problems() == [], name
        assert len(d.nodes) == len(g)


def test_overlap_check_sees_overlaps(paper):
    d = draw(paper["pusher"])
    lab = next(e.label for e in d.edges if e.label is not None)
    n = d.nodes["Done"]
    lab.x, lab.y = n.x, n.y
    assert any("overlaps state Done" in p for p in d.problems())


def test_two_way_transitions_are_two_curves_and_loops_are_visible(big):
    for options in (Options(), Options(layout="circular")):
        d = draw(big, options)
        there = next(e for e in d.edges if (e.source, e.target) == ("Wander", "Follow"))
        back = next(e for e in d.edges if (e.source, e.target) == ("Follow", "Wander"))
        far = min(
            min(abs(p[0] - q[0]) + abs(p[1] - q[1]) for q in back.points())
            for p in there.points()[10:-10]
        )
        assert far > 4.0  # points apart: two curves, not one line drawn twice
        loop = next(e for e in d.edges if e.loop and e.source == "Regroup")
        xs = [p[0] for p in loop.points()]
        ys = [p[1] for p in loop.points()]
        assert max(xs) - min(xs) > 10 and max(ys) - min(ys) > 10
        node = d.nodes["Regroup"]
        assert sum(not node.contains(p) for p in loop.points()) > len(xs) / 2


def test_team_view_draws_roles_apart_and_links_them(team):
    for options in (Options(), Options(direction="LR"), Options(layout="circular")):
        d = draw(team, options)
        assert d.problems() == []
        assert [p.title.lines for p in d.panels] == [["mark"], ["shill"], ["pusher"]]
        for a, b in zip(d.panels, d.panels[1:], strict=False):
            _, ay0, ax1, _ = a.rect
            bx0, _, _, by1 = b.rect
            assert ax1 < bx0 or by1 < ay0  # side by side, or stacked
        for n in d.nodes.values():
            panel = d.panels[team.graph["roles"].index(team.nodes[n.id]["role"])]
            x0, y0, x1, y1 = panel.rect
            assert x0 < n.rect[0] and n.rect[2] < x1 and y0 < n.rect[1] and n.rect[3] < y1
        (link,) = [e for e in d.edges if e.kind == "watch"]
        assert (link.source, link.target) == ("shill.AnchoredWander", "pusher.PushToGoal")
        assert link.to_label == "shill.AnchoredWander->shill.GoToGoal"


# --- formats -----------------------------------------------------------------------------------
def _svg_texts(data: bytes) -> list[str]:
    tree = ET.fromstring(data)
    return [t.text or "" for t in tree.iter("{http://www.w3.org/2000/svg}text")]


@pytest.mark.parametrize("detail", [False, True])
def test_svg_is_xml_naming_every_state_and_label(paper, detail):
    for g in paper.values():
        data, _ = diagram_bytes(g, "svg", Options(detail=detail))
        texts = _svg_texts(data)
        root = ET.fromstring(data)
        assert root.tag == "{http://www.w3.org/2000/svg}svg"
        assert not list(root.iter("{http://www.w3.org/2000/svg}image"))  # vector only
        for n, attrs in g.nodes(data=True):
            assert n in texts
            if detail:
                for label, gain in node_content(attrs, Options(detail=True).style())[0]:
                    assert label in texts and gain in texts
        for _, _, label in _drawn(g):
            for line in label.split("\n"):
                assert line in texts


def test_svg_grayscale_uses_no_colour(paper):
    data, _ = diagram_bytes(paper["shill"], "svg", Options(grayscale=True))
    colours = set(re.findall(r"#([0-9a-fA-F]{6})\b", data.decode()))
    assert colours
    assert all(c[0:2] == c[2:4] == c[4:6] for c in colours), colours
    data, _ = diagram_bytes(paper["shill"], "svg", Options())
    colours = set(re.findall(r"#([0-9a-fA-F]{6})\b", data.decode()))
    assert any(c[0:2] != c[4:6] for c in colours)


def test_pdf_is_vector_with_embedded_truetype_fonts(paper):
    data, d = diagram_bytes(paper["mark"], "pdf", Options(title="The mark"))
    assert data.startswith(b"%PDF")
    assert b"/FontFile2" in data  # TrueType (Type 42), not Type 3
    assert b"/Type3" not in data
    assert b"/Subtype /Image" not in data
    assert d is not None and d.title is not None


def test_png_size_follows_the_drawing(paper):
    data, d = diagram_bytes(paper["pusher"], "png", Options(dpi=144))
    assert data[:8] == b"\x89PNG\r\n\x1a\n"
    w, h = struct.unpack(">II", data[16:24])
    x0, y0, x1, y1 = d.bounds()
    assert abs(w - (x1 - x0) * 2) <= 2 and abs(h - (y1 - y0) * 2) <= 2


_DOT_TOKEN = re.compile(
    r'\s*(?:(//[^\n]*|/\*.*?\*/)|("(?:[^"\\]|\\.)*")|(->)|([{}\[\];,=])|([A-Za-z_0-9.]+))', re.S
)


def read_dot(text: str) -> nx.DiGraph:
    """A small reader for the DOT that pushpull writes: digraph, subgraphs, attribute lists."""
    tokens = []
    pos = 0
    text = text.strip()
    while pos < len(text):
        m = _DOT_TOKEN.match(text, pos)
        assert m, f"cannot read DOT at: {text[pos : pos + 30]!r}"
        pos = m.end()
        if m.group(1):
            continue
        tok = m.group(2) or m.group(3) or m.group(4) or m.group(5)
        if m.group(2):
            tok = (
                "str",
                re.sub(r"\\(.)", lambda x: "\n" if x.group(1) == "n" else x.group(1), tok[1:-1]),
            )
        tokens.append(tok)
    g = nx.DiGraph()
    it = iter(tokens)
    look: list = []

    def nxt():
        return look.pop() if look else next(it)

    def value(tok):
        return tok[1] if isinstance(tok, tuple) else tok

    def attrs():
        out = {}
        tok = nxt()
        if tok != "[":
            look.append(tok)
            return out
        while (tok := nxt()) != "]":
            if tok == ",":
                continue
            assert nxt() == "="
            out[value(tok)] = value(nxt())
        return out

    def body(cluster):
        assert nxt() == "{"
        while (tok := nxt()) != "}":
            if tok == ";":
                continue
            if tok in ("graph", "node", "edge"):
                attrs()
                continue
            if tok == "subgraph":
                name = value(nxt())
                body(name)
                continue
            first = value(tok)
            tok = nxt()
            if tok == "=":
                nxt()
                continue
            chain = [first]
            while tok == "->":
                chain.append(value(nxt()))
                tok = nxt()
            look.append(tok)
            a = attrs()
            if len(chain) == 1:
                g.add_node(first, cluster=cluster, **a)
            else:
                for u, v in itertools.pairwise(chain):
                    g.add_edge(u, v, **a)

    assert nxt() == "digraph"
    g.graph["name"] = value(nxt())
    body(None)
    return g


def test_dot_reads_back_with_the_same_nodes_and_edges(paper, big):
    for g in [*paper.values(), big]:
        data, _ = diagram_bytes(g, "dot", Options())
        back = read_dot(data.decode())
        assert back.nodes["__start"]["shape"] == "none"
        assert list(back.successors("__start")) == [g.graph["initial"]]
        back.remove_node("__start")
        assert set(back.nodes) == set(g.nodes)
        assert sorted((u, v, d["label"]) for u, v, d in back.edges(data=True)) == _drawn(g)
        finals = {n for n, d in back.nodes(data=True) if d.get("peripheries") == "2"}
        assert finals == {n for n, f in g.nodes(data="final") if f}


def test_dot_of_a_team_has_a_cluster_per_role_and_the_links(team):
    data, _ = diagram_bytes(team, "dot", Options(detail=True))
    back = read_dot(data.decode())
    starts = [n for n in back if n.startswith("__start")]
    assert sorted(starts) == ["__start.mark", "__start.pusher", "__start.shill"]
    back.remove_nodes_from(starts)
    assert set(back.nodes) == set(team.nodes)
    assert {back.nodes[n]["cluster"] for n in back} == {
        "cluster_mark",
        "cluster_shill",
        "cluster_pusher",
    }
    dashed = [(u, v) for u, v, d in back.edges(data=True) if d.get("style") == "dashed"]
    assert dashed == [("shill.AnchoredWander", "pusher.PushToGoal")]  # to the watched state
    assert "Pursue × 1" in back.nodes["pusher.PushToGoal"]["label"]


def test_tikz_has_every_state_and_transition(paper, big):
    for g in [*paper.values(), big]:
        for options in (Options(), Options(detail=True)):
            text, _ = diagram_bytes(g, "tex", options)
            tex = text.decode()
            assert tex.count("\\begin{tikzpicture}") == 1 and tex.rstrip().endswith(
                "\\end{tikzpicture}"
            )
            assert _balanced(tex)
            states = re.findall(r"\\node\[state, ([^\]]*)\] \((s\d+)\) at", tex)
            assert len(states) == len(g)
            assert sum("initial" in opts for opts, _ in states) == 1
            assert sum("accepting" in opts for opts, _ in states) == sum(
                1 for _, f in g.nodes(data="final") if f
            )
            for n in g:
                assert _tex(n) in tex
            assert tex.count("\\path[pp edge]") == g.number_of_edges()
            for _, _, label in _drawn(g):
                assert _tex(label).replace("\n", "\\\\") in tex


def test_tikz_of_a_team_draws_panels_and_the_link(team):
    tex = diagram_bytes(team, "tex", Options())[0].decode()
    assert tex.count("rectangle") == 3
    assert tex.count("\\path[pp watch]") == 1
    for role in ("mark", "shill", "pusher"):
        assert f"{{{role}}};" in tex


@pytest.mark.skipif(shutil.which("pdflatex") is None, reason="needs pdflatex")
def test_tikz_compiles(paper, team, tmp_path):
    files = []
    for name, g in [*paper.items(), ("team", team)]:
        (tmp_path / f"{name}.tex").write_bytes(diagram_bytes(g, "tex", Options(detail=True))[0])
        files.append(f"\\input{{{name}.tex}}\\par")
    (tmp_path / "doc.tex").write_text(
        "\\documentclass{article}\\usepackage{tikz}"
        "\\usetikzlibrary{automata, arrows.meta, shapes.geometric}"
        "\\begin{document}" + "\n".join(files) + "\\end{document}\n"
    )
    r = subprocess.run(
        ["pdflatex", "-interaction=nonstopmode", "-halt-on-error", "doc.tex"],
        cwd=tmp_path,
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert r.returncode == 0, r.stdout[-2000:]


def _tex(text: str) -> str:
    from pushpull.views.diagram.formats import tex

    return tex(text)


def _balanced(text: str) -> bool:
    """Braces balance, outside comments and escapes (\\{ is a brace; \\\\{ opens a group)."""
    depth = 0
    for line in text.splitlines():
        i = 0
        while i < len(line):
            ch = line[i]
            if ch == "\\":
                i += 2
                continue
            if ch == "%":
                break
            depth += (ch == "{") - (ch == "}")
            if depth < 0:
                return False
            i += 1
    return depth == 0


def test_mermaid_has_every_state_and_transition(paper, big):
    from pushpull.views.diagram.formats import mermaid_text

    for g in [*paper.values(), big]:
        text = diagram_bytes(g, "mmd", Options(detail=True))[0].decode()
        lines = [ln.strip() for ln in text.splitlines()]
        assert "stateDiagram-v2" in lines and "direction LR" in lines
        assert f"[*] --> {g.graph['initial']}" in lines
        for n, final in g.nodes(data="final"):
            assert (f"{n} --> [*]" in lines) == bool(final)
        for u, v, label in _drawn(g):
            shown = "<br>".join(mermaid_text(x) for x in label.split("\n"))
            assert f"{u} --> {v} : {shown}" in lines
        for n, attrs in g.nodes(data=True):
            assert f'state "{n}" as {n}' in lines  # so that descriptions do not replace it
            for label, gain in node_content(attrs, Options(detail=True).style())[0]:
                assert f"{n} : {mermaid_text(label)} × {gain}" in lines


def test_mermaid_of_a_team_nests_roles_and_notes_the_link(team):
    text = diagram_bytes(team, "mmd", Options(title="Team"))[0].decode()
    assert text.startswith('---\ntitle: "Team"\n---\n')
    for role in ("mark", "shill", "pusher"):
        assert f'state "{role}" as role_{role} {{' in text
    assert 'state "AnchoredWander" as shill_AnchoredWander' in text
    assert "shill_AnchoredWander --> shill_GoToGoal : pusher#58; PushToGoal<br>" in text
    assert "note right of role_shill" in text
    assert "AnchoredWander → GoToGoal watches pusher in PushToGoal" in text


# --- the command line --------------------------------------------------------------------------
def test_cli_writes_every_format(root, tmp_path, capsys):
    for ext in ("svg", "pdf", "png", "dot", "tex", "mmd"):
        out = tmp_path / f"mark.{ext}"
        assert main(["mission", "diagram", str(root / "missions/mark.yaml"), "-o", str(out)]) == 0
        assert out.stat().st_size > 100
    out = tmp_path / "sub" / "team.svg"
    assert main(["scenario", "diagram", str(root / "scenarios/default.yaml"), "-o", str(out)]) == 0
    texts = _svg_texts(out.read_bytes())
    assert {"mark", "shill", "pusher", "PushToGoal"} <= set(texts)
    assert "wrote" in capsys.readouterr().out


def test_cli_checks_against_a_scenario(root, tmp_path, write, capsys):
    out = tmp_path / "shill.svg"
    args = ["mission", "diagram", str(root / "missions/shill.yaml"), "-o", str(out)]
    assert main([*args, "--scenario", str(root / "scenarios/default.yaml")]) == 0
    assert out.exists()
    # a mission naming a region the scenario lacks draws alone but not against the scenario
    bad = write(
        "missions/mark.yaml",
        f"""
        role: mark
        initial: A
        assemblages: [{root / "assemblages"}]
        states: {{A: {{assemblage: Hold}}, B: {{assemblage: Hold, final: true}}}}
        transitions: [{{from: A, to: B, when: {{in_region: {{region: nowhere}}}}}}]
        """,
    )
    out2 = tmp_path / "bad.svg"
    assert main(["mission", "diagram", str(bad), "-o", str(out2)]) == 0
    out2.unlink()
    code = main(
        [
            "mission",
            "diagram",
            str(bad),
            "-o",
            str(out2),
            "--scenario",
            str(root / "scenarios/default.yaml"),
        ]
    )
    assert code == 2
    assert "no region 'nowhere'" in capsys.readouterr().err
    assert not out2.exists()


def test_cli_bad_mission_gives_the_located_error_and_no_file(write, root, tmp_path, capsys):
    bad = write(
        "missions/bad.yaml",
        f"""
        role: mark
        initial: A
        assemblages: [{root / "assemblages"}]
        states:
          A: {{assemblage: Hold}}
          B: {{assemblage: Hodl, final: true}}
        transitions:
          - {{from: A, to: B, when: {{after: {{stepz: 3}}}}}}
        """,
    )
    for ext in ("svg", "dot", "mmd", "tex"):
        out = tmp_path / f"bad.{ext}"
        assert main(["mission", "diagram", str(bad), "-o", str(out)]) == 2
        err = capsys.readouterr().err
        assert re.search(r"bad\.yaml:6:\d+: error: unknown assemblage 'Hodl'", err), err
        assert re.search(r"bad\.yaml:8:\d+: error: unknown field 'stepz'", err), err
        assert "Traceback" not in err
        assert not out.exists()
        assert not list(tmp_path.glob(f".bad.{ext}*"))


def test_cli_rejects_an_unknown_format_and_bad_options(root, tmp_path, capsys):
    mission = str(root / "missions/mark.yaml")
    assert main(["mission", "diagram", mission, "-o", str(tmp_path / "mark.jpg")]) == 2
    err = capsys.readouterr().err
    assert "cannot tell the diagram format from '.jpg'" in err and ".svg" in err
    assert not (tmp_path / "mark.jpg").exists()
    assert main(["mission", "diagram", mission, "-o", str(tmp_path / "m.svg"), "--dpi", "0"]) == 2
    assert "--dpi" in capsys.readouterr().err
    out = tmp_path / "m.pdf"
    assert main(["mission", "diagram", mission, "-o", str(out), "--font", "NoSuchFace"]) == 2
    assert "no font family 'NoSuchFace' is installed" in capsys.readouterr().err
    assert not out.exists()
    assert main(["mission", "diagram", mission, "-o", str(out), "--font", "DejaVu Serif"]) == 0
    assert b"DejaVuSerif" in out.read_bytes()


# --- docs --------------------------------------------------------------------------------------
def _docs_commands(root: Path) -> list[list[str]]:
    """The pushpull commands in the generating block of docs/diagrams.md, one per output."""
    text = (root / "docs/diagrams.md").read_text()
    block = re.search(r"<!-- generate -->\s*```sh\n(.*?)```", text, re.S)
    assert block, "docs/diagrams.md lacks its generating command block"
    cmds = []
    for line in block.group(1).splitlines():
        line = line.strip()
        if line.startswith("pushpull "):
            cmds.append(line.split()[1:])
    return cmds


def test_docs_diagrams_are_up_to_date(root, tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(root)
    cmds = _docs_commands(root)
    outs = [Path(c[c.index("-o") + 1]) for c in cmds]
    for m in MISSIONS:
        assert Path(f"docs/diagrams/{m}.svg") in outs and Path(f"docs/diagrams/{m}.mmd") in outs
    for cmd, out in zip(cmds, outs, strict=True):
        assert "--force" in cmd, f"{cmd}: the files exist, so regenerating them needs --force"
        fresh = tmp_path / out.name
        cmd = [*cmd]
        cmd[cmd.index("-o") + 1] = str(fresh)
        assert main(cmd) == 0, cmd
        if out.suffix == ".svg":  # the same words and the same lines, to 0.1 pt
            assert svg_figure(fresh.read_bytes()) == svg_figure(out.read_bytes()), (
                f"{out} is stale: rerun docs/diagrams.md"
            )
        else:
            assert fresh.read_text() == out.read_text(), f"{out} is stale: rerun docs/diagrams.md"
    capsys.readouterr()
    text = (root / "docs/diagrams.md").read_text()
    for m in MISSIONS:  # the Mermaid blocks shown on the page are the files
        body = (root / f"docs/diagrams/{m}.mmd").read_text()
        assert f"```mermaid\n{body}```" in text, m


def test_templates_ship_as_package_data(root):
    conf = tomllib.loads((root / "pyproject.toml").read_text())
    patterns = conf["tool"]["setuptools"]["package-data"]["pushpull"]
    import fnmatch

    for t in (root / "pushpull/templates/diagram").iterdir():
        rel = t.relative_to(root / "pushpull").as_posix()
        assert any(fnmatch.fnmatch(rel, p) for p in patterns), rel


def test_drawings_do_not_depend_on_hash_order(root):
    """Same files, same figure: the layout may not iterate over sets of names."""
    code = (
        "from pushpull.views.diagram import draw, team_graph\n"
        "from pushpull.spec.models import load_scenario\n"
        "d = draw(team_graph(load_scenario('scenarios/default.yaml')))\n"
        "print([(n, round(s.x, 3), round(s.y, 3)) for n, s in d.nodes.items()])\n"
        "print([[tuple(round(c, 3) for p in s for c in p) for s in e.segs] for e in d.edges])\n"
    )
    outs = []
    for seed in ("1", "2"):
        r = subprocess.run(
            [sys.executable, "-c", code],
            cwd=root,
            capture_output=True,
            text=True,
            env={**os.environ, "PYTHONHASHSEED": seed},
            timeout=120,
        )
        assert r.returncode == 0, r.stderr
        outs.append(r.stdout)
    assert outs[0] == outs[1]


ODD = """
role: mark
initial: "Wait & see"
assemblages: [{assemblages}]
states:
  "Wait & see": {{assemblage: Hold}}
  "go_to #1 {{x}}": {{assemblage: GoToGoal}}
  "end": {{assemblage: Hold}}
  'say "hi"; 50% \\ <ok>': {{assemblage: Hold, final: true}}
transitions:
  - {{from: "Wait & see", to: "go_to #1 {{x}}", when: {{after: {{steps: 3}}}}}}
  - {{from: "go_to #1 {{x}}", to: "end", when: {{after: {{steps: 3}}}}}}
  - {{from: "end", to: 'say "hi"; 50% \\ <ok>', when: {{after: {{steps: 3}}}}}}
  - {{from: "end", to: "end", when: {{in_region: {{region: goal}}}}}}
"""


def test_state_names_that_need_escaping(write, root, tmp_path):
    p = write("missions/odd.yaml", ODD.format(assemblages=root / "assemblages"))
    g = mission_graph(load_mission(p))
    assert 'say "hi"; 50% \\ <ok>' in g
    back = read_dot(diagram_bytes(g, "dot", Options())[0].decode())
    back.remove_node("__start")
    assert set(back.nodes) == set(g.nodes)
    mmd = diagram_bytes(g, "mmd", Options())[0].decode()
    assert 'state "go_to #35;1 #123;x#125;" as s1' in mmd
    assert 'state "say #34;hi#34;#59; 50#37; #92; #60;ok#62;" as s3' in mmd
    assert "s2 --> s2 : (2) in goal" in mmd  # 'end' is a Mermaid keyword: not an id
    for line in mmd.splitlines():
        m = re.match(r"\s*(\S+) --> (\S+)", line)
        if m:
            for part in m.groups():
                assert part == "[*]" or re.fullmatch(r"[A-Za-z][A-Za-z0-9_]*", part), line
    tex = diagram_bytes(g, "tex", Options())[0].decode()
    assert "{Wait \\& see" in tex and "go\\_to \\#1 \\{x\\}" in tex
    assert (
        "say \\textquotedbl{}hi\\textquotedbl{}; 50\\% \\textbackslash{} \\textless{}ok\\textgreater{}"
        in tex
    )
    assert _balanced(tex)
    assert _svg_texts(diagram_bytes(g, "svg", Options())[0]).count("end") == 1


def test_a_single_state_mission_is_drawn(write, root):
    p = write(
        "missions/one.yaml",
        f"""
        role: mark
        initial: Only
        assemblages: [{root / "assemblages"}]
        states: {{Only: {{assemblage: Hold, final: true}}}}
        """,
    )
    g = mission_graph(load_mission(p))
    for options in (Options(), Options(direction="TB"), Options(layout="circular")):
        d = draw(g, options)
        assert d.problems() == [] and list(d.nodes) == ["Only"]
        assert [e.kind for e in d.edges] == ["initial"]
    assert "[*] --> Only" in diagram_bytes(g, "mmd", Options())[0].decode()


def _by_id(data: bytes) -> dict[str, ET.Element]:
    tree = ET.fromstring(data)
    return {g.get("id"): g for g in tree.iter("{http://www.w3.org/2000/svg}g") if g.get("id")}


def _fill_of(group: ET.Element) -> str:
    path = next(group.iter("{http://www.w3.org/2000/svg}path"))
    return re.search(r"fill:\s*(#[0-9a-f]{6})", path.get("style", "")).group(1)


def test_svg_names_states_and_edges_and_colors_fills_them_as_robots(team, paper):
    from pushpull.views.style import default_style

    plain = _by_id(diagram_bytes(paper["mark"], "svg", Options())[0])
    assert {"state:AnchoredWander", "state:FollowShill", "state:FollowShill:inner"} <= set(plain)
    assert "transition:AnchoredWander:FollowShill" in plain
    assert _fill_of(plain["state:FollowShill"]) == "#eaf1fb"  # the diagram's own fill
    colored = _by_id(diagram_bytes(team, "svg", Options(colors=True))[0])
    palette = default_style().palette(
        {
            r: [team.nodes[n]["state"] for n in team if team.nodes[n]["role"] == r]
            for r in ("mark", "shill", "pusher")
        }
    )
    for n in team:
        role, state = team.nodes[n]["role"], team.nodes[n]["state"]
        assert _fill_of(colored[f"state:{n}"]) == palette[role][state], n
    assert "transition:pusher.Pause:pusher.PushToGoal" in colored
    gray = _by_id(diagram_bytes(team, "svg", Options(colors=True, grayscale=True))[0])
    assert _fill_of(gray["state:mark.FollowShill"]) == "#ffffff"


def test_diagram_colors_option(tmp_path, capsys, root):
    out = tmp_path / "team.svg"
    assert (
        main(
            [
                "scenario",
                "diagram",
                str(root / "scenarios/default.yaml"),
                "--colors",
                "-o",
                str(out),
            ]
        )
        == 0
    )
    assert _fill_of(_by_id(out.read_bytes())["state:mark.FollowShill"]) == "#2ca02c"
    style = tmp_path / "style.yaml"
    style.write_text('roles: {mark: "#ff0000"}\n')
    args = ["scenario", "diagram", str(root / "scenarios/default.yaml"), "-o", str(out)]
    assert main([*args, "--colors", "--style", str(style), "--force"]) == 0
    assert _fill_of(_by_id(out.read_bytes())["state:mark.FollowShill"]) == "#ff0000"
    assert main([*args, "--style", str(style)]) == 2
    assert "add --colors" in capsys.readouterr().err


def test_the_label_checker_catches_a_label_beside_another_line():
    from pushpull.views.diagram.geometry import Drawing, EdgeShape, Label, Style, line_seg

    def edge(u, v, y, label_y):
        lab = Label(["x"], 10.0, 4.0, 8.0)
        lab.x, lab.y = 50.0, label_y
        return EdgeShape(u, v, [line_seg((0.0, y), (100.0, y))], lab)

    # Two parallel lines 20 pt apart; the first one's label sits 3 pt from the second.
    style = Style()
    ok = Drawing({}, [edge("a", "b", 0.0, 5.0), edge("c", "d", 20.0, 25.0)], style)
    assert ok._misplaced_labels() == []
    wrong = Drawing({}, [edge("a", "b", 0.0, 15.0), edge("c", "d", 20.0, 25.0)], style)
    assert wrong._misplaced_labels() == ["the label of a->b lies nearer the line c->d than its own"]


def test_nested_missions_are_drawn_with_a_frame_around_the_sub_mission(root, tmp_path):
    from pushpull.views.diagram import write_diagram

    g = mission_graph(load_mission(root / "missions/gallery/patrol_sentry.yaml"))
    assert g.nodes["Patrol"]["runs"] == "patrol.yaml"
    assert {n for n, c in g.nodes(data="cluster") if c == "Patrol"} == {
        "Patrol/Go_a",
        "Patrol/Go_b",
    }
    assert g.edges["Patrol", "Patrol/Go_a"]["kind"] == "enter"
    # the exit state is drawn as the parent state it leads to
    assert g.edges["Patrol/Go_b", "Guard"]["label"] == "(2) >= 3 mark in goal"
    d = draw(g)
    assert [c.title.lines for c in d.clusters] == [["patrol.yaml"]]
    x0, y0, x1, y1 = d.clusters[0].rect
    for n in ("Patrol/Go_a", "Patrol/Go_b"):
        r = d.nodes[n].rect
        assert x0 < r[0] and r[2] < x1 and y0 < r[1] and r[3] < y1
    assert d.problems() == []
    for fmt in ("svg", "tex", "dot", "mmd"):
        write_diagram(g, tmp_path / f"p.{fmt}")
    assert 'subgraph "cluster_Patrol"' in (tmp_path / "p.dot").read_text()
    assert "dash pattern" in (tmp_path / "p.tex").read_text()
    svg = (tmp_path / "p.svg").read_text()
    assert "patrol.yaml" in svg and "<text" in svg  # real, searchable text


def test_a_frame_counts_states_that_are_not_its_own(root):
    g = mission_graph(load_mission(root / "missions/gallery/patrol_sentry.yaml"))
    d = draw(g)
    d.members[0] = ["Patrol/Go_a"]  # as if Go_b were an outsider
    assert "state Patrol/Go_b lies in the frame of patrol.yaml" in d.problems()


def test_team_view_levels_states_across_panels_and_sizes_panels_to_content(team):
    d = draw(team)
    ys = {n: round(s.y, 6) for n, s in d.nodes.items()}
    # the first states and the states one transition further are level across the roles
    assert ys["mark.AnchoredWander"] == ys["shill.AnchoredWander"] == ys["pusher.Pause"]
    assert ys["mark.FollowShill"] == ys["shill.GoToGoal"] == ys["pusher.PushToGoal"]
    heights = {p.title.lines[0]: p.rect[3] - p.rect[1] for p in d.panels}
    assert heights["mark"] < heights["pusher"]  # the pusher has one rank more
    tops = {p.rect[3] for p in d.panels}
    assert len(tops) == 1
    assert d.problems() == []


TWO_DEEP = {
    "still.yaml": "assemblage: Still\nbehaviors: []\n",
    "outer.yaml": """
        role: mark
        initial: Start
        assemblages: [still.yaml]
        states:
          Start: {assemblage: Still}
          Mid: {mission: mid.yaml, exits: {Quit: Finish}}
          Finish: {assemblage: Still, final: true}
        transitions:
          - {from: Start, to: Mid, when: {after: {steps: 2}}}
          - {from: Mid, to: Start, when: {after: {steps: 50}}}
        """,
    "mid.yaml": """
        assemblages: [still.yaml]
        initial: A
        states:
          A: {assemblage: Still}
          Deep: {mission: inner.yaml, exits: {Back: A}}
          Quit: {assemblage: Still, final: true}
        transitions:
          - {from: A, to: Deep, when: {after: {steps: 3}}}
          - {from: A, to: Quit, when: {after: {steps: 9}}}
        """,
    "inner.yaml": """
        assemblages: [still.yaml]
        initial: X
        states:
          X: {assemblage: Still}
          Y: {assemblage: Still}
          Back: {assemblage: Still, final: true}
        transitions:
          - {from: X, to: Y, when: {after: {steps: 1}}}
          - {from: Y, to: Back, when: {after: {steps: 4}}}
        """,
}


def _mermaid_blocks(text: str) -> tuple[dict[str, str], list[tuple[str, str, str]]]:
    """Where Mermaid puts each state (its composite block, "" at the top) and every transition
    with the block it is written in, read from the text as Mermaid's parser reads it: a state
    belongs to the last composite block that names it."""
    parent: dict[str, str] = {}
    edges = []
    stack = [""]
    for line in text.splitlines():
        s = line.strip()
        if m := re.fullmatch(r'state "[^"]*" as (\w+) \{', s):
            parent[m.group(1)] = stack[-1]
            stack.append(m.group(1))
        elif s == "}":
            stack.pop()
        elif m := re.fullmatch(r"(\S+) --> (\S+)(?: : .*)?", s):
            edges.append((m.group(1), m.group(2), stack[-1]))
            for x in m.groups():
                if x != "[*]" and stack[-1]:
                    parent[x] = stack[-1]
                elif x != "[*]":  # a mention at the top level moves no state
                    parent.setdefault(x, "")
        elif m := re.fullmatch(r'state "[^"]*" as (\w+)', s):
            parent[m.group(1)] = stack[-1]
    assert stack == [""], "unbalanced blocks"
    return parent, edges


def test_mermaid_draws_sub_missions_as_composite_states(write, root):
    for name, text in TWO_DEEP.items():
        p = write(name, text)
    g = mission_graph(load_mission(p.parent / "outer.yaml"))
    text = diagram_bytes(g, "mmd", Options())[0].decode()
    parent, edges = _mermaid_blocks(text)
    assert 'state "Mid · mid.yaml" as Mid {' in text
    assert 'state "Deep · inner.yaml" as Mid_Deep {' in text
    assert parent["Mid"] == "" and parent["Mid_A"] == "Mid" and parent["Mid_Deep"] == "Mid"
    assert parent["Mid_Deep_X"] == parent["Mid_Deep_Y"] == "Mid_Deep"
    assert parent["Start"] == parent["Finish"] == ""
    # each block is entered at the sub-mission's initial state, not by an arrow from outside
    assert ("[*]", "Mid_A", "Mid") in edges and ("[*]", "Mid_Deep_X", "Mid_Deep") in edges
    assert not {("Mid", "Mid_A"), ("Mid_Deep", "Mid_Deep_X")} & {e[:2] for e in edges}
    # transitions of the state itself leave the composite; exits cross out of their blocks
    assert ("Mid", "Start", "") in edges and ("Mid_A", "Mid_Deep", "Mid") in edges
    assert ("Mid_Deep_X", "Mid_Deep_Y", "Mid_Deep") in edges
    assert ("Mid_Deep_Y", "Mid_A", "") in edges and ("Mid_A", "Finish", "") in edges
    # every state shown, and each transition once
    assert {u for u, v, _ in edges} | {v for _, v, _ in edges} >= {
        re.sub(r"\W", "_", n) for n in g.nodes
    }
    drawn = [(u, v) for u, v, d in g.edges(data=True) if d["kind"] == "transition"]
    assert len([e for e in edges if "[*]" not in e[:2]]) == len(drawn)
    team = team_graph(load_scenario(root / "scenarios/gallery/patrol.yaml"))
    parent, edges = _mermaid_blocks(diagram_bytes(team, "mmd", Options())[0].decode())
    assert parent["sentry_Patrol"] == "role_sentry"
    assert parent["sentry_Patrol_Go_a"] == parent["sentry_Patrol_Go_b"] == "sentry_Patrol"
    assert parent["sentry_Guard"] == "role_sentry"
    assert ("sentry_Patrol_Go_b", "sentry_Guard", "") in edges
