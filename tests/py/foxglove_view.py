"""An independent Foxglove WebSocket viewer for the live view's tests: the `websockets` library
(PyPI), not the Foxglove SDK, speaking the Foxglove WebSocket protocol v1 from its spec.

    foxglove_view.py URL SECONDS OUT TOPIC [TOPIC ...]
    foxglove_view.py URL SECONDS --stall

The first form connects with the `foxglove.websocket.v1` subprotocol, checks that `serverInfo`
comes first and then `advertise`, subscribes to the TOPICs (subscription ids 0, 1, ... in their
order), and reads for SECONDS or until the server closes. Every Message Data goes to the file
OUT as records of (u32 subscription id, u64 receive time ns, u32 length, payload), all little
endian. Prints one JSON line: {"channels": {topic: schemaName}, "subscriptions": {id: topic},
"messages": n, "subscribed_ns": when the subscribe was sent (host clock), "statuses": [...], "closed": "how the connection ended"}.

The second form is a viewer that stops reading: a small receive buffer, a one-message queue,
subscribed to every channel, it sleeps SECONDS without reading, then reads what is left and
prints {"closed_by_server": bool, "close_code": the server's close code, or null when the
connection was cut without a close frame (a dropped viewer), "messages_after_stall": n,
"closed": "..."}.
"""

import json
import socket
import struct
import sys
import time
from urllib.parse import urlparse

from websockets.exceptions import ConnectionClosed
from websockets.sync.client import connect

SUBPROTOCOL = "foxglove.websocket.v1"


def open_viewer(url, small):
    """The connection (a context manager)."""
    u = urlparse(url)
    sock = socket.socket(socket.AF_INET6 if ":" in (u.hostname or "") else socket.AF_INET)
    if small:
        sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 4096)
    sock.connect((u.hostname, u.port))
    return connect(
        url,
        sock=sock,
        subprotocols=[SUBPROTOCOL],
        max_queue=1 if small else 1024,
        max_size=64 << 20,
        compression=None,
        open_timeout=10,
    )


def hello(ws):
    """Checks the opening messages; the advertised channels by topic."""
    assert ws.subprotocol == SUBPROTOCOL, ws.subprotocol
    info = json.loads(ws.recv(timeout=10))
    assert info["op"] == "serverInfo", info
    adv = json.loads(ws.recv(timeout=10))
    assert adv["op"] == "advertise", adv
    return {c["topic"]: c for c in adv["channels"]}


def main():
    url, seconds = sys.argv[1], float(sys.argv[2])
    if sys.argv[3] == "--stall":
        with open_viewer(url, small=True) as ws:
            stall(ws, seconds)
    else:
        with open_viewer(url, small=False) as ws:
            view(ws, seconds, sys.argv[3], sys.argv[4:])


def stall(ws, seconds):
    channels = hello(ws)
    subs = [{"id": i, "channelId": c["id"]} for i, c in enumerate(channels.values())]
    ws.send(json.dumps({"op": "subscribe", "subscriptions": subs}))
    time.sleep(seconds)
    n, closed, code = 0, "still open", None
    end = time.monotonic() + 30
    try:
        while time.monotonic() < end:
            ws.recv(timeout=max(0.1, end - time.monotonic()))
            n += 1
    except ConnectionClosed as e:
        closed = repr(e)
        code = e.rcvd.code if e.rcvd is not None else None
    except TimeoutError:
        pass
    print(json.dumps({
        "closed_by_server": closed != "still open",
        "close_code": code,
        "messages_after_stall": n,
        "closed": closed,
    }))


def view(ws, seconds, out, topics):
    channels = hello(ws)
    missing = [t for t in topics if t not in channels]
    if missing:
        print(json.dumps({"error": f"not advertised: {missing}", "channels": list(channels)}))
        sys.exit(3)
    subs = [{"id": i, "channelId": channels[t]["id"]} for i, t in enumerate(topics)]
    ws.send(json.dumps({"op": "subscribe", "subscriptions": subs}))
    subscribed_ns = time.time_ns()
    n, statuses, closed = 0, [], "read for the whole time"
    end = time.monotonic() + seconds
    with open(out, "wb") as f:
        try:
            while True:
                left = end - time.monotonic()
                if left <= 0:
                    break
                try:
                    m = ws.recv(timeout=left)
                except TimeoutError:
                    break
                if isinstance(m, str):
                    statuses.append(json.loads(m))
                    continue
                assert m[0] == 0x01, m[0]
                sub, stamp = struct.unpack_from("<IQ", m, 1)
                payload = m[13:]
                f.write(struct.pack("<IQI", sub, stamp, len(payload)))
                f.write(payload)
                n += 1
        except ConnectionClosed as e:
            closed = repr(e)
    print(json.dumps({
        "channels": {t: c["schemaName"] for t, c in channels.items()},
        "subscriptions": {str(i): t for i, t in enumerate(topics)},
        "messages": n,
        "subscribed_ns": subscribed_ns,
        "statuses": statuses,
        "closed": closed,
    }))


if __name__ == "__main__":
    main()
