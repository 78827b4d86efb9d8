"""A minimal Foxglove WebSocket client for the tests (websockets): it subscribes to every
channel as it is advertised and collects the payloads until the serving process ends."""
from __future__ import annotations

import asyncio
import json
import struct
import time

# The protocol the issue names foxglove.websocket.v1 is spoken by foxglove-sdk 0.30.3 under its
# current name (it refuses the old one with HTTP 400); the Foxglove app offers both.
SUBPROTOCOL = "foxglove.sdk.v1"
MESSAGE_DATA = 0x01   # binary opcode: subscription id u32, log time u64, payload


async def watch(port: int, proc, timeout_s: float):
    """Subscribe to every channel as it is advertised; returns ({channel id: advertised channel},
    {channel id: [payloads]}) once `proc` (a Popen) has ended or timeout_s passed."""
    from websockets.asyncio.client import connect
    from websockets.exceptions import ConnectionClosedOK

    channels, received, subs = {}, {}, {}
    async with connect(f"ws://127.0.0.1:{port}", subprotocols=[SUBPROTOCOL]) as ws:
        assert ws.subprotocol == SUBPROTOCOL
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline and proc.poll() is None:
            try:
                frame = await asyncio.wait_for(ws.recv(), timeout=0.5)
            except asyncio.TimeoutError:
                continue
            except ConnectionClosedOK:   # the server stopped with its process
                break
            if isinstance(frame, bytes):
                assert frame[0] == MESSAGE_DATA
                sub_id, _log_time = struct.unpack_from("<IQ", frame, 1)
                received.setdefault(subs[sub_id], []).append(frame[13:])
                continue
            msg = json.loads(frame)
            if msg["op"] == "advertise":
                new = []
                for ch in msg["channels"]:
                    channels[ch["id"]] = ch
                    subs[len(subs) + 1] = ch["id"]
                    new.append({"id": len(subs), "channelId": ch["id"]})
                await ws.send(json.dumps({"op": "subscribe", "subscriptions": new}))
    return channels, received


