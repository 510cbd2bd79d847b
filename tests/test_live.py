"""The live view: `mission run --foxglove` answers a Foxglove WebSocket client on 127.0.0.1."""

from __future__ import annotations

import asyncio
import json
import os
import re
import struct
import subprocess
import sys
from pathlib import Path

import pytest

from pushpull.cli.main import main

ROOT = Path(__file__).resolve().parent.parent
MARK = str(ROOT / "missions/mark.yaml")
STEPS = 20


async def _watch(port: int) -> tuple[list[dict], dict[str, list[tuple[int, dict]]]]:
    """Connect as Foxglove does, subscribe to every channel, collect messages until it closes."""
    import websockets

    ops: list[dict] = []
    got: dict[str, list[tuple[int, dict]]] = {}
    async with websockets.connect(
        f"ws://127.0.0.1:{port}", subprotocols=["foxglove.sdk.v1", "foxglove.websocket.v1"]
    ) as ws:
        while not any(o["op"] == "advertise" for o in ops):
            ops.append(json.loads(await asyncio.wait_for(ws.recv(), 20)))
        channels = {c["id"]: c for o in ops if o["op"] == "advertise" for c in o["channels"]}
        topic_of = {}
        subs = []
        for k, (cid, c) in enumerate(sorted(channels.items())):
            topic_of[k] = c["topic"]
            subs.append({"id": k, "channelId": cid})
        await ws.send(json.dumps({"op": "subscribe", "subscriptions": subs}))
        try:
            while True:
                frame = await asyncio.wait_for(ws.recv(), 20)
                if isinstance(frame, bytes) and frame[0] == 1:  # message data
                    sub, ns = struct.unpack("<IQ", frame[1:13])
                    got.setdefault(topic_of[sub], []).append((ns, json.loads(frame[13:])))
        except (websockets.ConnectionClosed, TimeoutError):
            pass
    return ops, got


def test_the_live_view_advertises_and_sends_every_step():
    pytest.importorskip("websockets")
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
            str(STEPS),
            "--foxglove",
            "--foxglove-port",
            "0",
            "--foxglove-rate",
            "0",
            "--quiet",
        ],
        cwd=ROOT,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env=env,
    )
    try:
        line = ""
        while "ws://" not in line:
            line = proc.stderr.readline()
            assert line, "the run ended without serving: " + proc.stderr.read()
        port = int(re.search(r"ws://127\.0\.0\.1:(\d+)", line).group(1))
        ops, got = asyncio.run(_watch(port))
        assert proc.wait(60) == 0
    finally:
        proc.kill()
    assert ops[0]["op"] == "serverInfo"
    adv = [c for o in ops if o["op"] == "advertise" for c in o["channels"]]
    assert {(c["topic"], c["schemaName"], c["encoding"]) for c in adv} >= {
        ("/scene", "foxglove.SceneUpdate", "json"),
        ("/poses", "foxglove.PosesInFrame", "json"),
        ("/robots", "pushpull.RobotStates", "json"),
    }
    robots = got["/robots"]
    assert [m["step"] for _, m in robots] == list(range(len(robots)))
    assert 1 < len(robots) <= STEPS + 1
    assert [ns for ns, _ in robots] == [t * 1_000_000_000 for t in range(len(robots))]
    _, scene = got["/scene"][0]
    assert {"robot/0", "region/goal"} <= {e["id"] for e in scene["entities"]}


def test_without_the_sdk_the_option_says_how_to_install_it(monkeypatch, capsys):
    monkeypatch.setitem(sys.modules, "websockets.asyncio.server", None)  # the import now fails
    assert main(["mission", "run", MARK, "--steps", "3", "--foxglove", "--quiet"]) == 2
    err = capsys.readouterr().err
    assert "pip install 'pushpull-robotics[foxglove]'" in err and "Traceback" not in err


def test_a_busy_port_is_a_clear_error(capsys):
    pytest.importorskip("websockets")
    import socket

    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        s.listen()
        port = s.getsockname()[1]
        assert (
            main(
                [
                    "mission",
                    "run",
                    MARK,
                    "--steps",
                    "3",
                    "--foxglove",
                    "--foxglove-port",
                    str(port),
                    "--quiet",
                ]
            )
            == 2
        )
    err = capsys.readouterr().err
    assert f"127.0.0.1:{port}" in err and "Traceback" not in err
    assert (
        main(["mission", "run", MARK, "--steps", "3", "--foxglove", "--foxglove-port", "70000"])
        == 2
    )
    assert "--foxglove-port must be 0 to 65535" in capsys.readouterr().err
