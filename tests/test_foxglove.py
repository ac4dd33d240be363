"""The Foxglove live view, seen by a real WebSocket client speaking the Foxglove protocol:
advertise -> subscribe -> a LocationFix (protobuf) with the position that was sent."""

from __future__ import annotations

import asyncio
import json
import socket
import struct
import subprocess
import sys
import threading
import time

import pytest

websockets = pytest.importorskip("websockets")

from simstack.resources import REPO_ROOT  # noqa: E402
from simstack.telemetry.foxglove import FoxgloveView, parse_address, plan_geojson  # noqa: E402
from test_telemetry_support import env  # noqa: E402

SUBPROTOCOLS = ["foxglove.sdk.v1", "foxglove.websocket.v1"]


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _proto_fields(buf: bytes) -> dict[int, list]:
    """A protobuf message's top-level fields: doubles (wire type 1), bytes (2), varints (0)."""
    out: dict[int, list] = {}
    i = 0
    while i < len(buf):
        key, i = _varint(buf, i)
        num, wt = key >> 3, key & 7
        if wt == 0:
            v, i = _varint(buf, i)
        elif wt == 1:
            v, i = struct.unpack_from("<d", buf, i)[0], i + 8
        elif wt == 2:
            n, i = _varint(buf, i)
            v, i = buf[i:i + n], i + n
        elif wt == 5:
            v, i = struct.unpack_from("<f", buf, i)[0], i + 4
        else:
            raise ValueError(f"wire type {wt}")
        out.setdefault(num, []).append(v)
    return out


def _varint(buf: bytes, i: int) -> tuple[int, int]:
    shift = v = 0
    while True:
        b = buf[i]
        i += 1
        v |= (b & 0x7F) << shift
        shift += 7
        if not b & 0x80:
            return v, i


async def _first_messages(port: int, topics: list[str], timeout_s: float = 60.0) -> dict[str, tuple[dict, bytes]]:
    """Connect (retrying while the server starts), subscribe to ``topics``, return each one's
    advertised channel and first message payload."""
    t_end = time.monotonic() + timeout_s
    while True:
        try:
            ws = await websockets.connect(f"ws://127.0.0.1:{port}", subprotocols=SUBPROTOCOLS)
            break
        except OSError:
            if time.monotonic() > t_end:
                raise
            await asyncio.sleep(0.1)
    try:
        chans: dict[str, dict] = {}
        while not all(t in chans for t in topics):
            m = await asyncio.wait_for(ws.recv(), timeout_s)
            if isinstance(m, str):
                d = json.loads(m)
                if d.get("op") == "advertise":
                    chans.update({c["topic"]: c for c in d["channels"]})
        subs = {i + 1: t for i, t in enumerate(topics)}
        await ws.send(json.dumps({"op": "subscribe", "subscriptions": [
            {"id": i, "channelId": chans[t]["id"]} for i, t in subs.items()]}))
        got: dict[str, tuple[dict, bytes]] = {}
        while len(got) < len(topics):
            m = await asyncio.wait_for(ws.recv(), timeout_s)
            if isinstance(m, bytes) and m[0] == 1:  # message data: op, subscription id, log time, payload
                sid = struct.unpack_from("<I", m, 1)[0]
                t = subs[sid]
                got.setdefault(t, (chans[t], m[13:]))
        return got
    finally:
        await ws.close()


def test_parse_address():
    assert parse_address(None) == ("127.0.0.1", 8765) and parse_address("") == ("127.0.0.1", 8765)
    assert parse_address("9000") == ("127.0.0.1", 9000) and parse_address("0.0.0.0:9001") == ("0.0.0.0", 9001)
    with pytest.raises(ValueError, match=r"\[HOST:\]PORT"):
        parse_address("localhost:http")


def test_a_client_subscribes_and_receives_the_location_fix():
    view = FoxgloveView("fx", "127.0.0.1", 0, waypoints=[(54.3, 7.4), (54.4, 7.5)], plan_every_wall_s=0.05)
    stop = threading.Event()

    def publish():
        while not stop.is_set():
            view.fix("true", 54.321, 7.654, 1_565_222_400_000_000_000)
            view.fix("dr", 54.3, 7.6, 1_565_222_400_000_000_000)
            view._send_plan(None)
            time.sleep(0.02)

    th = threading.Thread(target=publish, daemon=True)
    th.start()
    try:
        got = asyncio.run(_first_messages(view.port, ["simstack/fx/fix/true", "simstack/fx/plan"], 30))
    finally:
        stop.set()
        th.join()
        view.close()
    ch, payload = got["simstack/fx/fix/true"]
    assert ch["schemaName"] == "foxglove.LocationFix"
    f = _proto_fields(payload)
    assert f[1] == [54.321] and f[2] == [7.654]  # latitude, longitude (foxglove.LocationFix fields 1, 2)
    ch, payload = got["simstack/fx/plan"]
    assert ch["schemaName"] == "foxglove.GeoJSON"
    assert json.loads(_proto_fields(payload)[1][0]) == json.loads(plan_geojson([(54.3, 7.4), (54.4, 7.5)], "fx plan"))


def test_simstack_run_serves_both_tracks_and_the_plan(tmp_path):
    port = _free_port()
    proc = subprocess.Popen(
        [sys.executable, "-m", "simstack", "run", str(REPO_ROOT / "missions/comet/missions/nsb3.mi"),
         "--max-hours", "6", "--speed", "1500", "--no-zenoh", "--no-mcap", "--foxglove", f"127.0.0.1:{port}",
         "--fix-every", "0"], cwd=tmp_path, env=env(), stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        got = asyncio.run(_first_messages(port, ["simstack/nsb3/fix/true", "simstack/nsb3/fix/dr",
                                                 "simstack/nsb3/plan", "simstack/nsb3/state"], 60))
    finally:
        proc.kill()
        proc.communicate()
    for which in ("true", "dr"):
        ch, payload = got[f"simstack/nsb3/fix/{which}"]
        f = _proto_fields(payload)
        assert ch["schemaName"] == "foxglove.LocationFix" and 54.2 < f[1][0] < 54.7 and 7.0 < f[2][0] < 7.6
    plan = json.loads(_proto_fields(got["simstack/nsb3/plan"][1])[1][0])
    assert plan["features"][0]["geometry"]["type"] in ("LineString", "Point")
    state = json.loads(got["simstack/nsb3/state"][1])
    assert "m_depth" in state and "xs_lat" in state


def test_simstack_campaign_serves_each_strategys_legs(tmp_path):
    """`simstack campaign --foxglove`: each strategy's legs on their own channels, both tracks as
    LocationFix near the scenario's origin and the leg's waypoints as GeoJSON, from one server."""
    port = _free_port()
    proc = subprocess.Popen(
        [sys.executable, "-m", "simstack", "campaign", str(REPO_ROOT / "tests/data/campaign/jet_short.toml"),
         "--out", str(tmp_path / "c"), "--foxglove", f"127.0.0.1:{port}"],
        cwd=tmp_path, env=env(), stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    root = "simstack/campaign/straight-goto"
    try:
        got = asyncio.run(_first_messages(port, [f"{root}/fix/true", f"{root}/fix/dr", f"{root}/plan"], 120))
    finally:
        proc.kill()
        out, err = proc.communicate()
    import tomllib

    o = tomllib.loads((REPO_ROOT / "tests/data/campaign/table11_small.toml").read_text())["origin"]
    lat0, lon0 = o["lat_deg"], o["lon_deg"]
    for which in ("true", "dr"):
        ch, payload = got[f"{root}/fix/{which}"]
        f = _proto_fields(payload)
        assert ch["schemaName"] == "foxglove.LocationFix"
        assert abs(f[1][0] - lat0) < 1.0 and abs(f[2][0] - lon0) < 1.5, (f[1], f[2])
    plan = json.loads(_proto_fields(got[f"{root}/plan"][1])[1][0])
    assert plan["features"], plan
