"""Watches a live view as Foxglove does, with a WebSocket client nobody here wrote
(`websocket-client`) speaking the Foxglove WebSocket protocol: the server's `serverInfo`
and `advertise`, a `subscribe` to /coverage and /team, binary message frames (opcode 1:
subscription id, log time, payload), a /coverage grid decoded with the schema the server
advertised (protobuf, through `mcap-protobuf-support`). Prints one JSON document.

Usage: python watch_live.py ws://HOST:PORT TEAM_MESSAGES SECONDS [--stall]
Ends once it has one grid and TEAM_MESSAGES /team messages (exit 0), or after SECONDS
(exit 1, what it saw printed). With --stall it subscribes, then reads nothing more for
SECONDS (a viewer that hangs) and ends.
"""

import base64
import json
import struct
import sys
import time

import websocket
from mcap.records import Schema
from mcap_protobuf.decoder import DecoderFactory


def main(url, wanted_team, seconds, stall=False):
    deadline = time.monotonic() + seconds
    ws = websocket.create_connection(url, subprotocols=["foxglove.sdk.v1"], timeout=seconds)
    seen = {"server": None, "channels": {}, "grid": None, "team": [], "times": 0}
    by_subscription = {}
    decoders = DecoderFactory()
    while time.monotonic() < deadline:
        ws.settimeout(max(0.1, deadline - time.monotonic()))
        try:
            opcode, data = ws.recv_data()
        except websocket.WebSocketTimeoutException:
            break
        if opcode == websocket.ABNF.OPCODE_TEXT:
            message = json.loads(data)
            if message["op"] == "serverInfo":
                seen["server"] = message["name"]
            elif message["op"] == "advertise":
                subscriptions = []
                for channel in message["channels"]:
                    seen["channels"][channel["topic"]] = channel["schemaName"]
                    if channel["topic"] in ("/coverage", "/team"):
                        sid = len(by_subscription) + 1
                        by_subscription[sid] = channel
                        subscriptions.append({"id": sid, "channelId": channel["id"]})
                if subscriptions:
                    ws.send(json.dumps({"op": "subscribe", "subscriptions": subscriptions}))
                    if stall:
                        time.sleep(seconds)
                        json.dump({"stalled": True, "channels": seen["channels"]}, sys.stdout)
                        return
        elif opcode == websocket.ABNF.OPCODE_BINARY:
            if data[0] == 2:
                seen["times"] += 1
                continue
            if data[0] != 1:
                continue
            sid, log_time = struct.unpack_from("<IQ", data, 1)
            payload = data[13:]
            channel = by_subscription[sid]
            if channel["topic"] == "/team":
                team = json.loads(payload)
                seen["team"].append([team["tick"], team["e_dx"], log_time])
            elif seen["grid"] is None:
                schema = Schema(
                    id=1,
                    name=channel["schemaName"],
                    encoding=channel["schemaEncoding"],
                    data=base64.b64decode(channel["schema"]),
                )
                grid = decoders.decoder_for("protobuf", schema)(payload)
                seen["grid"] = {
                    "column_count": grid.column_count,
                    "rows": len(grid.data) // grid.row_stride,
                    "fields": [f.name for f in grid.fields],
                    "log_time": log_time,
                }
        if seen["grid"] is not None and len(seen["team"]) >= wanted_team:
            break
    ws.close()
    json.dump(seen, sys.stdout)
    done = seen["grid"] is not None and len(seen["team"]) >= wanted_team
    sys.exit(0 if done else 1)


if __name__ == "__main__":
    main(sys.argv[1], int(sys.argv[2]), float(sys.argv[3]), "--stall" in sys.argv[4:])
