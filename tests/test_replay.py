"""The replay page in a real headless Chromium, driven through the DevTools protocol.

The browser is the system's `chromium` (.ci/run installs it); it talks DevTools over a pipe
(--remote-debugging-pipe), so no port is opened and nothing but the page is loaded.
"""

from __future__ import annotations

import base64
import contextlib
import json
import os
import queue
import re
import shutil
import subprocess
import threading
import time
from pathlib import Path

import numpy as np
import pytest
from helpers import FOLLOW_SHILL_TERMS
from test_animate import PUSHER_PAUSE, STEPS, expected_colors, known_trace

from pushpull.outputs.trace import frame_steps
from pushpull.views.animate import write_animation
from pushpull.views.replay import render_replay, replay_data

FLAGS = [
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--no-first-run",
    "--window-size=1100,800",
]


def _chromium() -> str:
    for name in ("chromium", "chromium-browser"):
        found = shutil.which(name)
        if found:
            return found
    if os.environ.get("CI"):
        pytest.fail("chromium is not installed; .ci/run installs it with apt-get")
    pytest.skip("chromium is not installed (apt-get install -y chromium)")


class Browser:
    """A headless Chromium with one page, spoken to over the DevTools pipe (fds 3 and 4)."""

    def __init__(self, exe: str, profile: Path):
        to_browser_r, to_browser_w = os.pipe()
        from_browser_r, from_browser_w = os.pipe()
        # Copies of the child's ends above 10, so that putting them at 3 and 4 clobbers nothing.
        child_r, child_w = _high(to_browser_r), _high(from_browser_w)

        def fds():
            os.dup2(child_r, 3)
            os.dup2(child_w, 4)

        self.proc = subprocess.Popen(
            [exe, *FLAGS, f"--user-data-dir={profile}", "--remote-debugging-pipe", "about:blank"],
            preexec_fn=fds,
            pass_fds=(3, 4),
            stdin=subprocess.DEVNULL,
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
        )
        for fd in (to_browser_r, from_browser_w, child_r, child_w):
            os.close(fd)
        self._out = os.fdopen(to_browser_w, "wb", buffering=0)
        self._in = from_browser_r
        self._next = 0
        self._replies: dict[int, dict] = {}
        self._events: queue.Queue = queue.Queue()
        self._cv = threading.Condition()
        self.events: list[dict] = []
        threading.Thread(target=self._read, daemon=True).start()
        target = self.call("Target.createTarget", url="about:blank")["targetId"]
        self.session = self.call("Target.attachToTarget", targetId=target, flatten=True)[
            "sessionId"
        ]
        for domain in ("Page", "Runtime", "Log", "Network"):
            self.call(f"{domain}.enable", session=True)

    def _read(self) -> None:
        buf = b""
        while True:
            chunk = os.read(self._in, 1 << 16)
            if not chunk:
                return
            buf += chunk
            *messages, buf = buf.split(b"\0")
            for raw in messages:
                msg = json.loads(raw)
                with self._cv:
                    if "id" in msg:
                        self._replies[msg["id"]] = msg
                    else:
                        self.events.append(msg)
                    self._cv.notify_all()

    def call(self, method: str, session: bool = False, timeout: float = 30, **params):
        self._next += 1
        msg = {"id": self._next, "method": method, "params": params}
        if session:
            msg["sessionId"] = self.session
        self._out.write(json.dumps(msg).encode() + b"\0")
        with self._cv:
            ok = self._cv.wait_for(lambda: msg["id"] in self._replies, timeout)
            assert ok, f"no reply to {method}"
            reply = self._replies.pop(msg["id"])
        assert "error" not in reply, reply["error"]
        return reply["result"]

    def wait_event(self, method: str, since: int = 0, timeout: float = 30) -> dict:
        with self._cv:
            found = self._cv.wait_for(
                lambda: any(e["method"] == method for e in self.events[since:]), timeout
            )
            assert found, f"no {method} event"
            return next(e for e in self.events[since:] if e["method"] == method)

    def open(self, url: str) -> None:
        since = len(self.events)
        self.call("Page.navigate", session=True, url=url)
        self.wait_event("Page.loadEventFired", since)

    def js(self, expression: str):
        result = self.call(
            "Runtime.evaluate",
            session=True,
            expression=expression,
            returnByValue=True,
            awaitPromise=True,
        )
        assert "exceptionDetails" not in result, result["exceptionDetails"]
        return result["result"].get("value")

    def mouse(self, kind: str, x: float, y: float) -> None:
        self.call(
            "Input.dispatchMouseEvent",
            session=True,
            type=kind,
            x=x,
            y=y,
            button="left" if kind != "mouseMoved" else "none",
            clickCount=1 if kind != "mouseMoved" else 0,
        )

    def errors(self) -> list[str]:
        """Uncaught exceptions, console errors and failed loads seen so far."""
        out = []
        for e in list(self.events):
            p = e.get("params", {})
            if e["method"] == "Runtime.exceptionThrown":
                out.append(json.dumps(p["exceptionDetails"])[:500])
            elif e["method"] == "Runtime.consoleAPICalled" and p["type"] in ("error", "assert"):
                out.append(json.dumps(p["args"])[:500])
            elif e["method"] == "Log.entryAdded" and p["entry"]["level"] == "error":
                out.append(p["entry"]["text"])
            elif e["method"] == "Network.loadingFailed":
                out.append(f"load failed: {p.get('errorText')}")
        return out

    def requested(self) -> list[str]:
        return [
            e["params"]["request"]["url"]
            for e in list(self.events)
            if e["method"] == "Network.requestWillBeSent"
        ]

    def screenshot(self, path: Path) -> None:
        data = self.call("Page.captureScreenshot", session=True, format="png")["data"]
        path.write_bytes(base64.b64decode(data))

    def close(self) -> None:
        with contextlib.suppress(AssertionError):  # it may close before it answers
            self.call("Browser.close", timeout=10)
        try:
            self.proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            self.proc.wait()
        self._out.close()


def _high(fd: int) -> int:
    import fcntl

    return fcntl.fcntl(fd, fcntl.F_DUPFD, 11)


@pytest.fixture(scope="module")
def page(tmp_path_factory):
    """The known trace's replay page, loaded in Chromium (one browser for this module)."""
    exe = _chromium()
    folder = tmp_path_factory.mktemp("replay")
    html = folder / "known.html"
    write_animation(known_trace(), html, every=1)
    browser = Browser(exe, folder / "profile")
    try:
        browser.open(html.as_uri())
        browser.js("new Promise((ok) => requestAnimationFrame(() => ok(true)))")
        browser.folder = folder
        browser.url = html.as_uri()
        yield browser
    finally:
        browser.close()


def pixel_at(page: Browser, x: float, y: float) -> str:
    """The canvas's colour at CSS pixel (x, y), as '#rrggbb'."""
    return page.js(
        f"""(() => {{
          const c = document.getElementById("arena");
          const k = c.width / c.clientWidth;
          const d = c.getContext("2d").getImageData(Math.round({x} * k), Math.round({y} * k), 1, 1).data;
          return "#" + [d[0], d[1], d[2]].map((v) => v.toString(16).padStart(2, "0")).join("");
        }})()"""
    )


def scrub_to(page: Browser, frame: int) -> None:
    page.js(
        f"""(() => {{
          const s = document.getElementById("scrub");
          s.value = "{frame}";
          s.dispatchEvent(new Event("input", {{ bubbles: true }}));
        }})()"""
    )


def canvas_origin(page: Browser) -> tuple[float, float]:
    box = page.js(
        "(() => { const b = document.getElementById('arena').getBoundingClientRect();"
        " return [b.left, b.top]; })()"
    )
    return box[0], box[1]


def test_the_page_is_one_file_that_loads_nothing_from_the_network():
    html = render_replay(known_trace())
    assert not re.search(r"""(src|href)\s*=\s*["']?(https?:)?//""", html)
    assert "http://" not in html and "https://" not in html
    assert html.count("<script") == 2  # the data block and the inlined script


def test_the_data_block_holds_every_shown_step():
    data = replay_data(known_trace(), every=3)
    assert data["steps"] == frame_steps(STEPS, 3)
    assert len(data["pos"]) == len(data["steps"]) * 4 * 2
    assert len(data["state"]) == len(data["steps"]) * 4
    assert data["colors"]["pusher"]["Pause"] == PUSHER_PAUSE


def test_it_loads_without_console_errors_and_draws(page):
    assert page.errors() == []
    assert all(u.startswith(("file:", "data:", "about:")) for u in page.requested())
    assert page.js("document.getElementById('step').textContent") == f"step 0 / {STEPS - 1}"
    assert page.js("replay.frames") == STEPS
    # Each robot is drawn, in its role's and state's colour, where it is at step 0.
    for i, want in enumerate(expected_colors(0)):
        where = page.js(f"replay.where({i})")
        assert pixel_at(page, where["x"], where["y"]) == want
    page.screenshot(page.folder / "step0.png")


def test_scrubbing_changes_the_step_shown(page):
    before = page.js("document.getElementById('arena').toDataURL()")
    start = page.js("replay.where(3)")
    scrub_to(page, 30)
    assert page.js("document.getElementById('step').textContent") == f"step 30 / {STEPS - 1}"
    assert page.js("document.body.dataset.step") == "30"
    assert page.js("document.getElementById('arena').toDataURL()") != before
    moved = page.js("replay.where(3)")
    assert moved["x"] > start["x"] + 100  # the pusher moved right
    for i, want in enumerate(expected_colors(30)):
        where = page.js(f"replay.where({i})")
        assert pixel_at(page, where["x"], where["y"]) == want
    scrub_to(page, 0)
    assert page.js("replay.step") == 0
    assert page.errors() == []


def test_hovering_a_robot_shows_its_role_and_state(page):
    scrub_to(page, 12)
    left, top = canvas_origin(page)
    where = page.js("replay.where(2)")
    page.mouse("mouseMoved", left + where["x"], top + where["y"])
    assert page.js("document.getElementById('tip').hidden") is False
    assert page.js("document.getElementById('tip').textContent") == "robot 2 · shill · GoToGoal"
    page.mouse("mouseMoved", left + 2, top + 2)
    assert page.js("document.getElementById('tip').hidden") is True


def test_the_selected_robot_shows_its_current_fsa_state(page):
    scrub_to(page, 5)
    left, top = canvas_origin(page)
    where = page.js("replay.where(3)")
    page.mouse("mousePressed", left + where["x"], top + where["y"])
    page.mouse("mouseReleased", left + where["x"], top + where["y"])
    text = "document.getElementById('selected-text').textContent"
    assert page.js(text) == "Robot 3 (pusher): Pause, since step 0."
    assert page.js("document.querySelector('#fsa li.current').textContent") == "Pause"
    scrub_to(page, 25)
    assert page.js(text) == "Robot 3 (pusher): PushToGoal, since step 10."
    assert page.js("document.querySelector('#fsa li.current').textContent") == "PushToGoal"
    assert page.js("document.getElementById('agent').value") == "3"
    page.screenshot(page.folder / "selected.png")
    page.js("replay.select(-1)")
    assert page.js("document.getElementById('panels').hidden") is True


def test_play_advances_and_stops_at_the_end(page):
    scrub_to(page, 0)
    page.js("document.getElementById('speed').value = '600'")
    page.js("document.getElementById('play').click()")
    deadline = time.monotonic() + 10
    while page.js("replay.playing") and time.monotonic() < deadline:
        time.sleep(0.05)
    assert page.js("replay.playing") is False
    assert page.js("replay.step") == STEPS - 1
    assert page.js("document.getElementById('play').textContent").endswith("play")
    assert page.errors() == []


def test_trails_and_every_n_pages_work_too(page, tmp_path):
    html = tmp_path / "every.html"
    assert write_animation(known_trace(), html, every=7) == len(frame_steps(STEPS, 7))
    page.open(html.as_uri())
    assert page.js("replay.frames") == len(frame_steps(STEPS, 7))
    page.js("document.getElementById('trails').click()")
    scrub_to(page, 6)
    assert (
        page.js("document.getElementById('step').textContent") == f"step {STEPS - 1} / {STEPS - 1}"
    )
    # The trail: the pusher's path at step 21 is drawn in its PushToGoal blue.
    trace = known_trace()
    x, y = trace.pos[21, 3]
    spot = page.js(f"replay.project({x}, {y})")
    r, g, b = (int(pixel_at(page, spot["x"], spot["y"])[k : k + 2], 16) for k in (1, 3, 5))
    assert b > g > r
    assert page.errors() == []
    page.open(page.url)


# --- The paper's default run, with every robot's vectors: why a mark moved, step by step.

ROOT = Path(__file__).resolve().parent.parent
ACCENT = "rgb(214, 39, 40)"  # the page's colour for the lit state and the last transition


@pytest.fixture(scope="module")
def paper(tmp_path_factory):
    """The default run's trace (vectors of all robots) and its page loaded in Chromium."""
    from pushpull.outputs.trace import Trace
    from pushpull.targets.simulate import scenario_with_mission, simulate

    exe = _chromium()
    scenario = scenario_with_mission(ROOT / "missions" / "mark.yaml", None)
    team, result = simulate(scenario, record=True, vectors=list(range(team_size(scenario))))
    trace = Trace.from_run(team, result)
    folder = tmp_path_factory.mktemp("paper")
    html = folder / "paper.html"
    write_animation(trace, html)
    browser = Browser(exe, folder / "profile")
    try:
        browser.open(html.as_uri())
        browser.js("new Promise((ok) => requestAnimationFrame(() => ok(true)))")
        browser.trace = trace
        browser.folder = folder
        yield browser
    finally:
        browser.close()


def team_size(scenario) -> int:
    return sum(rs.count for rs in scenario.spec.team.values())


def first_step_in(trace, agent: int, state: str) -> int:
    names = [trace.state_name(t, agent) for t in range(trace.n_steps)]
    return names.index(state)


def click_robot(page: Browser, i: int) -> None:
    left, top = canvas_origin(page)
    where = page.js(f"replay.where({i})")
    page.mouse("mousePressed", left + where["x"], top + where["y"])
    page.mouse("mouseReleased", left + where["x"], top + where["y"])


def key(page: Browser, name: str) -> None:
    page.call("Input.dispatchKeyEvent", session=True, type="keyDown", key=name, code=name)
    page.call("Input.dispatchKeyEvent", session=True, type="keyUp", key=name, code=name)


def rgb_of(css: str) -> tuple[int, int, int]:
    h = css.lstrip("#")
    return tuple(int(h[k : k + 2], 16) for k in (0, 2, 4))


def test_the_paper_page_is_one_file_too(paper):
    html = (paper.folder / "paper.html").read_text()
    assert "http://" not in html and "https://" not in html
    assert html.count("<script") == 2 and html.count("<svg") == 3  # one FSA per role
    assert all(u.startswith(("file:", "data:", "about:")) for u in paper.requested())


def test_a_following_mark_shows_its_behaviours_vectors_and_its_lit_fsa(paper):
    trace = paper.trace
    mark = 0
    start = first_step_in(trace, mark, "FollowShill")
    t = start + 300  # well into its following
    assert trace.state_name(t, mark) == "FollowShill"
    scrub_to(paper, t - 1)
    click_robot(paper, mark)
    key(paper, "ArrowRight")  # step one frame on
    assert paper.js("replay.step") == t
    assert paper.js("replay.state(0)") == "FollowShill"
    assert paper.js("document.getElementById('selected-text').textContent") == (
        f"Robot 0 (mark): FollowShill, since step {start}."
    )
    # The bars: one row per term of the FollowShill assemblage, and the sum.
    rows = paper.js(
        "[...document.querySelectorAll('#bars tr')].map((r) => [r.dataset.label,"
        " [...r.cells].map((c) => c.textContent)])"
    )
    labels = [label for label, _ in rows]
    assert labels == [*FOLLOW_SHILL_TERMS, "sum"]
    # The page's numbers are the recorded ones.
    v = trace.vectors
    cols = v.columns("mark", "FollowShill")
    want = v.values[t, v.row(mark), cols]
    shown = paper.js("replay.vectors(0)")
    got = np.array([[term["x"], term["y"]] for term in shown["terms"]])
    assert np.allclose(got, want, atol=1.5e-3)
    assert np.allclose([shown["sum"]["x"], shown["sum"]["y"]], v.total[t, v.row(mark)], atol=1.5e-3)
    mags = np.hypot(want[:, 0], want[:, 1])
    for (label, cells), m, share in zip(rows, mags, mags / mags.sum(), strict=False):
        assert float(cells[2]) == pytest.approx(m, abs=2e-3), label
        # The page rounds its own share of the magnitudes it shows (to 1.5e-3), so a share
        # near a half may round either way.
        assert abs(float(cells[3].rstrip("%")) - 100 * share) <= 0.5 + 0.2, label
    assert mags[0] > 0 and mags[4] > 0  # FollowShill pulls, Wander always pushes
    # One arrow per non-zero term on the arena, plus the sum, each along its vector in its colour.
    arrows = paper.js("replay.arrows()")
    nonzero = [term["label"] for term in shown["terms"] if term["magnitude"] > 0]
    assert [a["label"] for a in arrows] == [*nonzero, "sum"]
    for a in arrows:
        term = next(x for x in [*shown["terms"], shown["sum"]] if x["label"] == a["label"])
        drawn = np.arctan2(-(a["y1"] - a["y0"]), a["x1"] - a["x0"])
        assert abs(np.angle(np.exp(1j * (drawn - np.arctan2(term["y"], term["x"]))))) < 0.02
        assert a["color"] == term["color"]
    # The sum is drawn last, on top: its shaft shows its colour.
    s = arrows[-1]
    x, y = s["x0"] + 0.6 * (s["x1"] - s["x0"]), s["y0"] + 0.6 * (s["y1"] - s["y0"])
    got = rgb_of(pixel_at(paper, x, y))
    assert max(abs(g - w) for g, w in zip(got, rgb_of(s["color"]), strict=True)) < 40
    # The FSA: the mark's diagram, FollowShill lit, the transition into it marked.
    assert paper.js("document.querySelector('.fsa-svg[data-role=mark]').hidden") is False
    assert paper.js("document.querySelector('.fsa-svg[data-role=shill]').hidden") is True
    lit = paper.js("replay.fsaLit()")
    assert lit == {
        "states": ["state:FollowShill", "state:FollowShill:inner"],
        "transitions": ["transition:AnchoredWander:FollowShill"],
    }
    stroke = paper.js(
        "getComputedStyle(document.querySelector('#fsa-mark-state\\\\:FollowShill path')).stroke"
    )
    assert stroke == ACCENT
    other = paper.js(
        "getComputedStyle(document.querySelector('#fsa-mark-state\\\\:AnchoredWander path')).stroke"
    )
    assert other != ACCENT
    paper.screenshot(paper.folder / "following.png")
    assert paper.errors() == []


def test_before_it_follows_the_mark_sums_its_anchored_wander(paper):
    trace = paper.trace
    start = first_step_in(trace, 0, "FollowShill")
    scrub_to(paper, start - 1)
    paper.js("replay.select(0)")
    rows = paper.js("[...document.querySelectorAll('#bars tr')].map((r) => r.dataset.label)")
    assert rows == ["StayNear", "AvoidObstacle", "Repel(robots)", "Wander", "sum"]
    assert paper.js("replay.fsaLit()") == {
        "states": ["state:AnchoredWander"],
        "transitions": ["initial::AnchoredWander"],
    }
    # Clicking FollowShill in the diagram jumps to the step the mark enters it.
    paper.js(
        "document.querySelector('#fsa-mark-state\\\\:FollowShill')"
        ".dispatchEvent(new MouseEvent('click', {bubbles: true}))"
    )
    assert paper.js("replay.step") == start
    assert paper.js("replay.state(0)") == "FollowShill"
    # A state the robot never enters again says so and stays put.
    assert paper.js("replay.enter('AnchoredWander')") is True  # from the start: step 0
    assert paper.js("replay.step") == 0
    assert paper.errors() == []


def test_a_robot_without_recorded_vectors_says_so(page):
    page.js("replay.select(1)")
    assert page.js("replay.vectors(1)") is None
    assert "recorded no vectors" in page.js("document.getElementById('vec-note').textContent")
    assert page.js("replay.arrows()") == []
    page.js("replay.select(-1)")


def test_a_two_step_visit_shows_in_the_timeline_and_names_itself_on_hover(page, tmp_path):
    trace = known_trace()
    long = 1000
    trace.pos = np.repeat(trace.pos[:1], long, axis=0)
    trace.state = np.zeros((long, 4), dtype=np.int64)
    trace.state[500:502, 3] = 1  # the pusher pursues for two steps of a thousand
    trace.state[502:, 3] = 2
    html = tmp_path / "short.html"
    write_animation(trace, html)
    page.open(html.as_uri())
    page.js("replay.select(3)")
    page.js("document.getElementById('timeline').scrollIntoView()")
    box = page.js(
        "(() => { const b = document.getElementById('timeline').getBoundingClientRect();"
        " return [b.left, b.top, b.width, b.height]; })()"
    )
    left, top, width, height = box
    x = left + width * 500 / long
    colour = page.js("replay.color(3)")
    page.js("replay.setFrame(501)")
    assert page.js("replay.color(3)") != colour
    push = page.js("replay.color(3)")
    page.js("replay.setFrame(0)")  # the frame cursor away from the visit
    shown = page.js(
        f"""(() => {{
          const c = document.getElementById("timeline");
          const k = c.width / c.clientWidth;
          const row = c.getContext("2d").getImageData(0, Math.round({height / 2} * k), c.width, 1).data;
          const want = [{", ".join(str(v) for v in rgb_of(push))}];
          let n = 0;
          for (let p = 0; p < c.width; p++)
            if ([0, 1, 2].every((j) => Math.abs(row[4 * p + j] - want[j]) < 6)) n++;
          return n / k;
        }})()"""
    )
    assert shown >= 3.5  # CSS pixels; its share of the steps alone would be 0.002 of the strip
    page.mouse("mouseMoved", x + 1, top + height / 2)
    assert page.js("document.getElementById('tltip').hidden") is False
    assert page.js("document.getElementById('tltip').textContent") == (
        "PushToGoal · steps 500–501 (2 steps)"
    )
    assert page.errors() == []
    page.open(page.url)


@pytest.mark.parametrize(("width", "height"), [(1400, 900), (900, 700)])
def test_the_arena_takes_the_pages_width_at_its_aspect(paper, width, height, tmp_path):
    from PIL import Image

    paper.call(
        "Emulation.setDeviceMetricsOverride",
        session=True,
        width=width,
        height=height,
        deviceScaleFactor=1,
        mobile=False,
    )
    try:
        paper.js("new Promise((ok) => setTimeout(() => requestAnimationFrame(() => ok(true)), 50))")
        paper.js("replay.select(0)")
        shot = tmp_path / f"page-{width}.png"
        paper.screenshot(shot)
        picture = np.asarray(Image.open(shot).convert("RGB")).astype(int)
        assert picture.shape[:2] == (height, width)
        # The arena's drawn floor (#fbfbf8) spans the page's width, and keeps the world's aspect.
        floor = np.abs(picture - [0xFB, 0xFB, 0xF8]).max(axis=2) <= 1
        cols = np.flatnonzero(floor.sum(axis=0) > 20)
        rows = np.flatnonzero(floor[:, width // 2])
        rows = rows[: np.argmax(np.diff(rows, append=rows[-1] + 2) > 1) + 1]  # the first block
        arena_w, arena_h = cols[-1] - cols[0] + 1, rows[-1] - rows[0] + 1
        xmin, ymin, xmax, ymax = paper.trace.world["bounds"]
        assert arena_w / width > 0.9
        assert arena_h / arena_w == pytest.approx((ymax - ymin) / (xmax - xmin), abs=0.02)
        # Below it, the selected robot's panels, not blank page: the FSA and the vectors start
        # within the first screen.
        panels = paper.js(
            "['fsa-panel', 'vec-panel', 'bar-panel'].map((id) =>"
            " document.getElementById(id).getBoundingClientRect().top)"
        )
        assert all(rows[-1] < top < height for top in panels), panels
        blank = (picture.min(axis=2) >= 250).all(axis=1).mean()
        assert blank < 0.3, blank
    finally:
        paper.call("Emulation.clearDeviceMetricsOverride", session=True)


def test_every_state_of_every_role_can_be_lit_in_its_diagram_nested_ones_too():
    from pushpull.outputs.trace import Trace
    from pushpull.spec.models import load_scenario
    from pushpull.targets.simulate import simulate
    from pushpull.views.replay import fsa_svgs
    from pushpull.views.style import default_style

    scenario = load_scenario(ROOT / "scenarios" / "gallery" / "patrol.yaml")
    team, result = simulate(scenario, steps=5, record=True)
    trace = Trace.from_run(team, result)
    svgs = fsa_svgs(trace, default_style())
    assert set(svgs) == set(trace.role_states())
    for role, states in trace.role_states().items():
        for s in states:
            assert f'id="fsa-{role}-state:{s}"' in svgs[role], (role, s)
    assert any("/" in s for s in trace.role_states()["sentry"])  # a sub-mission's state
