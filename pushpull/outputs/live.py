"""The live view: a run served on a local Foxglove WebSocket as it runs (`mission run --foxglove`).

The Foxglove SDK (`pip install 'pushpull-robotics[foxglove]'`) serves the topics of
pushpull/outputs/scene.py on 127.0.0.1 (loopback only: nothing is reachable from other machines). The
run waits for a client to subscribe, so that Foxglove sees it from its first step, then sends
each step as it is computed, paced to `rate` steps a second of wall-clock time.
"""

from __future__ import annotations

import json
import threading
import time
from typing import Any

from pushpull.errors import PushpullError
from pushpull.outputs.scene import Scene

HOST = "127.0.0.1"
DEFAULT_PORT = 8765
INSTALL = "pip install 'pushpull-robotics[foxglove]'  (or: pip install foxglove-sdk)"


class LiveViewError(PushpullError):
    """The live view cannot be served; the message says why and what to do."""

    exit_code = 2


class FoxgloveMissing(LiveViewError):
    """The Foxglove SDK is not installed; the message says how to install it."""


def _sdk():
    try:
        import foxglove
    except ImportError as exc:
        raise FoxgloveMissing(
            f"--foxglove needs the Foxglove SDK, which cannot be imported ({exc}); install it "
            f"with: {INSTALL}"
        ) from None
    return foxglove


class LiveView:
    """A Foxglove WebSocket server on HOST:`port` with one channel per topic of `scene`."""

    def __init__(self, scene: Scene, port: int = DEFAULT_PORT, rate: float = 30.0):
        if not 0 <= port <= 65535:
            raise LiveViewError(
                f"--foxglove-port must be 0 to 65535 (0: any free port), not {port}"
            )
        foxglove = _sdk()
        self.scene = scene
        self.rate = rate
        self._subscribed = threading.Event()
        view = self

        class Listener:  # the SDK calls these from its own threads
            def on_subscribe(self, client: Any, channel: Any) -> None:
                view._subscribed.set()

        self._context = foxglove.Context()
        try:
            self.server = foxglove.start_server(
                name="pushpull",
                host=HOST,
                port=port,
                server_listener=Listener(),
                context=self._context,
            )
        except RuntimeError as exc:  # the SDK's error: a port in use or not ours to take
            raise LiveViewError(
                f"cannot serve the live view on {HOST}:{port} ({exc}); choose another port "
                "with --foxglove-port N (0: any free port)"
            ) from None
        self.channels = {
            topic.topic: foxglove.Channel(
                topic.topic,
                schema=foxglove.Schema(
                    name=topic.schema_name, encoding="jsonschema", data=topic.schema_bytes
                ),
                message_encoding="json",
                context=self._context,
            )
            for topic in scene.topics
        }
        self._started: float | None = None

    @property
    def url(self) -> str:
        return f"ws://{HOST}:{self.server.port}"

    def wait_for_client(self, timeout: float | None = None) -> bool:
        """Block until a client subscribes to a topic (True) or `timeout` seconds pass."""
        return self._subscribed.wait(timeout)

    def publish(self, t: int, pos, state, fired=None, step_vectors=None) -> None:
        """Send step `t`, no sooner than `rate` allows."""
        ns, messages = self.scene.messages(t, pos, state, fired, step_vectors)
        if self.rate > 0:
            if self._started is None:
                self._started = time.monotonic() - t / self.rate
            delay = self._started + t / self.rate - time.monotonic()
            if delay > 0:
                time.sleep(delay)
        for topic, msg in messages.items():
            self.channels[topic].log(json.dumps(msg, separators=(",", ":")), log_time=ns)

    def close(self) -> None:
        for channel in self.channels.values():
            channel.close()
        self.server.stop()


class Live:
    """A started live view of one run: `watch` is the runtime's per-step callback."""

    def __init__(self, view: LiveView, offset):
        self.view = view
        self.offset = offset  # [N] each robot's role's first global state id

    def watch(self, t, pos, state, fired, terms=None, total=None) -> None:
        vectors = None if terms is None else (terms[0], total[0])
        self.view.publish(t, pos[0], state[0] - self.offset, fired[0], vectors)

    def close(self) -> None:
        self.view.close()


def start_live_view(team, vectors, args) -> Live:
    """Serve `team`'s run on --foxglove-port, wait for Foxglove to subscribe, and return it."""
    import sys

    import numpy as np

    from pushpull.outputs.scene import role_states
    from pushpull.outputs.vectors import Vectors, team_assemblages, team_terms
    from pushpull.targets.simulate import world_info
    from pushpull.views.style import load_style

    world = world_info(team)
    described = None
    if vectors:
        described = Vectors(
            np.asarray(vectors, dtype=np.int64),
            team_terms(team),
            np.zeros(0),
            np.zeros(0),
            team_assemblages(team),
        )
    palette = load_style(args.style).palette(role_states(world))
    view = LiveView(Scene(world, palette, described), args.foxglove_port, args.foxglove_rate)
    print(
        f"pushpull: live view on {view.url}: in Foxglove, Open connection > Foxglove WebSocket "
        "> that address; the run starts once it subscribes (Ctrl-C to stop)",
        file=sys.stderr,
        flush=True,
    )
    try:
        view.wait_for_client()
    except BaseException:
        view.close()
        raise
    offset = np.zeros(team.world.n_agents, dtype=np.int64)
    for role in team.roles:
        offset[role.agents] = role.first_state
    return Live(view, offset)
