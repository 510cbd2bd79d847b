"""The live view: a run served on a local Foxglove WebSocket as it runs (`mission run --foxglove`).

pushpull serves the topics of pushpull/outputs/scene.py itself, speaking the Foxglove WebSocket
protocol (subprotocols `foxglove.sdk.v1`, what the Foxglove SDK's server speaks, and
`foxglove.websocket.v1`, its published specification: github.com/foxglove/ws-protocol) through
the `websockets` library (`pip install 'pushpull-robotics[foxglove]'`). The run waits for a
client to subscribe, so that Foxglove sees it from its first step, then sends each step as it is
computed, paced to `rate` steps a second of wall-clock time.

Who may connect. The server listens on 127.0.0.1 only (`host`; nothing is reachable from other
machines). That is not enough on its own: a web page open in the user's browser can open a
WebSocket to 127.0.0.1 too (browsers apply no same-origin rule to WebSockets), and would read the
run. What tells such a page apart is the `Origin` header a browser sends with every WebSocket
handshake, which a page cannot set. So every handshake is checked before it is answered (HTTP
403 otherwise, and one line on stderr naming the origin refused):

- no `Origin` header: a program, not a web page (Foxglove's bridges, the tests' client);
- a page served from this machine: `http(s)://localhost`, `127.0.0.1` or `[::1]`, any port;
- Foxglove's own app: `https://app.foxglove.dev`, and `file://`, the origin of an app loaded
  from files (Foxglove desktop loads its app from file:// URLs);
- each origin given with `--foxglove-origin ORIGIN` (`scheme://host[:port]`, or `null`, the
  origin of sandboxed frames and some desktop apps, which any web site can also produce: allow
  it only knowing that).

Two `Origin` headers, or one that is not one of these, are refused. The Foxglove SDK's own
server (foxglove-sdk 0.30) offers no hook into its handshake, and a front that checks the origin
and forwards to the SDK's server would leave that server's port open to the same pages (a page
can scan the ports of 127.0.0.1), so pushpull does not use it: the protocol's part that a viewer
needs (serverInfo, advertise, subscribe, unsubscribe, message data, status) is small and is
written here.

Stopping. `close` ends the view within about a second, whatever the clients do: it sends what
is queued (for at most DRAIN_S), closes each connection with code 1001 (going away), and cuts
those that do not answer within CLOSE_S. The `mission run` command calls it on Ctrl-C, and
`start_live_view` makes SIGTERM act as Ctrl-C while the view is up, so both stop the run and
close the clients cleanly. A client that does not read loses the oldest messages beyond
BACKLOG, as the Foxglove SDK's server does; it never holds up the run.
"""

from __future__ import annotations

import asyncio
import collections
import contextlib
import json
import re
import signal
import struct
import sys
import threading
import time
from collections.abc import Iterable
from typing import Any

from pushpull.errors import PushpullError, clip
from pushpull.escaping import printable
from pushpull.outputs.scene import Scene

HOST = "127.0.0.1"
DEFAULT_PORT = 8765
INSTALL = "pip install 'pushpull-robotics[foxglove]'  (or: pip install websockets)"
#: The subprotocols served, the preferred first (the Foxglove SDK's server speaks the first).
SUBPROTOCOLS = ("foxglove.sdk.v1", "foxglove.websocket.v1")
#: Origins allowed besides the loopback ones and no Origin at all: Foxglove's web app, and
#: apps loaded from files (Foxglove desktop).
DEFAULT_ORIGINS = ("https://app.foxglove.dev", "file://")
_LOOPBACK = re.compile(r"https?://(localhost|127\.0\.0\.1|\[::1\])(:[0-9]{1,5})?")
_ORIGIN = re.compile(r"[a-z][a-z0-9+.-]*://[^\s/?#@\\]*")
#: Messages queued per client; beyond it the oldest is dropped (a client that does not read).
BACKLOG = 1024
#: The most a client may send in one message (subscriptions are a few hundred bytes).
MAX_MESSAGE = 1 << 16
#: Seconds `close` waits for queued messages to go, then for clients to answer the close.
DRAIN_S = 0.25
CLOSE_S = 0.5
#: Distinct refused origins written to stderr (a page could retry in a loop).
NOTES = 5


class LiveViewError(PushpullError):
    """The live view cannot be served; the message says why and what to do."""

    exit_code = 2


class FoxgloveMissing(LiveViewError):
    """The library the live view needs is not installed; the message says how to install it."""


def _websockets():
    import importlib

    try:
        return importlib.import_module("websockets.asyncio.server")
    except ImportError as exc:
        raise FoxgloveMissing(
            f"--foxglove needs the websockets library, which cannot be imported ({exc}); "
            f"install it with: {INSTALL}"
        ) from None


def check_origin(text: str) -> str:
    """`text` as an origin to allow (lower case), or LiveViewError if it is not one."""
    origin = str(text).strip().lower()
    if origin == "null" or _ORIGIN.fullmatch(origin):
        return origin
    raise LiveViewError(
        f"--foxglove-origin {printable(clip(str(text), 100))!s} is not an origin: give "
        "scheme://host[:port] as a browser sends it (like https://studio.example.org:8443, "
        "no path), or null"
    )


class Origins:
    """Which `Origin` headers a handshake may carry (see the module's docstring)."""

    def __init__(self, allowed: Iterable[str] = DEFAULT_ORIGINS):
        self.allowed = frozenset(check_origin(o) for o in allowed)

    def allows(self, values: list[str]) -> bool:
        """Whether a handshake whose Origin headers are `values` may be answered."""
        if not values:
            return True  # not a browser
        if len(values) > 1:
            return False
        origin = values[0].strip().lower()
        return bool(_LOOPBACK.fullmatch(origin)) or origin in self.allowed


class _Client:
    """One connected client: its subscriptions and what is queued for it."""

    def __init__(self, ws: Any):
        self.ws = ws
        self.subs: dict[int, int] = {}  # subscription id -> channel id
        self.queue: collections.deque[bytes | str] = collections.deque(maxlen=BACKLOG)
        self.wake = asyncio.Event()

    def put(self, message: bytes | str) -> None:
        self.queue.append(message)
        self.wake.set()


def _status(level: int, message: str) -> str:
    return json.dumps({"op": "status", "level": level, "message": message})


def _whole(value: Any, top: int) -> bool:
    return isinstance(value, int) and not isinstance(value, bool) and 0 <= value <= top


class LiveView:
    """A Foxglove WebSocket server on `host`:`port` with one channel per topic of `scene`.

    `origins`: the origins allowed besides no Origin and the loopback ones (see the module's
    docstring); DEFAULT_ORIGINS unless given.
    """

    def __init__(
        self,
        scene: Scene,
        port: int = DEFAULT_PORT,
        rate: float = 30.0,
        origins: Iterable[str] = DEFAULT_ORIGINS,
        host: str = HOST,
    ):
        if not 0 <= port <= 65535:
            raise LiveViewError(
                f"--foxglove-port must be 0 to 65535 (0: any free port), not {port}"
            )
        ws_server = _websockets()
        self.scene = scene
        self.rate = rate
        self.host = host
        self.origins = Origins(origins)
        self._subscribed = threading.Event()
        self._started: float | None = None
        self._closed = False
        self._clients: set[_Client] = set()
        self._refused: set[str] = set()
        self.channels = {topic.topic: k for k, topic in enumerate(scene.topics, start=1)}
        self._server_info = json.dumps(
            {
                "op": "serverInfo",
                "name": "pushpull",
                "capabilities": [],
                "metadata": {"fg-library": "pushpull"},
                "sessionId": str(time.time_ns() // 1_000_000),
            }
        )
        self._advertise = json.dumps(
            {
                "op": "advertise",
                "channels": [
                    {
                        "id": self.channels[topic.topic],
                        "topic": topic.topic,
                        "encoding": "json",
                        "schemaName": topic.schema_name,
                        "schemaEncoding": "jsonschema",
                        "schema": topic.schema_bytes.decode(),
                    }
                    for topic in scene.topics
                ],
            }
        )
        self._loop = asyncio.new_event_loop()
        self._thread = threading.Thread(
            target=self._loop.run_forever, name="pushpull-live-view", daemon=True
        )
        self._thread.start()
        try:
            self.server = asyncio.run_coroutine_threadsafe(
                self._start(ws_server, host, port), self._loop
            ).result()
        except OSError as exc:  # a port in use or not ours to take
            self._end_loop()
            raise LiveViewError(
                f"cannot serve the live view on {host}:{port} ({exc.strerror or exc}); choose "
                "another port with --foxglove-port N (0: any free port)"
            ) from None
        except BaseException:
            self._end_loop()
            raise
        self.port: int = self.server.sockets[0].getsockname()[1]

    # --- the server, in its own thread's event loop -----------------------------------------
    async def _start(self, ws_server: Any, host: str, port: int) -> Any:
        import logging

        quiet = logging.getLogger("pushpull.live")  # the library's own logging stays silent:
        quiet.propagate = False  # what a hostile client makes it say is not for the terminal
        quiet.addHandler(logging.NullHandler())
        return await ws_server.serve(
            self._serve,
            host,
            port,
            process_request=self._check,
            select_subprotocol=self._subprotocol,
            subprotocols=list(SUBPROTOCOLS),
            compression=None,
            max_size=MAX_MESSAGE,
            max_queue=16,
            open_timeout=5,
            close_timeout=CLOSE_S / 2,
            logger=quiet,
        )

    def _check(self, connection: Any, request: Any) -> Any:
        """Refuse a handshake from a web origin not allowed, or without our subprotocols."""
        from http import HTTPStatus

        origins = request.headers.get_all("Origin")
        if not self.origins.allows(origins):
            self._note_refused(origins)
            return connection.respond(
                HTTPStatus.FORBIDDEN, "this live view does not serve pages of that origin\n"
            )
        offered = ",".join(request.headers.get_all("Sec-WebSocket-Protocol"))
        if not any(p.strip() in SUBPROTOCOLS for p in offered.split(",")):
            return connection.respond(
                HTTPStatus.BAD_REQUEST, f"this server speaks {' or '.join(SUBPROTOCOLS)}\n"
            )
        return None

    def _note_refused(self, origins: list[str]) -> None:
        shown = ", ".join(f"'{printable(clip(o, 100))}'" for o in origins)
        if shown in self._refused or len(self._refused) > NOTES:
            return
        self._refused.add(shown)
        if len(self._refused) > NOTES:
            line = "refused more connections from web pages (not shown)"
        elif len(origins) > 1:
            line = f"refused a connection with several Origin headers ({shown})"
        else:
            line = (
                f"refused a connection from a web page of origin {shown}: if that is your "
                "Foxglove, allow it with --foxglove-origin ORIGIN"
            )
        print(f"pushpull: live view: {line}", file=sys.stderr, flush=True)

    @staticmethod
    def _subprotocol(connection: Any, offered: list[str]) -> str | None:
        return next((p for p in SUBPROTOCOLS if p in offered), None)

    async def _serve(self, ws: Any) -> None:
        from websockets.exceptions import ConnectionClosed

        client = _Client(ws)
        writer = None
        try:
            await ws.send(self._server_info)
            await ws.send(self._advertise)
            self._clients.add(client)
            writer = asyncio.get_running_loop().create_task(self._write(client))
            async for message in ws:
                self._on_message(client, message)
        except ConnectionClosed:
            pass
        finally:
            self._clients.discard(client)
            if writer is not None:
                writer.cancel()

    @staticmethod
    async def _write(client: _Client) -> None:
        from websockets.exceptions import ConnectionClosed

        try:
            while True:
                await client.wake.wait()
                client.wake.clear()
                while client.queue:
                    await client.ws.send(client.queue.popleft())
        except ConnectionClosed:
            pass

    def _on_message(self, client: _Client, message: bytes | str) -> None:
        """A client's subscribe or unsubscribe; anything else is answered with a status."""
        if isinstance(message, bytes):
            client.put(_status(1, "this server takes no binary messages"))
            return
        try:
            msg = json.loads(message)
        except ValueError:
            client.put(_status(2, "a message that is not JSON"))
            return
        op = msg.get("op") if isinstance(msg, dict) else None
        if op == "subscribe" and isinstance(msg.get("subscriptions"), list):
            for sub in msg["subscriptions"]:
                self._subscribe(client, sub)
        elif op == "unsubscribe" and isinstance(msg.get("subscriptionIds"), list):
            for sub_id in msg["subscriptionIds"]:
                if _whole(sub_id, 2**32 - 1):
                    client.subs.pop(sub_id, None)
        else:
            what = printable(clip(str(op), 40)) if isinstance(op, str) else "a message"
            client.put(_status(1, f"this server does not answer {what}"))

    def _subscribe(self, client: _Client, sub: Any) -> None:
        ok = (
            isinstance(sub, dict)
            and _whole(sub.get("id"), 2**32 - 1)
            and sub.get("channelId") in self.channels.values()
            and _whole(sub.get("channelId"), 2**32 - 1)
        )
        if not ok:
            client.put(_status(2, "a subscription needs an id (0 to 2^32-1) and a channelId"))
            return
        if sub["id"] in client.subs or sub["channelId"] in client.subs.values():
            client.put(_status(2, "that subscription id or channel is already subscribed"))
            return
        client.subs[sub["id"]] = sub["channelId"]
        self._subscribed.set()

    def _fan_out(self, ns: int, payloads: dict[int, bytes]) -> None:
        for client in list(self._clients):
            for sub_id, channel in client.subs.items():
                data = payloads.get(channel)
                if data is not None:
                    client.queue.append(b"\x01" + struct.pack("<IQ", sub_id, ns) + data)
            client.wake.set()

    async def _shutdown(self) -> None:
        """Send what is queued (DRAIN_S at most), close every connection with 1001 (going
        away), and cut those still open after CLOSE_S."""
        loop = asyncio.get_running_loop()
        deadline = loop.time() + DRAIN_S
        while any(c.queue for c in self._clients) and loop.time() < deadline:
            await asyncio.sleep(0.01)
        self.server.close()
        try:
            await asyncio.wait_for(self.server.wait_closed(), CLOSE_S)
        except TimeoutError:
            # websockets' own records of connections: open ones, then those in a handshake
            for connection in list(getattr(self.server, "all_connections", ())):
                connection.transport.abort()
            for task in list(getattr(self.server, "handler_tasks", ())):
                task.cancel()
            with contextlib.suppress(TimeoutError):
                await asyncio.wait_for(self.server.wait_closed(), CLOSE_S / 2)

    def _end_loop(self) -> None:
        if self._loop.is_running():
            self._loop.call_soon_threadsafe(self._loop.stop)
        self._thread.join(1.0)
        if not self._thread.is_alive():
            self._loop.close()

    # --- the run's side -----------------------------------------------------------------------
    @property
    def url(self) -> str:
        return f"ws://{self.host}:{self.port}"

    def wait_for_client(self, timeout: float | None = None) -> bool:
        """Block until a client subscribes to a topic (True) or `timeout` seconds pass."""
        end = None if timeout is None else time.monotonic() + timeout
        while not self._subscribed.wait(0.1):  # short waits: Ctrl-C acts at once
            if end is not None and time.monotonic() >= end:
                return False
        return True

    def publish(self, t: int, pos, state, fired=None, step_vectors=None) -> None:
        """Send step `t`, no sooner than `rate` allows."""
        if self._closed:
            return
        ns, messages = self.scene.messages(t, pos, state, fired, step_vectors)
        if self.rate > 0:
            if self._started is None:
                self._started = time.monotonic() - t / self.rate
            delay = self._started + t / self.rate - time.monotonic()
            if delay > 0:
                time.sleep(delay)
        payloads = {
            self.channels[topic]: json.dumps(msg, separators=(",", ":")).encode()
            for topic, msg in messages.items()
        }
        self._loop.call_soon_threadsafe(self._fan_out, ns, payloads)

    def close(self) -> None:
        """Stop serving, the clients closed cleanly, within about DRAIN_S + 1.5 x CLOSE_S."""
        if self._closed:
            return
        self._closed = True
        try:
            asyncio.run_coroutine_threadsafe(self._shutdown(), self._loop).result(
                DRAIN_S + 2 * CLOSE_S
            )
        except Exception:  # cut short: what is left ends with the process
            pass
        finally:
            self._end_loop()


class Live:
    """A started live view of one run: `watch` is the runtime's per-step callback."""

    def __init__(self, view: LiveView, offset, restore=None):
        self.view = view
        self.offset = offset  # [N] each robot's role's first global state id
        self._restore = restore  # puts back SIGTERM's handler

    def watch(self, t, pos, state, fired, terms=None, total=None) -> None:
        vectors = None if terms is None else (terms[0], total[0])
        self.view.publish(t, pos[0], state[0] - self.offset, fired[0], vectors)

    def close(self) -> None:
        try:
            self.view.close()
        finally:
            if self._restore is not None:
                self._restore()
                self._restore = None


def _interrupt(signum, frame):
    raise KeyboardInterrupt


def _sigterm_as_ctrl_c():
    """Make SIGTERM raise KeyboardInterrupt, as Ctrl-C does (if nothing else handles it);
    returns what puts the handler back, or None."""
    if threading.current_thread() is not threading.main_thread():
        return None
    if signal.getsignal(signal.SIGTERM) is not signal.SIG_DFL:
        return None
    signal.signal(signal.SIGTERM, _interrupt)
    return lambda: signal.signal(signal.SIGTERM, signal.SIG_DFL)


def start_live_view(team, vectors, args) -> Live:
    """Serve `team`'s run on --foxglove-port, wait for Foxglove to subscribe, and return it.

    `args.foxglove_origin` (a list, if the command has the option): origins allowed besides
    DEFAULT_ORIGINS and the loopback ones.
    """
    import numpy as np

    from pushpull.outputs.scene import role_states
    from pushpull.outputs.vectors import Vectors, team_assemblages, team_terms
    from pushpull.targets.simulate import world_info
    from pushpull.views.style import load_style

    origins = [*DEFAULT_ORIGINS, *(getattr(args, "foxglove_origin", None) or [])]
    Origins(origins)  # a bad --foxglove-origin is refused before anything starts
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
    view = LiveView(
        Scene(world, palette, described), args.foxglove_port, args.foxglove_rate, origins
    )
    restore = _sigterm_as_ctrl_c()
    try:
        print(
            f"pushpull: live view on {view.url}: in Foxglove, Open connection > Foxglove "
            "WebSocket > that address; the run starts once it subscribes (Ctrl-C to stop)",
            file=sys.stderr,
            flush=True,
        )
        view.wait_for_client()
        offset = np.zeros(team.world.n_agents, dtype=np.int64)
        for role in team.roles:
            offset[role.agents] = role.first_state
    except BaseException:
        view.close()
        if restore is not None:
            restore()
        raise
    return Live(view, offset, restore)
