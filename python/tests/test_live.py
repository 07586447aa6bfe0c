"""`Simulation(..., live=ADDR)`: a Foxglove WebSocket client on loopback (a port the server
picked) sees every trace channel advertised, subscribes to all and receives messages on each
while the run goes; the run's result is the same as without the server."""

from __future__ import annotations

import json
import threading
import time

import pytest

import ahpf
from conftest import metrics_without_wall

pytestmark = pytest.mark.skipif(not ahpf.HAS_LIVE, reason="built without the `live` feature")


def _receive_every_channel(url: str, timeout_s: float = 60.0):
    from websockets.sync.client import connect

    channels, subscribed, got = {}, {}, {}
    deadline = time.monotonic() + timeout_s
    with connect(url, subprotocols=["foxglove.sdk.v1"], open_timeout=10) as ws:
        assert ws.subprotocol == "foxglove.sdk.v1"
        while len(got) < len(ahpf.CHANNELS) and time.monotonic() < deadline:
            try:
                msg = ws.recv(timeout=5)
            except TimeoutError:
                continue
            if isinstance(msg, str):
                v = json.loads(msg)
                if v.get("op") == "advertise":
                    for c in v["channels"]:
                        channels[c["id"]] = c
                    if len(channels) == len(ahpf.CHANNELS) and not subscribed:
                        subs = []
                        for i, (cid, c) in enumerate(sorted(channels.items())):
                            subscribed[i] = c["topic"]
                            subs.append({"id": i, "channelId": cid})
                        ws.send(json.dumps({"op": "subscribe", "subscriptions": subs}))
            elif msg[:1] == b"\x01" and len(msg) >= 13:
                # Opcode 1: message data: subscription id (u32 LE), log time (u64 LE), payload.
                sub = int.from_bytes(msg[1:5], "little")
                got.setdefault(subscribed[sub], bytes(msg[13:]))
    return channels, got


def test_a_websocket_client_receives_every_channel_while_the_run_goes():
    sim = ahpf.Simulation("S2", duration_s=0.3, live="127.0.0.1:0", live_wait_s=60,
                          live_realtime=True)
    url = sim.live_url
    assert url is not None and url.startswith("ws://127.0.0.1:") and not url.endswith(":0")
    out = {}
    runner = threading.Thread(target=lambda: out.setdefault("trace", sim.run()))
    runner.start()  # run() waits (GIL released) for the client below to subscribe
    channels, got = _receive_every_channel(url)
    runner.join(120)
    assert not runner.is_alive()
    advertised = {(c["topic"], c["schemaName"]) for c in channels.values()}
    assert advertised == set(ahpf.CHANNELS)
    assert set(got) == {t for t, _ in ahpf.CHANNELS}
    # The JSON channels carry the trace's own fields.
    joints = json.loads(next(v for t, v in got.items() if t == ahpf.CHANNELS[0][0]))
    assert "q" in joints, joints
    tr = out["trace"]
    assert sim.live_url is None  # the server ended with the run
    plain = ahpf.Simulation("S2", duration_s=0.3).run()
    assert metrics_without_wall(tr.metrics) == metrics_without_wall(plain.metrics)


def test_bad_live_options_are_errors_naming_them():
    with pytest.raises(ValueError, match="live"):
        ahpf.Simulation("S1", live="nowhere")
    with pytest.raises(ValueError, match="live_wait_s"):
        ahpf.Simulation("S1", live="127.0.0.1:0", live_wait_s=-1.0)
