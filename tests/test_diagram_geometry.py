"""The geometry of drawn diagrams, as a reader sees it: where lines leave and enter states, how
they bend, where long back edges run, where arrows end and how clear labels stand."""

from __future__ import annotations

import math
import re
from pathlib import Path

import networkx as nx
import pytest

from pushpull.spec.models import load_mission, load_scenario
from pushpull.views.diagram import Options, draw, mission_graph, team_graph
from pushpull.views.diagram.geometry import (
    LABEL_MARGIN,
    Drawing,
    EdgeShape,
    Label,
    NodeShape,
    Style,
    _rect_distance,
    line_seg,
)
from pushpull.views.diagram.layout import CLEAR

ROOT = Path(__file__).resolve().parents[1]
MISSIONS = [
    "missions/mark.yaml",
    "missions/shill.yaml",
    "missions/pusher.yaml",
    "missions/gallery/sentry.yaml",
    "missions/gallery/relay.yaml",
    "missions/gallery/pusher_recover.yaml",
    "missions/gallery/patrol_sentry.yaml",
]
SCENARIOS = [
    "scenarios/default.yaml",
    "scenarios/gallery/patrol.yaml",
    "scenarios/gallery/relay.yaml",
    "scenarios/gallery/sentry.yaml",
    "scenarios/gallery/stuck.yaml",
]
LAYERED = [
    Options(),
    Options(direction="TB"),
    Options(detail=True),
    Options(detail=True, direction="TB"),
    Options(shape="circle"),
]
ALL = [*LAYERED, Options(layout="circular"), Options(layout="circular", detail=True)]


@pytest.fixture(scope="module")
def missions(tmp_path_factory) -> dict[str, nx.DiGraph]:
    """The paper's and the gallery's missions, and the 12-state test mission of test_diagram."""
    big = re.search(r'BIG = """(.*?)"""', (ROOT / "tests/test_diagram.py").read_text(), re.S)
    assert big
    p = tmp_path_factory.mktemp("big") / "big.yaml"
    p.write_text(big.group(1).format(assemblages=ROOT / "assemblages"))
    out = {Path(m).stem: mission_graph(load_mission(ROOT / m)) for m in MISSIONS}
    out["big"] = mission_graph(load_mission(p))
    return out


@pytest.fixture(scope="module")
def teams() -> dict[str, nx.DiGraph]:
    return {s: team_graph(load_scenario(ROOT / s)) for s in SCENARIOS}


def _angle(u: tuple[float, float], v: tuple[float, float]) -> float:
    """The angle between two vectors, in degrees."""
    cos = (u[0] * v[0] + u[1] * v[1]) / (math.hypot(*u) * math.hypot(*v))
    return math.degrees(math.acos(max(-1.0, min(1.0, cos))))


def _tangents(e: EdgeShape) -> tuple[tuple[float, float], tuple[float, float]]:
    """The direction of travel where the line starts and where it ends."""
    first = e.segs[0]
    q = next((p for p in first[1:] if math.dist(p, first[0]) > 1e-6), first[3])
    last = e.segs[-1]
    r = next((p for p in reversed(last[:3]) if math.dist(p, last[3]) > 1e-6), last[0])
    return (q[0] - first[0][0], q[1] - first[0][1]), (last[3][0] - r[0], last[3][1] - r[1])


def _off_outline(n: NodeShape, p: tuple[float, float]) -> float:
    """How far a point lies from a state's outline (the outer one of a final state)."""
    return math.dist(p, n.boundary(p[0] - n.x, p[1] - n.y))


def _lines(d: Drawing) -> list[EdgeShape]:
    return [e for e in d.edges if e.kind in ("transition", "enter") and not e.loop]


@pytest.fixture(scope="module")
def drawn(missions, teams) -> list[tuple[str, Drawing, bool, Options]]:
    """(name, drawing, whether its ranks run left to right, options) for each graph in each
    option (team views without --detail), drawn once for all the tests below."""
    out = []
    for o in ALL:
        for name, g in missions.items():
            out.append((f"{name} {o}", draw(g, o), (o.direction or "LR") == "LR", o))
        for name, g in teams.items():
            if not o.detail:
                out.append((f"{name} {o}", draw(g, o), (o.direction or "TB") == "LR", o))
    return out


def _layered(drawn):
    return [(name, d, lr) for name, d, lr, o in drawn if o.layout == "layered"]


# --- leaving and entering states -------------------------------------------------------------
def test_lines_leave_and_enter_states_along_the_ray_from_the_centre(drawn):
    """A line meets a state's outline heading straight out of (or into) the state's centre, so
    no line leaves through a stub that then bends away."""
    for name, d, _, _ in drawn:
        for e in _lines(d):
            a, b = d.nodes[e.source], d.nodes[e.target]
            start, end = e.segs[0][0], e.segs[-1][3]
            out, into = _tangents(e)
            assert _angle(out, (start[0] - a.x, start[1] - a.y)) < 3.0, (name, e.source, e.target)
            assert _angle(into, (b.x - end[0], b.y - end[1])) < 3.0, (name, e.source, e.target)


def _rank_of(lr: bool):
    return (lambda p: p[0]) if lr else (lambda p: -p[1])


def _order_of(lr: bool):
    return (lambda p: p[1]) if lr else (lambda p: p[0])


def _turns_one_way(pts: list[tuple[float, float]]) -> bool:
    """Whether a polyline bends only to the left or only to the right (no S)."""
    signs = set()
    for p, q, r in zip(pts, pts[1:], pts[2:], strict=False):
        u, v = (q[0] - p[0], q[1] - p[1]), (r[0] - q[0], r[1] - q[1])
        norm = math.hypot(*u) * math.hypot(*v)
        if norm < 1e-9:
            continue
        sin = (u[0] * v[1] - u[1] * v[0]) / norm
        if abs(sin) > 2e-3:
            signs.add(sin > 0)
    return len(signs) <= 1


def test_lines_between_neighbouring_ranks_bend_one_way_to_their_label(drawn):
    """From a state to the straight run under its label, and from there to the next state, a
    line between neighbouring ranks curves one way only: no S-bend."""
    for name, d, lr in _layered(drawn):
        rank = _rank_of(lr)
        state_ranks = sorted({round(rank((n.x, n.y)), 3) for n in d.nodes.values()})
        for e in _lines(d):
            if e.label is None or not any(e.label.lines):
                continue
            a, b = d.nodes[e.source], d.nodes[e.target]
            ra, rb = rank((a.x, a.y)), rank((b.x, b.y))
            if any(min(ra, rb) + 1e-3 < r < max(ra, rb) - 1e-3 for r in state_ranks):
                continue  # a long edge: it may change lanes on the way
            r = e.label.rect
            l0, l1 = (r[0], r[2]) if lr else (-r[3], -r[1])
            s = 1 if rb > ra else -1
            pts = e.points(48)
            before = [p for p in pts if s * (rank(p) - (l0 if s > 0 else l1)) < 0]
            after = [p for p in pts if s * (rank(p) - (l1 if s > 0 else l0)) > 0]
            assert _turns_one_way(before), (name, e.source, e.target, "leaving")
            assert _turns_one_way(after), (name, e.source, e.target, "entering")


def _spans(n: NodeShape, lr: bool):
    """A state's extent along the ranks and across them."""
    x0, y0, x1, y1 = n.rect
    return ((x0, x1) if lr else (-y1, -y0)), ((y0, y1) if lr else (x0, x1))


def test_long_back_edges_go_round_the_drawing(drawn):
    """A transition back past a rank of states runs outside every state of the ranks it
    passes, instead of threading between them."""
    seen = 0
    for name, d, lr in _layered(drawn):
        rank, order = _rank_of(lr), _order_of(lr)
        for e in _lines(d):
            a, b = d.nodes[e.source], d.nodes[e.target]
            ra, rb = rank((a.x, a.y)), rank((b.x, b.y))
            if ra <= rb:
                continue
            between = [n for n in d.nodes.values() if rb + 1e-3 < rank((n.x, n.y)) < ra - 1e-3]
            if not between:
                continue
            seen += 1

            spans = [_spans(n, lr) for n in between]
            r0 = min(sp[0][0] for sp in spans)
            r1 = max(sp[0][1] for sp in spans)
            o0 = min(sp[1][0] for sp in spans)
            o1 = max(sp[1][1] for sp in spans)
            for p in e.points(48):
                if r0 <= rank(p) <= r1:
                    assert not o0 <= order(p) <= o1, (name, e.source, e.target, p)
    assert seen >= 10  # the 12-state mission's two long back edges, in every layered option


# --- where arrows end --------------------------------------------------------------------------
def test_every_arrow_ends_on_the_outline_of_its_state(drawn):
    """Transitions, loops, the initial arrow and the cross-role links all put their tips on
    the outline of the state they point to (within 0.5 pt), heading into it."""
    links = 0
    for name, d, _, _ in drawn:
        for e in d.edges:
            n = d.nodes[e.target]
            tip = e.segs[-1][3]
            assert _off_outline(n, tip) <= 0.5, (name, e.kind, e.source, e.target)
            _, into = _tangents(e)
            assert into[0] * (n.x - tip[0]) + into[1] * (n.y - tip[1]) > 0, (name, e.target)
            links += e.kind == "watch"
    assert links >= 2 * 5  # each scenario's link, in every option


def test_a_cross_role_link_runs_from_the_waiting_transition_to_the_watched_state(teams):
    for o in (Options(), Options(direction="LR"), Options(layout="circular")):
        d = draw(teams["scenarios/default.yaml"], o)
        (link,) = [e for e in d.edges if e.kind == "watch"]
        assert (link.source, link.target) == ("shill.AnchoredWander", "pusher.PushToGoal")
        own = next(e for e in d.edges if f"{e.source}->{e.target}" == link.to_label)
        start = link.segs[0][0]
        # it starts at its transition: beside the label, or on the line under it
        assert (
            min(
                _rect_distance(own.label.rect, [start]),
                min(math.dist(start, p) for p in own.points()),
            )
            <= 2.5
        )


# --- labels ------------------------------------------------------------------------------------
def test_every_label_is_clearly_nearer_its_own_line(drawn):
    """No drawing we make leaves a label within LABEL_MARGIN of another line's distance, and
    none has any other problem."""
    for name, d, _, _ in drawn:
        assert d.problems() == [], name


def test_the_label_checker_catches_a_label_about_as_near_another_line():
    def edge(u, v, y, label_y):
        lab = Label(["x"], 50.0, label_y, 10.0, 4.0)
        return EdgeShape(u, v, [line_seg((0.0, y), (100.0, y))], lab)

    style = Style()
    # the label's box is 5 pt from its line and 4 pt from the other: nearer the other
    wrong = Drawing({}, [edge("a", "b", 0.0, 7.0), edge("c", "d", 13.0, 25.0)], style)
    assert wrong._misplaced_labels() == ["the label of a->b lies nearer the line c->d than its own"]
    # 5 pt from its own, 6 pt from the other: too close to tell apart
    tie = Drawing({}, [edge("a", "b", 0.0, 7.0), edge("c", "d", 15.0, 25.0)], style)
    assert tie._misplaced_labels() == ["the label of a->b lies nearer the line c->d than its own"]
    clear = 5.0 + LABEL_MARGIN + 1.0
    ok = Drawing({}, [edge("a", "b", 0.0, 7.0), edge("c", "d", 9.0 + clear, 40.0)], style)
    assert ok._misplaced_labels() == []


def test_the_checker_catches_a_cross_role_link_over_a_label(teams):
    d = draw(teams["scenarios/gallery/relay.yaml"], Options(layout="circular"))
    (link,) = [e for e in d.edges if e.kind == "watch"]
    for k, lab in d.labels():
        if k != link.to_label and not k.startswith("panel"):
            assert _rect_distance(lab.rect, link.points()) >= LABEL_MARGIN, k
    victim = next(e for e in d.edges if e.kind == "transition" and e is not link and e.label)
    mid = link.points()[len(link.points()) // 2]
    victim.label.x, victim.label.y = mid
    key = f"{victim.source}->{victim.target}"
    assert f"line {link.source}->{link.target} crosses the label of {key}" in d.problems()
    # a link that passes a label closer than LABEL_MARGIN counts too
    victim.label.y = mid[1] + victim.label.h / 2 + LABEL_MARGIN / 2
    assert f"line {link.source}->{link.target} crosses the label of {key}" in d.problems()
    assert CLEAR > LABEL_MARGIN / 2


# --- text in SVG ---------------------------------------------------------------------------------
def test_svg_text_is_text_in_the_named_font(missions, teams):
    """SVG keeps every word as a <text> element (selectable, searchable) whose style names the
    font first; no glyph outlines are drawn instead."""
    import xml.etree.ElementTree as ET

    from pushpull.views.diagram import diagram_bytes

    ns = "{http://www.w3.org/2000/svg}"
    for g, o in [
        (missions["patrol_sentry"], Options()),
        (missions["pusher"], Options(detail=True, font="DejaVu Serif")),
        (teams["scenarios/default.yaml"], Options(title="Team")),
    ]:
        data, d = diagram_bytes(g, "svg", o)
        root = ET.fromstring(data)
        texts = list(root.iter(f"{ns}text"))
        words = {t.text for t in texts}
        assert {g.nodes[n]["state"] for n in g} <= words
        for _, lab in d.labels():
            assert set(lab.lines) <= words
        for t in texts:
            family = re.search(r"font-family:\s*([^;]+)", t.get("style", "")).group(1)
            assert family.split(",")[0].strip(" '\"") == o.font
        assert not list(root.iter(f"{ns}use"))  # glyphs drawn as paths would be <use>d
        assert b"glyph" not in data.lower()


def test_circular_team_panels_are_as_tall_as_their_content(teams):
    """Side by side, each circular panel holds its role's figure and the role's name, with no
    room to spare (the layered view levels ranks across panels instead)."""
    from pushpull.views.diagram.layout import PANEL_PAD

    d = draw(teams["scenarios/gallery/relay.yaml"], Options(layout="circular"))
    for panel in d.panels:
        role = panel.title.lines[0]
        inside = [n for n in d.nodes.values() if n.id.startswith(f"{role}.")]
        ids = {n.id for n in inside}
        ys = [y for n in inside for y in (n.rect[1], n.rect[3])]
        for e in d.edges:
            if e.kind != "watch" and e.target in ids:
                ys += [p[1] for p in e.points(8)]
                if e.label is not None:
                    ys += [e.label.rect[1], e.label.rect[3]]
        spare = (panel.rect[3] - panel.rect[1]) - (max(ys) - min(ys))
        assert spare <= 2 * PANEL_PAD + panel.title.h + 2 + 2 * d.margin + 0.5, role


def test_layered_without_lines_places_the_states_and_ranks_of_the_full_drawing(missions):
    """The team view levels its panels by the ranks of a drawing made without lines: the
    states and ranks are those of the full drawing, and no line is routed."""
    from pushpull.views.diagram.layout import layered

    style = Options().style()
    for name, g in missions.items():
        for direction in ("LR", "TB"):
            full = layered(g, style, direction)
            bare = layered(g, style, direction, lines=False)
            assert bare.ranks == full.ranks, name
            assert not bare.edges, name
            assert {n: (s.x, s.y) for n, s in bare.nodes.items()} == {
                n: (s.x, s.y) for n, s in full.nodes.items()
            }, name
