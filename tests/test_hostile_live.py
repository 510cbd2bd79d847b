"""The live view against hostile web pages and clients: only allowed origins get a handshake,
nothing a client sends reaches the terminal or stops the run, and it stops within 2 s of SIGINT
or SIGTERM with its clients closed cleanly (real clients, connecting with `websockets`)."""

from __future__ import annotations

import asyncio
import contextlib
import json
import os
import re
import signal
import socket
import struct
import subprocess
import sys
import time
from pathlib import Path

import pytest
from hostile_names import HOSTILE_NAMES, REFUSED_NAMES

from pushpull.escaping import printable
from pushpull.outputs.live import (
    DEFAULT_ORIGINS,
    HOST,
    LiveView,
    LiveViewError,
    Origins,
    check_origin,
)
from pushpull.outputs.scene import POSES, ROBOTS, SCENE

websockets = pytest.importorskip("websockets")
from websockets.asyncio.client import connect  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
MARK = str(ROOT / "missions/mark.yaml")
PROTOCOLS = ["foxglove.sdk.v1", "foxglove.websocket.v1"]

#: What a browser sends from pages that must be let in.
ALLOWED = [
    None,  # not a browser
    "http://localhost",
    "http://localhost:3000",
    "http://127.0.0.1",
    "http://127.0.0.1:8080",
    "http://[::1]",
    "http://[::1]:5173",
    "https://localhost:8443",
    "https://app.foxglove.dev",
    "HTTPS://APP.FOXGLOVE.DEV",  # origins compare without case
    "file://",
]
#: Origins of pages that must not read the run.
REFUSED = [
    "https://evil.example",
    "http://evil.example:8765",  # DNS rebinding: evil.example resolving to 127.0.0.1
    "http://localhost.evil.example",
    "http://127.0.0.1.nip.io",
    "http://localhost:80@evil.example",
    "https://app.foxglove.dev.evil.example",
    "https://evil.example/?https://app.foxglove.dev",
    "https://xapp.foxglove.dev",
    "http://app.foxglove.dev",  # not Foxglove's (https) page
    "https://app.foxglove.dev:444",
    "http://127.0.0.2",
    "http://0.0.0.0:8765",
    "http://[::2]",
    "http://localhost:8765/path",
    "ws://localhost:8765",
    "null",  # a sandboxed frame of any site
    "file:///etc/passwd",
    "chrome-extension://abcdefghijklmnop",
    "http://localhost:123456",
    "http://loc\u0430lhost",  # Cyrillic a
    "",
    "*",
]


# --- which origins ----------------------------------------------------------------------------
@pytest.mark.parametrize("origin", ALLOWED)
def test_loopback_foxglove_and_program_origins_are_allowed(origin):
    assert Origins().allows([] if origin is None else [origin])


@pytest.mark.parametrize("origin", REFUSED + HOSTILE_NAMES + REFUSED_NAMES)
def test_other_origins_are_refused(origin):
    assert not Origins().allows([origin])


@pytest.mark.parametrize("values", [["http://localhost", "https://evil.example"], ["file://"] * 2])
def test_two_origin_headers_are_refused(values):
    assert not Origins().allows(values)


def test_an_origin_given_is_allowed_and_only_that_one():
    origins = Origins([*DEFAULT_ORIGINS, "https://studio.example.org:8443", "null"])
    assert origins.allows(["https://studio.example.org:8443"])
    assert origins.allows(["null"])
    assert not origins.allows(["https://studio.example.org"])
    assert not origins.allows(["https://studio.example.org:8443.evil.example"])
    assert not Origins().allows(["https://studio.example.org:8443"])


@pytest.mark.parametrize(
    "text",
    [
        "*",
        "https://a.example/",
        "https://a.example/path",
        "a.example",
        "//a.example",
        "http:/a",
        *HOSTILE_NAMES,
        *REFUSED_NAMES,
    ],
)
def test_what_is_not_an_origin_is_a_clear_error(text):
    with pytest.raises(LiveViewError) as info:
        check_origin(text)
    message = str(info.value)
    assert message.startswith("--foxglove-origin ") and "is not an origin" in message
    assert printable(message) == message  # nothing in it acts on a terminal
    assert len(message) < 400


def test_a_bad_origin_option_stops_the_run_before_it_serves(capsys):
    from pushpull.cli.main import build_parser
    from pushpull.outputs import live

    args = build_parser().parse_args(["mission", "run", MARK, "--foxglove", "--foxglove-port", "0"])
    args.foxglove_origin = ["https://ok.example", "\x1b[2Jhttps://bad.example/x"]
    with pytest.raises(LiveViewError) as info:
        live.start_live_view(None, None, args)  # refused before the team is looked at
    assert "\\x1b[2J" in str(info.value) and "\x1b" not in str(info.value)


# --- real handshakes --------------------------------------------------------------------------
class _Scene:
    """The topics of a run, and a step's messages (what LiveView needs of a Scene)."""

    topics = (SCENE, POSES, ROBOTS)

    def messages(self, t, pos, state, fired, vectors):
        msg = {"step": t, "names": [*HOSTILE_NAMES, "\x1b[2J"]}
        return t * 1_000_000_000, {"/robots": msg, "/scene": {"step": t}, "/poses": {"step": t}}


@pytest.fixture
def view():
    v = LiveView(_Scene(), port=0, rate=0, origins=[*DEFAULT_ORIGINS, "https://ok.example"])
    yield v
    v.close()


async def _open(port, origin=None, headers=None, protocols=PROTOCOLS):
    return await connect(
        f"ws://127.0.0.1:{port}",
        origin=origin,
        additional_headers=headers,
        subprotocols=protocols,
        proxy=None,
        open_timeout=10,
    )


def _status_of(port, **kw) -> int:
    async def go():
        try:
            ws = await _open(port, **kw)
        except websockets.InvalidStatus as exc:
            return exc.response.status_code
        await ws.close()
        return 101

    return asyncio.run(go())


def test_the_server_listens_on_loopback_only(view):
    assert HOST == "127.0.0.1"
    assert {s.getsockname()[0] for s in view.server.sockets} == {"127.0.0.1"}
    assert view.url == f"ws://127.0.0.1:{view.port}"


@pytest.mark.parametrize("origin", [o for o in ALLOWED if o] + ["https://ok.example"])
def test_an_allowed_origin_gets_the_handshake(view, origin):
    assert _status_of(view.port, origin=origin) == 101


@pytest.mark.parametrize("origin", [o for o in REFUSED if o and o.isascii()])
def test_a_refused_origin_gets_403(view, origin, capfd):
    assert _status_of(view.port, origin=origin) == 403
    err = capfd.readouterr().err
    assert "refused a connection from a web page of origin" in err and "Traceback" not in err


def test_two_origin_headers_get_403(view):
    headers = [("Origin", "http://localhost"), ("Origin", "https://evil.example")]
    assert _status_of(view.port, headers=headers) == 403


def test_no_foxglove_subprotocol_gets_400(view):
    assert _status_of(view.port, protocols=None) == 400
    assert _status_of(view.port, protocols=["chat"]) == 400


def _raw(port: int, request: bytes) -> bytes:
    with socket.create_connection(("127.0.0.1", port), timeout=10) as s:
        s.sendall(request)
        return s.recv(4096)


def test_an_origin_that_would_act_on_a_terminal_is_shown_escaped(view, capfd):
    origin = b"https://evil.example\x9b2J\xe2\x80\xae"  # C1 CSI, and a right-to-left override
    reply = _raw(
        view.port,
        b"GET / HTTP/1.1\r\nHost: 127.0.0.1\r\nUpgrade: websocket\r\nConnection: Upgrade\r\n"
        b"Sec-WebSocket-Key: dGhlIHNhbXBsZSBub25jZQ==\r\nSec-WebSocket-Version: 13\r\n"
        b"Sec-WebSocket-Protocol: foxglove.sdk.v1\r\nOrigin: " + origin + b"\r\n\r\n",
    )
    assert reply.startswith(b"HTTP/1.1 403")
    err = capfd.readouterr().err
    assert "\\x9b" in err and "\x9b" not in err and "\x1b" not in err


def test_a_refused_origin_is_noted_once_and_few_are_noted(view, capfd):
    for k in range(12):
        assert _status_of(view.port, origin=f"https://evil{k % 8}.example") == 403
    lines = capfd.readouterr().err.splitlines()
    assert 1 < len(lines) <= 7
    assert lines[-1].endswith("(not shown)")


@pytest.mark.parametrize(
    "request_bytes",
    [
        b"\x00\xff" * 100,
        b"GET / HTTP/1.1\r\n\r\n",
        b"GET / HTTP/1.1\r\nHost: x\r\nUpgrade: websocket\r\n\r\n",
        b"GET / HTTP/1.1\r\n" + b"X: " + b"a" * 100_000 + b"\r\n\r\n",
        b"POST / HTTP/1.1\r\nContent-Length: 5\r\n\r\nhello",
    ],
)
def test_garbage_on_the_port_is_answered_and_not_printed(view, capfd, request_bytes):
    with contextlib.suppress(OSError):  # cut off: fine
        _raw(view.port, request_bytes)
    assert _status_of(view.port) == 101  # still serving
    assert capfd.readouterr().err == ""


def test_hostile_client_messages_get_a_status_and_the_run_goes_on(view, capfd):
    async def go():
        ws = await _open(view.port)
        info, adv = json.loads(await ws.recv()), json.loads(await ws.recv())
        assert info["op"] == "serverInfo" and adv["op"] == "advertise"
        channels = {c["topic"]: c["id"] for c in adv["channels"]}
        bad = [
            "not json",
            "[]",
            "null",
            '{"op": 1}',
            '{"op": "\\u001b[2J"}',
            '{"op": "advertise", "channels": []}',
            '{"op": "subscribe", "subscriptions": "x"}',
            b"\x01binary",
        ]
        subs = [
            {"id": -1, "channelId": 1},
            {"id": 2**32, "channelId": 1},
            {"id": "1", "channelId": 1},
            {"id": True, "channelId": 1},
            {"id": 1.5, "channelId": 1},
            {"id": 1, "channelId": 99},
            {"id": 1, "channelId": True},
            {"id": 1},
            "x",
        ]
        for m in bad:
            await ws.send(m)
        await ws.send(json.dumps({"op": "subscribe", "subscriptions": subs}))
        statuses = []
        while len(statuses) < len(bad) + len(subs):
            statuses.append(json.loads(await asyncio.wait_for(ws.recv(), 10)))
        assert {s["op"] for s in statuses} == {"status"}
        assert all("\x1b" not in s["message"] for s in statuses)
        assert not view._subscribed.is_set()
        good = {"op": "subscribe", "subscriptions": [{"id": 7, "channelId": channels["/robots"]}]}
        await ws.send(json.dumps(good))
        await ws.send(json.dumps(good))  # the same again: refused, the first one stays
        assert json.loads(await asyncio.wait_for(ws.recv(), 10))["op"] == "status"
        assert await asyncio.to_thread(view.wait_for_client, 10)
        view.publish(3, None, None)
        frame = await asyncio.wait_for(ws.recv(), 10)
        assert frame[0] == 1 and struct.unpack("<IQ", frame[1:13]) == (7, 3_000_000_000)
        assert json.loads(frame[13:])["names"][-1] == "\x1b[2J"  # data, as JSON
        await ws.send("x" * (1 << 17))  # over the size limit: this connection is closed
        with pytest.raises(websockets.ConnectionClosed):
            await asyncio.wait_for(ws.recv(), 10)
        assert ws.close_code == 1009

    asyncio.run(go())
    assert _status_of(view.port) == 101
    assert capfd.readouterr().err == ""


def test_a_client_that_does_not_read_does_not_hold_up_the_run(view):
    async def go():
        ws = await _open(view.port)
        adv = [json.loads(await ws.recv()) for _ in range(2)][1]
        await ws.send(
            json.dumps(
                {
                    "op": "subscribe",
                    "subscriptions": [
                        {"id": c["id"], "channelId": c["id"]} for c in adv["channels"]
                    ],
                }
            )
        )
        await asyncio.to_thread(view.wait_for_client, 10)
        return ws

    ws = asyncio.run(go())  # its loop ends: nothing reads this connection any more
    t = time.monotonic()
    for step in range(5000):
        view.publish(step, None, None)
    assert time.monotonic() - t < 10
    t = time.monotonic()
    view.close()
    assert time.monotonic() - t < 2
    del ws


def test_close_closes_the_clients_with_going_away(view):
    async def go():
        ws = await _open(view.port)
        await ws.recv()
        t = time.monotonic()
        await asyncio.to_thread(view.close)
        assert time.monotonic() - t < 2
        with pytest.raises(websockets.ConnectionClosed):
            while True:
                await asyncio.wait_for(ws.recv(), 5)
        return ws.close_code

    assert asyncio.run(go()) == 1001


def test_close_does_not_wait_for_a_handshake_that_never_comes(view):
    with socket.create_connection(("127.0.0.1", view.port)):
        time.sleep(0.2)
        t = time.monotonic()
        view.close()
        assert time.monotonic() - t < 2


# --- stopping a run ---------------------------------------------------------------------------
def _serve(rate: str) -> tuple[subprocess.Popen, int]:
    env = {**os.environ, "PYTHONUNBUFFERED": "1"}
    proc = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "pushpull",
            "mission",
            "run",
            MARK,
            "--steps",
            "1000000",
            "--no-stop",
            "--foxglove",
            "--foxglove-port",
            "0",
            "--foxglove-rate",
            rate,
            "--quiet",
        ],
        cwd=ROOT,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env=env,
    )
    line = proc.stderr.readline()
    found = re.search(r"ws://127\.0\.0\.1:(\d+)", line)
    if found is None:
        proc.kill()
        raise AssertionError("the run did not serve: " + line + proc.communicate()[1])
    return proc, int(found.group(1))


@pytest.mark.slow
@pytest.mark.parametrize("signum", [signal.SIGINT, signal.SIGTERM], ids=["SIGINT", "SIGTERM"])
@pytest.mark.parametrize("case", ["waiting", "silent", "reading", "stalled"])
def test_a_signal_stops_the_live_view_within_2_s(case, signum):
    """waiting: no client yet; silent: a connection that never sends its handshake; reading: a
    subscribed client; stalled: a subscribed client that stops reading, the run going flat out."""
    proc, port = _serve("0" if case == "stalled" else "20")

    async def go():
        ws = raw = None
        if case == "silent":
            raw = socket.create_connection(("127.0.0.1", port))
        elif case in ("reading", "stalled"):
            ws = await _open(port)
            adv = [json.loads(await ws.recv()) for _ in range(2)][1]
            subs = [{"id": c["id"], "channelId": c["id"]} for c in adv["channels"]]
            await ws.send(json.dumps({"op": "subscribe", "subscriptions": subs}))
            for _ in range(5):
                await asyncio.wait_for(ws.recv(), 30)
        await asyncio.sleep(0.5 if case == "stalled" else 0.2)
        t = time.monotonic()
        os.kill(proc.pid, signum)
        code = None
        if case == "reading":
            with pytest.raises(websockets.ConnectionClosed):
                while True:
                    await asyncio.wait_for(ws.recv(), 5)
            code = ws.close_code
        while proc.poll() is None and time.monotonic() - t < 10:
            await asyncio.sleep(0.01)
        if raw is not None:
            raw.close()
        return time.monotonic() - t, code

    try:
        took, code = asyncio.run(go())
        _, err = proc.communicate(timeout=30)
    finally:
        proc.kill()
    assert took < 2.0, f"stopped {took:.1f} s after the signal"
    assert proc.returncode == 130, err
    assert "Traceback" not in err and "interrupted" in err, err
    if case == "reading":
        assert code == 1001  # closed cleanly: going away


def test_without_websockets_the_option_says_how_to_install_it(monkeypatch):
    from pushpull.outputs.live import FoxgloveMissing

    monkeypatch.setitem(sys.modules, "websockets.asyncio.server", None)  # the import now fails
    with pytest.raises(FoxgloveMissing) as info:
        LiveView(_Scene(), port=0)
    assert "pip install 'pushpull-robotics[foxglove]'" in str(info.value)
    assert info.value.exit_code == 2
