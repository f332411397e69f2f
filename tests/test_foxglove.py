"""crane-bringup --foxglove: a Foxglove WebSocket client (the `websockets` library speaking
the protocol, not the SDK's server code) sees the channels and decodes the messages with
the advertised schemas; a client publish is refused."""

from __future__ import annotations

import asyncio
import json
import os
import signal
import socket
import struct
import subprocess
import sys
import time
from pathlib import Path

import pytest

# Whole graphs as processes (four to six each): under pytest-xdist they run one at a time on
# one worker (the group), as two at once on two cores missed bringup's connect timeout.
pytestmark = [pytest.mark.integration, pytest.mark.xdist_group("process-graphs")]

BIN = Path(sys.executable).parent
SUBPROTOCOL = "foxglove.sdk.v1"


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


async def _session(port: int, deadline: float) -> dict:
    import websockets
    from mcap_ros2._dynamic import generate_dynamic

    while True:  # the bridge starts with the graph
        try:
            ws = await websockets.connect(f"ws://127.0.0.1:{port}", subprotocols=[SUBPROTOCOL])
            break
        except OSError:
            assert time.monotonic() < deadline, "the bridge never listened"
            await asyncio.sleep(0.2)
    async with ws:
        info = json.loads(await ws.recv())
        channels: dict[str, dict] = {}
        while not {"/crane/trolley_state", "/crane/sway_angle"} <= set(channels):
            msg = json.loads(await ws.recv())
            if msg["op"] == "advertise":
                channels.update({c["topic"]: c for c in msg["channels"]})
        wanted = {1: channels["/crane/trolley_state"], 2: channels["/crane/sway_angle"]}
        await ws.send(
            json.dumps(
                {
                    "op": "subscribe",
                    "subscriptions": [{"id": i, "channelId": c["id"]} for i, c in wanted.items()],
                }
            )
        )
        decoders = {
            i: generate_dynamic(c["schemaName"], c["schema"])[c["schemaName"]]
            for i, c in wanted.items()
        }
        decoded: dict[int, list] = {1: [], 2: []}
        while min(len(v) for v in decoded.values()) < 20:
            frame = await ws.recv()
            if isinstance(frame, bytes) and frame[0] == 0x01:  # message data
                sub, _log_time = struct.unpack_from("<IQ", frame, 1)
                decoded[sub].append(decoders[sub](frame[13:]))
        # a viewer tries to publish a joystick: refused
        await ws.send(
            json.dumps(
                {
                    "op": "advertise",
                    "channels": [
                        {
                            "id": 1,
                            "topic": "/crane/joystick",
                            "encoding": "cdr",
                            "schemaName": "crane_interfaces/msg/JoystickCommand",
                        }
                    ],
                }
            )
        )
        status = None
        while status is None:
            frame = await ws.recv()
            if isinstance(frame, str) and json.loads(frame)["op"] == "status":
                status = json.loads(frame)
        return {"info": info, "channels": channels, "decoded": decoded, "status": status}


def test_a_foxglove_client_sees_the_live_graph_and_cannot_publish(tmp_path):
    port = _free_port()
    proc = subprocess.Popen(
        [str(BIN / "crane-bringup"), "paper-000", "--real-time", "--duration", "30",
         "--no-compare", "--foxglove", str(port)],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env=os.environ.copy(),
        start_new_session=True,
    )  # fmt: skip
    try:
        got = asyncio.run(asyncio.wait_for(_session(port, time.monotonic() + 60), 90))
    finally:
        os.killpg(proc.pid, signal.SIGINT)
        out, err = proc.communicate(timeout=60)
    assert got["info"]["capabilities"] == [], got["info"]  # read-only: no clientPublish
    state = got["channels"]["/crane/trolley_state"]
    assert state["encoding"] == "cdr" and state["schemaEncoding"] == "ros2msg"
    assert state["schemaName"] == "crane_interfaces/msg/TrolleyState"
    assert "MSG: std_msgs/Header" in state["schema"]
    states, sways = got["decoded"][1], got["decoded"][2]
    # paper-000: a 10 m rope, the trolley pushed along +x from 0 by the full force
    assert all(abs(s.rope_length - 10.0) < 1e-9 for s in states)
    assert states[-1].header.stamp.sec * 1e9 + states[-1].header.stamp.nanosec > 0
    assert all(abs(s.trolley_angle) < 0.2 for s in sways)
    assert got["status"]["level"] == 2 and "clientPublish" in got["status"]["message"]
    assert "Traceback" not in err, err
