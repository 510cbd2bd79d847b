"""Layouts: a graph and its state outlines in, a `Drawing` (geometry in points) out.

`layered` is a Sugiyama-style layout: cycles are broken by a depth-first search from the initial
state, states are put in ranks by longest path, and every edge gets a label rank of its own
between the two state ranks (as Graphviz does), so labels take room in the layout instead of
being dropped on top of it. A two-way transition thus becomes two chains through the label rank,
drawn as two separate curves, each with its label on its outer side. Self-loops get room beside
their state. The order within ranks minimises crossings (barycentre sweeps and transpositions),
positions along a rank come from a few rounds of weighted least squares under spacing
constraints (exact, by pool-adjacent-violators). A transition back past a rank of states goes
round the drawing, in a lane outside everything in the ranks it passes. Lines leave and enter
states along the ray from the state's centre and run straight under their labels, the turns
between as quadratic curves that bend one way (`_curve`).

`circular` puts the states on a circle (initial state on the left, then clockwise in file order),
draws two-way transitions as two arcs bending apart, self-loops pointing outward, and places each
label at the first free spot along its edge; the circle grows until nothing overlaps.

`team` lays out each role's FSA in a panel of its own, side by side, and draws the cross-role
links (dashed) from the transition that watches a state of another role to that state.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass, field

import networkx as nx

from pushpull.views.diagram.frames import add_frames
from pushpull.views.diagram.geometry import (
    ARROW,
    LABEL_MARGIN,
    Drawing,
    EdgeShape,
    Label,
    NodeShape,
    Panel,
    Pt,
    Seg,
    Style,
    add,
    bezier,
    edge_lines,
    lerp,
    line_seg,
    make_label,
    nearer_line,
    rects_overlap,
    reverse,
    unit,
)
from pushpull.views.diagram.nodes import node_shapes

CLEAR = 3.0  # between a line and its label (pt)
NODESEP = 12.0  # between neighbours in a rank (pt)
LABEL_GAP = 10.0  # between a label's text and the next line in its rank (pt)
PAIR_GAP = 10.0  # between the two lines of a two-way transition, back to back (pt)
RANKSEP = 16.0  # least gap between ranks (pt)
BEND = 0.5  # and more where an edge must cross over: this much of the offset it makes
LOOP = 24.0  # control length of a self-loop (pt)
PANEL_PAD = 8.0  # inside a team panel's frame (pt)
PANEL_GAP = 14.0  # between team panels (pt)


# --- shared pieces ---------------------------------------------------------------------------
def loop_segs(node: NodeShape, angle: float) -> list[Seg]:
    """A self-loop leaving and re-entering `node` around direction `angle` (degrees).

    Its two ends sit on the outline either side of the point the direction meets, about 16 pt
    apart (less on a small state), so the loop stands clear of the state on any outline.
    """
    u = unit(angle)
    perp = (-u[1], u[0])
    tip = node.boundary(*u)
    k = min(8.0, 0.35 * abs(node.w * perp[0] + node.h * perp[1]) / 2 + 2.0)
    delta = 1.0
    while delta < 80.0:
        p = node.boundary(*unit(angle + delta))
        if abs((p[0] - tip[0]) * perp[0] + (p[1] - tip[1]) * perp[1]) >= k:
            break
        delta += 1.0
    p0 = node.boundary(*unit(angle + delta))
    p3 = node.boundary(*unit(angle - delta))
    c1 = add(p0, unit(angle + 38), LOOP)
    c2 = add(p3, unit(angle - 38), LOOP)
    return [(p0, c1, c2, p3)]


def _reach(node: NodeShape, segs: list[Seg], angle: float) -> float:
    """How far the loop reaches from the node's centre along `angle`."""
    u = unit(angle)
    return max(
        (p[0] - node.x) * u[0] + (p[1] - node.y) * u[1]
        for s in segs
        for p in (bezier(s, t / 16) for t in range(17))
    )


def _half_extent(lab: Label, u: Pt) -> float:
    """Half the label's extent along the unit vector u."""
    return abs(u[0]) * lab.w / 2 + abs(u[1]) * lab.h / 2


def place_beyond(lab: Label, node: NodeShape, segs: list[Seg], angle: float) -> None:
    """Put a self-loop's label just past the loop's apex."""
    u = unit(angle)
    d = _reach(node, segs, angle) + CLEAR + _half_extent(lab, u)
    lab.x, lab.y = node.x + u[0] * d, node.y + u[1] * d


def initial_edge(node: NodeShape, angle: float) -> EdgeShape:
    """The arrow from nowhere into the initial state, coming from direction `angle`."""
    head = node.boundary(*unit(angle))
    tail = add(head, unit(angle), ARROW)
    return EdgeShape("", node.id, [line_seg(tail, head)], None, kind="initial")


def transition_label(g: nx.DiGraph, u: str, v: str, style: Style) -> Label:
    return make_label(edge_lines(g.edges[u, v]["label"]), style)


# --- layered ---------------------------------------------------------------------------------
@dataclass(eq=False)
class _V:
    """A vertex of the layered layout: a state, an edge's label slot, or a bend point."""

    key: str
    kind: str  # state | label | dummy
    rank: int
    lo: float = 2.0  # extent before the port along the order axis
    hi: float = 2.0  # extent after it
    rs: float = 0.0  # extent along the rank axis
    pos: float = 0.0  # order coordinate of the port
    side: int = 1  # label: which side of its line the text goes (+1 after, -1 before)
    label: Label | None = None  # the text of a label slot
    pair: bool = False  # label: one of the two chains of a two-way transition
    up: list[tuple[_V, float]] = field(default_factory=list)
    down: list[tuple[_V, float]] = field(default_factory=list)


@dataclass
class _Chain:
    u: str  # the transition's source and target
    v: str
    reversed: bool
    verts: list[_V]  # from the lower-ranked state to the higher, inclusive
    label: _V | None = None


def _break_cycles(g: nx.DiGraph, initial: str) -> set[tuple[str, str]]:
    """Edges that point back up a depth-first search from the initial state."""
    back: set[tuple[str, str]] = set()
    done: set[str] = set()
    for root in [initial, *g.nodes]:
        if root in done:
            continue
        stack = [(root, iter(g.successors(root)))]
        on = {root}
        done.add(root)
        while stack:
            n, it = stack[-1]
            nxt = next(it, None)
            if nxt is None:
                stack.pop()
                on.discard(n)
            elif nxt == n:
                continue
            elif nxt in on:
                back.add((n, nxt))
            elif nxt not in done:
                done.add(nxt)
                on.add(nxt)
                stack.append((nxt, iter(g.successors(nxt))))
    return back


def _crossings(a: list[_V], index: dict[int, int]) -> int:
    """Crossings between rank `a` and the next one."""
    links = [(index[id(v)], index[id(w)]) for v in a for w, _ in v.down]
    n = 0
    for i, (p1, q1) in enumerate(links):
        for p2, q2 in links[i + 1 :]:
            if (p1 - p2) * (q1 - q2) < 0:
                n += 1
    return n


def _order(ranks: list[list[_V]]) -> None:
    """Reorder ranks in place to cut crossings: barycentre sweeps, then transpositions."""

    def index():
        return {id(v): i for r in ranks for i, v in enumerate(r)}

    def total():
        idx = index()
        return sum(_crossings(r, idx) for r in ranks[:-1])

    best, best_n = [list(r) for r in ranks], total()
    for it in range(12):
        down = it % 2 == 0
        seq = range(1, len(ranks)) if down else range(len(ranks) - 2, -1, -1)
        for at in seq:
            idx = index()

            def key(v, idx=idx, down=down):
                nb = v.up if down else v.down
                if not nb:
                    return idx[id(v)]
                return sum(idx[id(w)] for w, _ in nb) / len(nb)

            ranks[at].sort(key=key)
        n = total()
        if n < best_n:
            best, best_n = [list(r) for r in ranks], n
    ranks[:] = best
    improved = True
    while improved and best_n:
        improved = False
        for r in ranks:
            for i in range(len(r) - 1):
                r[i], r[i + 1] = r[i + 1], r[i]
                n = total()
                if n < best_n:
                    best_n, improved = n, True
                else:
                    r[i], r[i + 1] = r[i + 1], r[i]


def _isotonic(targets: list[float], weights: list[float], seps: list[float]) -> list[float]:
    """Positions minimising sum w (x - t)^2 with x[i+1] - x[i] >= seps[i] (pool adjacent violators)."""
    offs = [0.0]
    for s in seps:
        offs.append(offs[-1] + s)
    ys = [t - o for t, o in zip(targets, offs, strict=True)]
    blocks: list[list[float]] = []  # [mean, weight, count]
    for y, w in zip(ys, weights, strict=True):
        blocks.append([y, w, 1])
        while len(blocks) > 1 and blocks[-2][0] > blocks[-1][0]:
            m2, w2, c2 = blocks.pop()
            m1, w1, c1 = blocks.pop()
            blocks.append([(m1 * w1 + m2 * w2) / (w1 + w2), w1 + w2, c1 + c2])
    out = []
    for m, _, c in blocks:
        out.extend([m] * int(c))
    return [y + o for y, o in zip(out, offs, strict=True)]


def _gap(a: _V, b: _V) -> float:
    """The least gap between neighbours in a rank: wider on a label's text side, so that the
    next line stands well farther from the text than the label's own line."""
    if a.kind == "state" or b.kind == "state":
        return NODESEP
    if (a.kind == "label" and a.side > 0) or (b.kind == "label" and b.side < 0):
        return LABEL_GAP
    if a.pair and b.pair:  # the two lines of a two-way transition, apart where they meet
        return PAIR_GAP
    return 6.0


def _positions(ranks: list[list[_V]]) -> None:
    """Order coordinates of every vertex: neighbours pulled into line, ranks kept apart."""
    for r in ranks:
        x = 0.0
        for i, v in enumerate(r):
            if i:
                x += r[i - 1].hi + _gap(r[i - 1], v) + v.lo
            v.pos = x
        mid = (r[0].pos + r[-1].pos) / 2 if r else 0.0
        for v in r:
            v.pos -= mid
    for it in range(40):
        seq = list(range(len(ranks))) if it % 2 == 0 else list(range(len(ranks) - 1, -1, -1))
        for ri in seq:
            r = ranks[ri]
            if not r:
                continue
            targets, weights = [], []
            for v in r:
                nb = v.up + v.down
                wsum = sum(w for _, w in nb)
                targets.append(sum(w * u.pos for u, w in nb) / wsum if wsum else v.pos)
                weights.append(wsum or 0.01)
            seps = [r[i].hi + _gap(r[i], r[i + 1]) + r[i + 1].lo for i in range(len(r) - 1)]
            for v, x in zip(r, _isotonic(targets, weights, seps), strict=True):
                v.pos = x
    _snap(ranks)


def _snap(ranks: list[list[_V]], tol: float = 10.0) -> None:
    """Line up a bend with its neighbour on the edge where the two are nearly level and the
    move keeps the rank's spacing, so that long edges run straight instead of wobbling."""
    for _ in range(3):
        for r in ranks:
            for i, v in enumerate(r):
                if v.kind == "state":
                    continue
                for w, _ in v.up + v.down:
                    d = w.pos - v.pos
                    if 0 < abs(d) <= tol:
                        lo_ok = i == 0 or (v.pos + d) - r[i - 1].pos >= (
                            r[i - 1].hi + _gap(r[i - 1], v) + v.lo - 1e-9
                        )
                        hi_ok = i == len(r) - 1 or r[i + 1].pos - (v.pos + d) >= (
                            v.hi + _gap(v, r[i + 1]) + r[i + 1].lo - 1e-9
                        )
                        if lo_ok and hi_ok:
                            v.pos += d
                            break


def layered(
    g: nx.DiGraph,
    style: Style,
    direction: str = "LR",
    centres: list[float] | None = None,
    *,
    lines: bool = True,
) -> Drawing:
    """A layered drawing of a mission graph, ranks running left to right (LR) or down (TB).

    `centres` places the ranks (at least as far apart as this graph needs): the team view
    passes every role the same, so that states of the same rank are level across the panels.
    With `lines` False the drawing stops once the states are placed: their ranks, no lines
    (what the team view reads to level the ranks, without routing every line twice).
    """
    shapes = node_shapes(g, style)
    lr = direction == "LR"
    initial = g.graph["initial"]

    # abstract coordinates: r along the ranks, o across them; (r, o) -> (x, y)
    def to_xy(r: float, o: float) -> Pt:
        return (r, -o) if lr else (o, -r)

    def ext(w: float, h: float) -> tuple[float, float]:  # (rank extent, order extent)
        return (w, h) if lr else (h, w)

    loop_angle = 90.0 if lr else 0.0  # loops above (LR) or to the right (TB)
    loop_side = -1 if lr else 1  # on the order axis
    label_side = -1 if lr else 1  # single-edge labels above (LR) or to the right (TB)

    back = _break_cycles(g, initial)
    dag: list[tuple[str, str, str, str, bool]] = []  # (a, b, u, v, reversed)
    for u, v in g.edges:
        if u == v:
            continue
        if (u, v) in back:
            dag.append((v, u, u, v, True))
        else:
            dag.append((u, v, u, v, False))
    layer = {n: 0 for n in g.nodes}
    h: nx.DiGraph[str] = nx.DiGraph()
    h.add_nodes_from(g.nodes)
    h.add_edges_from((a, b) for a, b, *_ in dag)
    for n in nx.topological_sort(h):
        for m in h.successors(n):
            layer[m] = max(layer[m], layer[n] + 1)

    verts: dict[str, _V] = {}
    for n, s in shapes.items():
        rs, os_ = ext(s.w, s.h)
        verts[n] = _V(n, "state", 2 * layer[n], os_ / 2, os_ / 2, rs)
    loops: dict[str, tuple[list[Seg], Label]] = {}
    lab: Label | None  # one label's text at a time, here and below
    for n in g.nodes:
        if not g.has_edge(n, n):
            continue
        s = shapes[n]
        segs = loop_segs(s, loop_angle)
        lab = transition_label(g, n, n, style)
        reach = _reach(s, segs, loop_angle)
        lrs, los = ext(lab.w, lab.h)
        v = verts[n]
        far = reach + CLEAR + los
        if loop_side < 0:
            v.lo = max(v.lo, far)
        else:
            v.hi = max(v.hi, far)
        v.rs = max(v.rs, lrs)
        loops[n] = (segs, lab)

    chains: list[_Chain] = []
    for k, (a, b, u, v, rev) in enumerate(dag):
        ra, rb = verts[a].rank, verts[b].rank
        mid = ra + 1 + 2 * ((rb - ra) // 4)
        chain = _Chain(u, v, rev, [verts[a]])
        for rank in range(ra + 1, rb):
            if rank == mid:
                lab = transition_label(g, u, v, style)
                lrs, los = ext(lab.w, lab.h)
                x = _V(f"label{k}", "label", rank, 2.0, CLEAR + los, lrs)
                x.label = lab
                chain.label = x
            else:
                x = _V(f"bend{k}.{rank}", "dummy", rank)
            chain.verts.append(x)
        chain.verts.append(verts[b])
        for p, q in zip(chain.verts, chain.verts[1:], strict=False):
            w = 16.0 if p.kind != "state" and q.kind != "state" else 2.0
            p.down.append((q, w))
            q.up.append((p, w))
        chains.append(chain)

    nranks = 1 + max(v.rank for v in verts.values())
    ranks: list[list[_V]] = [[] for _ in range(nranks)]
    seen: set[int] = set()

    def visit(v: _V) -> None:  # first order: depth first from the initial state
        if id(v) in seen:
            return
        seen.add(id(v))
        ranks[v.rank].append(v)
        for w, _ in v.down:
            visit(w)

    for n in [initial, *g.nodes]:
        visit(verts[n])
    _order(ranks)
    around = _around(chains, ranks, -loop_side, set(loops))
    outside = {id(c.label): side for c, side in around if c.label is not None}

    # label sides: one side by default; the two chains of a two-way transition face apart
    for r in ranks:
        labs = [v for v in r if v.kind == "label"]
        for v in labs:  # a long back edge's label outside the drawing, like its line
            v.side = outside.get(id(v), label_side)
        for c1 in chains:
            for c2 in chains:
                if (
                    c1.label is not None
                    and c2.label is not None
                    and c1.label in labs
                    and c2.label in labs
                    and (c1.u, c1.v) == (c2.v, c2.u)
                ):
                    i1, i2 = r.index(c1.label), r.index(c2.label)
                    c1.label.side = -1 if i1 < i2 else 1
                    c1.label.pair = True
    for c in chains:
        if c.label is not None:
            lab = c.label.label
            assert lab is not None
            _, los = ext(lab.w, lab.h)
            far = CLEAR + los
            c.label.lo, c.label.hi = (2.0, far) if c.label.side > 0 else (far, 2.0)
    _positions(ranks)
    _lanes(around, ranks)

    # rank coordinates, with gaps that grow with the bends the edges must make
    width = [max((v.rs for v in r), default=0.0) for r in ranks]
    centre = [0.0] * nranks
    for i in range(1, nranks):
        bend = max(
            (abs(v.pos - w.pos) for v in ranks[i - 1] for w, _ in v.down),
            default=0.0,
        )
        gap = max(RANKSEP, BEND * bend)
        centre[i] = centre[i - 1] + width[i - 1] / 2 + gap + width[i] / 2
    if centres is not None:
        centre = [centres[i] if i < len(centres) else centre[i] for i in range(nranks)]

    for n, s in shapes.items():
        v = verts[n]
        s.x, s.y = to_xy(centre[v.rank], v.pos)
    if not lines:
        return Drawing(shapes, [], style, ranks=centre)

    def route(c: _Chain, smooth: bool, tight: bool, f: float) -> list[Seg]:
        """The chain's curve (see `_curve`): straight under its label (across the label's
        width if `tight`, else across its rank) and level across each bend's rank unless
        `smooth`; `f` places the turns between ranks."""
        a, b = c.verts[0], c.verts[-1]
        items: list[tuple[str, Pt, Pt]] = []  # ("ctrl", p, p) or ("run", start, end)
        prev_edge = centre[a.rank] + width[a.rank] / 2  # where the last rank ends
        for i, x in enumerate(c.verts[1:-1], start=1):
            nxt = c.verts[i + 1]
            if x.kind == "dummy" and smooth:
                p_ = to_xy(centre[x.rank], x.pos)
                items.append(("ctrl", p_, p_))
                prev_edge = centre[x.rank]
                continue
            half = width[x.rank] / 2
            if tight and x.label is not None:
                half = min(half, ext(x.label.w, x.label.h)[0] / 2 + CLEAR)
            r0, r1 = centre[x.rank] - half, centre[x.rank] + half
            if nxt.kind == "dummy" and smooth:
                next_edge = centre[nxt.rank]
            else:
                next_edge = centre[nxt.rank] - width[nxt.rank] / 2
            qa = to_xy(r0 - f * (r0 - prev_edge), x.pos)
            qb = to_xy(r1 + f * (next_edge - r1), x.pos)
            items += [
                ("ctrl", qa, qa),
                ("run", to_xy(r0, x.pos), to_xy(r1, x.pos)),
                ("ctrl", qb, qb),
            ]
            prev_edge = r1
        sa, sb = shapes[a.key], shapes[b.key]
        first = next(p_ for k_, p_, _ in items if k_ == "ctrl")
        last = next(p_ for k_, p_, _ in reversed(items) if k_ == "ctrl")
        start = sa.boundary(first[0] - sa.x, first[1] - sa.y)
        end = sb.boundary(last[0] - sb.x, last[1] - sb.y)
        segs = _curve(start, items, end)
        return reverse(segs) if c.reversed else segs

    edges: list[EdgeShape] = []
    for c in chains:
        lab = None
        if c.label is not None:
            x = c.label
            lab = x.label
            assert lab is not None
            _, los = ext(lab.w, lab.h)
            lab.x, lab.y = to_xy(centre[x.rank], x.pos + x.side * (CLEAR + los / 2))
            if not lr:  # beside a vertical line: lines flush against it
                lab.align = "left" if x.side > 0 else "right"
        edges.append(EdgeShape(c.u, c.v, [], lab))
    for n, (_, lab) in loops.items():
        s = shapes[n]
        segs = loop_segs(s, loop_angle)
        place_beyond(lab, s, segs, loop_angle)
        edges.append(EdgeShape(n, n, segs, lab, loop=True))
    edges.append(initial_edge(shapes[initial], 180.0 if lr else 90.0))
    d = Drawing(shapes, edges, style, ranks=centre)
    for k, c in enumerate(chains):
        e = edges[k]
        # smooth, tight, f: the gentlest route first, then straighter and wider ones
        tries = [(True, True, 0.5), (True, False, 0.5), (False, True, 0.5), (False, False, 0.5)]
        tries += [(False, False, 0.2), (False, False, 0.8)]
        if not any(x.kind == "dummy" for x in c.verts):
            tries = [t for t in tries if not t[0]]
        best, best_n = None, math.inf
        for t in tries:
            e.segs = route(c, *t)
            # clear of other labels by more than its own label is of it; else the least bad
            conflicts = _line_conflicts(e, d, CLEAR + LABEL_MARGIN)
            if conflicts < best_n:
                best, best_n = e.segs, conflicts
            if conflicts == 0:
                break
        assert best is not None  # the first try is the best so far
        e.segs = best
    return d


def _curve(start: Pt, items: list[tuple[str, Pt, Pt]], end: Pt) -> list[Seg]:
    """A smooth line from `start` to `end` guided by control points and straight runs.

    Each control point is the corner of a quadratic piece; the pieces meet halfway between two
    control points, or where a run begins or ends, so the line is tangent to its control
    polygon there and turns one way between two meeting points: it leaves `start` straight
    towards the first control point (along the ray from a state's centre through `start`)
    and runs straight along each run (the line under a label).
    """
    segs: list[Seg] = []
    cur = start
    for i, (kind, p, q) in enumerate(items):
        if kind == "run":
            if math.dist(cur, p) > 1e-9:
                segs.append(line_seg(cur, p))
            segs.append(line_seg(p, q))
            cur = q
            continue
        nxt = items[i + 1] if i + 1 < len(items) else None
        if nxt is None:
            j = end
        elif nxt[0] == "run":
            j = nxt[1]
        else:
            j = lerp(p, nxt[1], 0.5)
        segs.append(_quad(cur, p, j))
        cur = j
    if math.dist(cur, end) > 1e-9:
        segs.append(line_seg(cur, end))
    return [s for s in segs if math.dist(s[0], s[3]) > 1e-9]


def _quad(p0: Pt, q: Pt, p2: Pt) -> Seg:
    """The quadratic Bézier p0-q-p2 as a cubic segment."""
    return (p0, lerp(p0, q, 2 / 3), lerp(p2, q, 2 / 3), p2)


def _around(
    chains: list[_Chain], ranks: list[list[_V]], out: int, looped: set[str]
) -> list[tuple[_Chain, int]]:
    """Send each long back edge (one that passes a rank of states) round the drawing: its
    vertices go to one end of their ranks, shorter ones inside longer ones. The end is the one
    nearer its two states (fewest vertices between them and it, a self-loop of either state
    counting ten on the loops' side, -`out`), `out` on a tie (+1 the far end of the order axis,
    -1 the near). Returns the chains with their ends, innermost first."""
    long = [c for c in chains if c.reversed and c.verts[-1].rank - c.verts[0].rank > 2]
    long.sort(key=lambda c: (c.verts[-1].rank - c.verts[0].rank, c.verts[0].rank))
    around = []
    for c in long:
        ends = (c.verts[0], c.verts[-1])
        before = sum(ranks[v.rank].index(v) for v in ends)
        after = sum(len(ranks[v.rank]) - 1 - ranks[v.rank].index(v) for v in ends)
        loops = 10 * sum(v.key in looped for v in ends)
        if out > 0:
            before += loops
        else:
            after += loops
        side = out if before == after else (1 if after < before else -1)
        around.append((c, side))
        for x in c.verts[1:-1]:
            r = ranks[x.rank]
            r.remove(x)
            if side > 0:
                r.append(x)
            else:
                r.insert(0, x)
    return around


def _lanes(around: list[tuple[_Chain, int]], ranks: list[list[_V]]) -> None:
    """Put each chain sent round the drawing (by `_around`) in one lane beyond everything else
    in the ranks it passes, innermost first, so that it runs straight."""
    for c, out in around:
        lane = -math.inf  # along `out`
        for x in c.verts[1:-1]:
            r = ranks[x.rank]
            i = r.index(x)
            if out > 0:
                p = r[i - 1] if i > 0 else None
                reach = p.pos + p.hi + _gap(p, x) + x.lo if p else x.pos
            else:
                n = r[i + 1] if i + 1 < len(r) else None
                reach = n.pos - n.lo - _gap(x, n) - x.hi if n else x.pos
            lane = max(lane, out * reach, out * x.pos)
        for x in c.verts[1:-1]:
            x.pos = out * lane


# --- circular --------------------------------------------------------------------------------
def circular(g: nx.DiGraph, style: Style, direction: str = "LR") -> Drawing:
    """States on a circle, the initial one on the left, the rest clockwise in file order."""
    del direction
    best: Drawing | None = None
    best_n = math.inf
    base = _base_radius(g, style)
    for attempt in range(16):
        d = _circular_at(g, style, base * 1.15**attempt)
        n = len(d.problems())
        if n < best_n:
            best, best_n = d, n
        if n == 0:
            break
    assert best is not None
    return best


def _base_radius(g: nx.DiGraph, style: Style) -> float:
    shapes = node_shapes(g, style)
    n = len(shapes)
    if n == 1:
        return 0.0
    widest = max((transition_label(g, u, v, style).w for u, v in g.edges if u != v), default=0.0)
    if n == 2:
        s = list(shapes.values())
        return (s[0].w + s[1].w) / 4 + widest / 2 + 2 * CLEAR + 8
    around = sum(math.hypot(s.w, s.h) + NODESEP for s in shapes.values())
    return max(around / (2 * math.pi), widest * 0.6)


def _circular_at(g: nx.DiGraph, style: Style, radius: float) -> Drawing:
    shapes = node_shapes(g, style)
    names = [g.graph["initial"], *[n for n in g.nodes if n != g.graph["initial"]]]
    angle = {}
    for k, n in enumerate(names):
        a = 180.0 - 360.0 * k / len(names)
        angle[n] = a
        s = shapes[n]
        s.x, s.y = (radius * math.cos(math.radians(a)), radius * math.sin(math.radians(a)))
    edges: list[EdgeShape] = []
    pending: list[tuple[EdgeShape, Seg, float]] = []  # edge, its curve, preferred label side
    for u, v in g.edges:
        if u == v:
            continue
        su, sv = shapes[u], shapes[v]
        two_way = g.has_edge(v, u)
        dx, dy = sv.x - su.x, sv.y - su.y
        length = math.hypot(dx, dy)
        nx_, ny_ = dy / length, -dx / length  # the right-hand normal of u -> v
        bend = 0.16 * length if two_way else 0.0
        q = ((su.x + sv.x) / 2 + nx_ * bend, (su.y + sv.y) / 2 + ny_ * bend)
        p0 = su.boundary(q[0] - su.x, q[1] - su.y)
        p3 = sv.boundary(q[0] - sv.x, q[1] - sv.y)
        seg = (p0, lerp(p0, q, 2 / 3), lerp(p3, q, 2 / 3), p3)
        e = EdgeShape(u, v, [seg], transition_label(g, u, v, style))
        edges.append(e)
        # labels go on the outer side of a bend, or of the circle for a straight chord
        mx, my = (su.x + sv.x) / 2, (su.y + sv.y) / 2
        outward = 1.0 if two_way or nx_ * mx + ny_ * my >= 0 else -1.0
        pending.append((e, seg, outward))
    for n in g.nodes:
        if g.has_edge(n, n):
            s = shapes[n]
            out = angle[n] if len(names) > 1 else 90.0
            segs = loop_segs(s, out)
            lab = transition_label(g, n, n, style)
            place_beyond(lab, s, segs, out)
            edges.append(EdgeShape(n, n, segs, lab, loop=True))
    d = Drawing(shapes, edges, style)
    init = shapes[names[0]]
    radial = angle[names[0]] if len(names) > 1 else 180.0
    cands = sorted((180.0, 90.0, 270.0, 0.0), key=lambda a: -math.cos(math.radians(a - radial)))
    placed = [e.label for e in edges if e.loop and e.label is not None]
    for a in cands:
        ie = initial_edge(init, a)
        if not _line_conflicts(ie, d):
            break
    else:
        ie = initial_edge(init, cands[0])
    d.edges.append(ie)
    lines = [e for e in d.edges if e.kind == "transition"]
    points: dict[int, list[Pt]] = {}  # each line's points: the curves are fixed from here on
    for e, seg, side in pending:
        assert e.label is not None
        lab = e.label
        spot = None
        for t in (0.5, 0.4, 0.6, 0.3, 0.7, 0.22, 0.78, 0.15, 0.85):
            for sgn in (side, -side):
                for extra in (0.0, 6.0, 12.0):
                    x, y = bezier(seg, t)
                    tx, ty = _tangent(seg, t)
                    nx_, ny_ = ty * sgn, -tx * sgn
                    dist = CLEAR + 1.5 + extra + _half_extent(lab, (nx_, ny_))
                    lab.x, lab.y = x + nx_ * dist, y + ny_ * dist
                    lab.align = "center" if abs(nx_) < 0.7 else ("left" if nx_ > 0 else "right")
                    if not _label_conflicts(lab, d, placed, None) and not nearer_line(
                        lab, e, lines, points
                    ):
                        spot = (lab.x, lab.y)
                        break
                if spot:
                    break
            if spot:
                break
        if spot is None:
            x, y = bezier(seg, 0.5)
            lab.x, lab.y = x, y
        placed.append(lab)
    return d


def _tangent(seg: Seg, t: float) -> Pt:
    a, b = bezier(seg, max(0.0, t - 0.01)), bezier(seg, min(1.0, t + 0.01))
    dx, dy = b[0] - a[0], b[1] - a[1]
    n = math.hypot(dx, dy) or 1.0
    return (dx / n, dy / n)


def _label_conflicts(lab: Label, d: Drawing, placed: list[Label], own: EdgeShape | None) -> bool:
    r = lab.rect
    pad = 1.5
    if any(n.hits(r, pad) for n in d.nodes.values()):
        return True
    if any(rects_overlap(r, o.rect, pad) for o in placed if o is not lab):
        return True
    for e in [*d.edges, *([own] if own else [])]:
        for x, y in e.points():
            if r[0] - pad < x < r[2] + pad and r[1] - pad < y < r[3] + pad:
                return True
    return False


def _line_conflicts(e: EdgeShape, d: Drawing, clear: float = 1.0) -> int:
    """How many states (other than its ends) the line runs through and how many other lines'
    labels it comes within `clear` of (0: none)."""
    pts = e.points()
    n = sum(
        1
        for s in d.nodes.values()
        if s.id not in (e.source, e.target) and any(s.contains(p, 1.0) for p in pts)
    )
    for o in d.edges:
        if o.label is not None and o is not e and any(o.label.lines):
            r = o.label.rect
            n += any(
                r[0] - clear < x < r[2] + clear and r[1] - clear < y < r[3] + clear for x, y in pts
            )
    return n


LAYOUT_FUNCS = {"layered": layered, "circular": circular}


# --- team ------------------------------------------------------------------------------------
def team(g: nx.DiGraph, style: Style, layout: str = "layered", direction: str = "TB") -> Drawing:
    """Each role's FSA in a panel, panels side by side (stacked for a left-to-right layered
    layout), and a dashed arrow from each transition that watches another role's state to
    that state."""
    func = LAYOUT_FUNCS[layout]
    stacked = layout == "layered" and direction == "LR"
    drawings: list[tuple[str, nx.DiGraph]] = []
    for role in g.graph["roles"]:
        # built in the team graph's order (a subgraph view would iterate a set)
        sub: nx.DiGraph[str] = nx.DiGraph(
            kind="mission", role=role, initial=g.graph["initial"][role]
        )
        sub.add_nodes_from((n, data) for n, data in g.nodes(data=True) if data["role"] == role)
        sub.add_edges_from(
            (u, v, data)
            for u, v, data in g.edges(data=True)
            if data["kind"] in ("transition", "enter") and u in sub and v in sub
        )
        drawings.append((role, sub))
    levelled = layout == "layered" and not stacked  # ranks level across the panels
    if levelled:  # each gap between ranks as wide as the widest role needs it
        gaps: list[float] = []
        for _, sub in drawings:
            at = layered(sub, style, direction, lines=False).ranks
            for i, (a, b) in enumerate(itertools.pairwise(at)):
                if i < len(gaps):
                    gaps[i] = max(gaps[i], b - a)
                else:
                    gaps.append(b - a)
        centres = [0.0, *itertools.accumulate(gaps)]
        parts = [(role, layered(sub, style, direction, centres)) for role, sub in drawings]
    else:
        parts = [(role, func(sub, style, direction)) for role, sub in drawings]

    for (_, sub), (_, part) in zip(drawings, parts, strict=True):
        add_frames(part, g, list(sub.nodes))  # inside the panel, which is sized to hold them
    nodes: dict[str, NodeShape] = {}
    edges: list[EdgeShape] = []
    panels: list[Panel] = []
    clusters: list[Panel] = []
    members: list[list[str]] = []
    cursor = 0.0
    frames = []
    # Side by side, the ranks start at one height in every panel: under the tallest top.
    bounds = [d.bounds() for _, d in parts]
    top = max(b[3] for b in bounds)
    for (role, d), (x0, y0, x1, y1) in zip(parts, bounds, strict=True):
        head = make_label([role], style, style.size, "bold")
        if levelled:
            y1 = top
        w = max(x1 - x0, head.w) + 2 * PANEL_PAD
        hgt = (y1 - y0) + 2 * PANEL_PAD + head.h + 2
        frames.append((role, d, head, x0, y0, x1, y1, w, hgt))
    widest = max(f[7] for f in frames)
    for _, d, head, x0, _, x1, y1, w, hgt in frames:
        if stacked:
            fx0, fy1 = -widest / 2, -cursor
            fx1, fy0 = widest / 2, -cursor - hgt
            cursor += hgt + PANEL_GAP
        else:  # each panel as tall as its own content, the tops in line
            fx0, fy1 = cursor, 0.0
            fx1, fy0 = cursor + w, -hgt
            cursor += w + PANEL_GAP
        # content: centred across the panel, just under the heading
        cx = (fx0 + fx1) / 2 - (x0 + x1) / 2
        cy = fy1 - PANEL_PAD - head.h - 2 - y1
        d.translate(cx, cy)
        head.x = fx0 + PANEL_PAD + head.w / 2
        head.y = fy1 - PANEL_PAD / 2 - head.h / 2
        panels.append(Panel(head, (fx0, fy0, fx1, fy1)))
        nodes.update(d.nodes)
        edges.extend(d.edges)
        clusters += d.clusters
        members += d.members
    d = Drawing(nodes, edges, style, panels, clusters=clusters, members=members)
    for src, _, data in g.edges(data=True):
        if data.get("kind") != "watch":
            continue
        for u, v in data["transitions"]:
            target = next((e for e in edges if (e.source, e.target) == (u, v)), None)
            if target is None or target.label is None:
                continue
            edges.append(_watch_link(nodes[src], target, d))
    return d


def _watch_link(watched: NodeShape, target: EdgeShape, d: Drawing) -> EdgeShape:
    """A dashed arrow from the transition `target`, which waits on another role's state, to
    that state: its tip on the state's outline, aimed at the centre.

    Of the ways out of the transition (a side of its label other than the one along its line,
    or the line itself under the label) and into the state (around the direction
    towards the label), the one that crosses the fewest states, labels and lines wins, the
    shorter and straighter of equals."""
    lab = target.label
    assert lab is not None
    x0, y0, x1, y1 = lab.rect
    gap = 2.0
    sides = [
        ((x1 + gap, lab.y), (1.0, 0.0)),
        ((x0 - gap, lab.y), (-1.0, 0.0)),
        ((lab.x, y1 + gap), (0.0, 1.0)),
        ((lab.x, y0 - gap), (0.0, -1.0)),
    ]
    key = f"{target.source}->{target.target}"
    lines = [e for e in d.edges if e.kind != "initial"]
    best, best_cost = None, math.inf
    own = target.points()
    sides = [s for s in sides if min(math.dist(s[0], q) for q in own) >= CLEAR + gap]
    # or from the transition's own line, under the label, away from it
    q = min(own, key=lambda p: math.dist(p, (lab.x, lab.y)))
    n = math.dist(q, (lab.x, lab.y)) or 1.0
    sides.append((q, ((q[0] - lab.x) / n, (q[1] - lab.y) / n)))
    for start, normal in sides:
        toward = math.degrees(math.atan2(start[1] - watched.y, start[0] - watched.x))
        for turn in (0.0, 30.0, -30.0, 60.0, -60.0, 90.0, -90.0):
            u = unit(toward + turn)
            end = watched.boundary(*u)
            dist = math.dist(start, end)
            for out, into in itertools.product((0.15, 0.3, 0.5), (0.3, 0.5)):
                seg = (start, add(start, normal, out * dist), add(end, u, into * dist), end)
                e = EdgeShape(target.source, watched.id, [seg], None, kind="watch", to_label=key)
                cost = 100.0 * _link_conflicts(e, d) + 10.0 * _crossings_with(e, lines)
                cost += 20.0 * _leaves(e, d)
                cost += _length(seg) / 1000.0 + _turning(seg) / 20.0  # short and gentle
                if cost < best_cost:
                    best, best_cost = e, cost
    assert best is not None
    return best


def _leaves(e: EdgeShape, d: Drawing) -> bool:
    """Whether a link strays beyond the panels (over the figure's edge)."""
    if not d.panels:
        return False
    x0 = min(p.rect[0] for p in d.panels)
    y0 = min(p.rect[1] for p in d.panels)
    x1 = max(p.rect[2] for p in d.panels)
    y1 = max(p.rect[3] for p in d.panels)
    return any(not (x0 <= x <= x1 and y0 <= y <= y1) for x, y in e.points(8))


def _length(seg: Seg) -> float:
    pts = [bezier(seg, i / 16) for i in range(17)]
    return sum(math.dist(a, b) for a, b in itertools.pairwise(pts))


def _turning(seg: Seg) -> float:
    """How much a segment turns along its length, in radians."""
    pts = [bezier(seg, i / 16) for i in range(17)]
    angles = [math.atan2(b[1] - a[1], b[0] - a[0]) for a, b in itertools.pairwise(pts)]
    return sum(
        abs((b - a + math.pi) % (2 * math.pi) - math.pi) for a, b in itertools.pairwise(angles)
    )


def _crossings_with(e: EdgeShape, others: list[EdgeShape]) -> int:
    """How many times the line of `e` crosses the lines of `others`."""
    mine = list(itertools.pairwise(e.points(16)))
    n = 0
    for o in others:
        if o is e:
            continue
        for p, q in itertools.pairwise(o.points(16)):
            n += sum(_segments_cross(p, q, a, b) for a, b in mine)
    return n


def _segments_cross(p: Pt, q: Pt, a: Pt, b: Pt) -> bool:
    def side(o: Pt, r: Pt, t: Pt) -> float:
        return (r[0] - o[0]) * (t[1] - o[1]) - (r[1] - o[1]) * (t[0] - o[0])

    return side(p, q, a) * side(p, q, b) < 0 and side(a, b, p) * side(a, b, q) < 0


def _link_conflicts(e: EdgeShape, d: Drawing) -> int:
    """How many states a link crosses (its own state anywhere before its tip) and how many
    labels other than its own (panel titles included) it passes within `CLEAR` of."""
    pts = e.points()
    n = sum(
        1
        for s in d.nodes.values()
        if (s.id != e.target and any(s.contains(p, 1.0) for p in pts))
        or (s.id == e.target and any(s.contains(p) for p in pts[:-3]))
    )
    for k, lab in d.labels():  # a panel's title too
        if k == e.to_label:
            continue
        r = lab.rect
        pad = CLEAR
        if any(r[0] - pad < x < r[2] + pad and r[1] - pad < y < r[3] + pad for x, y in pts):
            n += 1
    return n
