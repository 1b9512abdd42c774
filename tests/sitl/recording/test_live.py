"""Live view: a WebSocket client (Foxglove's protocol) sees the recording's channels
advertised, with the same schemas, and receives the same message bytes."""
from __future__ import annotations

import asyncio
import json

import numpy as np
import websockets

from sitl.live import FoxgloveSink
from sitl.recording import Recorder, channel_specs
from sitl.recording.channels import TRUTH
from sitl.simulation import SimConfig, Simulation

SUBPROTOCOL = "foxglove.sdk.v1"
TIMEOUT_S = 10.0


def test_websocket_client_sees_the_live_channels_and_truth_messages():
    sink = FoxgloveSink(port=0)
    sim = Simulation(SimConfig(seed=1))
    rec = Recorder([sink], batch_period_us=100_000)
    rec.attach(sim)
    specs = channel_specs(sim)

    async def client():
        async with websockets.connect(f"ws://127.0.0.1:{sink.port}", subprotocols=[SUBPROTOCOL]) as ws:
            info = json.loads(await asyncio.wait_for(ws.recv(), TIMEOUT_S))
            adv = json.loads(await asyncio.wait_for(ws.recv(), TIMEOUT_S))
            truth = next(c for c in adv["channels"] if c["topic"] == "/truth")
            await ws.send(json.dumps({"op": "subscribe", "subscriptions": [{"id": 7, "channelId": truth["id"]}]}))
            await asyncio.sleep(0.3)
            sim.run_for(0.5)
            frames = []
            while len(frames) < 20:
                frames.append(await asyncio.wait_for(ws.recv(), TIMEOUT_S))
            return info, adv, frames

    try:
        info, adv, frames = asyncio.run(client())
    finally:
        rec.close()
    assert info["op"] == "serverInfo" and adv["op"] == "advertise"
    advertised = {c["topic"]: c for c in adv["channels"]}
    assert set(advertised) == set(specs)
    for topic, spec in specs.items():
        c = advertised[topic]
        assert (c["schemaName"], c["encoding"], c["schemaEncoding"]) == \
            (spec.schema_name, spec.message_encoding, spec.schema_encoding), topic
    assert advertised["/map/location"]["schemaName"] == "foxglove.LocationFix"
    # binary message frames: opcode 1, subscription id, log time (ns), payload
    assert all(isinstance(f, bytes) and f[0] == 1 and int.from_bytes(f[1:5], "little") == 7 for f in frames)
    rows = np.frombuffer(b"".join(f[13:] for f in frames), dtype=TRUTH.dtype)
    stamps = [int.from_bytes(f[5:13], "little") for f in frames]
    assert list(rows["t_us"] * 1000) == stamps
    assert np.all(np.diff(rows["t_us"]) == 10_000)
    assert np.allclose(np.linalg.norm(rows["quaternion"], axis=1), 1.0)
