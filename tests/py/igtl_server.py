"""An independent OpenIGTLink server for the recorder's tests: pyigtl (PyPI; the SlicerIGT
project's Python OpenIGTLink) on 127.0.0.1:PORT, as PLUS Server would stream.

    igtl_server.py PORT SECONDS

Waits (up to 20 s) for a client, then for SECONDS sends TRANSFORM "StylusToTracker" at 50 Hz
(header versions 1 and 2 in turn, version 2 with metadata) and IMAGE "Image_Reference" at
10 Hz (uint8, 64x48), then one TRANSFORM whose CRC is wrong, two good ones, and a header
announcing a body of 2^60 bytes (the client must drop the connection, allocating nothing).
Prints one JSON line: the transforms sent intact ({"t", "matrix"}) and the images ({"t",
"pixels"}).
"""

import json
import struct
import sys
import time

import numpy as np
import pyigtl


class Raw(pyigtl.MessageBase):
    """Bytes sent as they are (a damaged message)."""

    def __init__(self, data):
        super().__init__()
        self._data = data
        # pyigtl sends only messages marked valid.
        self._valid_message = True

    def pack(self):
        return self._data


def matrix(i):
    a = 0.01 * i
    return np.array([
        [np.cos(a), -np.sin(a), 0.0, 10.0 + 0.5 * i],
        [np.sin(a), np.cos(a), 0.0, -20.0],
        [0.0, 0.0, 1.0, 100.0 + 0.25 * i],
        [0.0, 0.0, 0.0, 1.0],
    ])


def main():
    port, seconds = int(sys.argv[1]), float(sys.argv[2])
    server = pyigtl.OpenIGTLinkServer(port=port, local_server=True)
    start = time.monotonic()
    while not server.is_connected():
        if time.monotonic() - start > 20:
            print(json.dumps({"error": "no client within 20 s"}), flush=True)
            sys.exit(3)
        time.sleep(0.01)
    sent = {"transforms": [], "images": []}
    t0 = time.monotonic()
    i = 0
    while time.monotonic() - t0 < seconds:
        t = time.time()
        m = pyigtl.TransformMessage(matrix(i), device_name="StylusToTracker", timestamp=t)
        m.header_version = 1 + i % 2
        if m.header_version == 2:
            m.metadata = {"TransformStatus": "OK"}
        server.send_message(m, wait=True)
        sent["transforms"].append({"t": t, "matrix": matrix(i)[:3, :].tolist()})
        if i % 5 == 0:
            img = ((np.arange(64 * 48).reshape(48, 64) + i) % 256).astype(np.uint8)
            server.send_message(pyigtl.ImageMessage(img, device_name="Image_Reference", timestamp=t), wait=True)
            sent["images"].append({"t": t, "pixels": img.flatten().tolist()})
        i += 1
        time.sleep(max(0.0, t0 + i * 0.02 - time.monotonic()))
    bad = bytearray(pyigtl.TransformMessage(matrix(i), device_name="StylusToTracker", timestamp=time.time()).pack())
    bad[-1] ^= 0xFF
    server.send_message(Raw(bytes(bad)), wait=True)
    for k in range(2):
        t = time.time()
        server.send_message(pyigtl.TransformMessage(matrix(i + 1 + k), device_name="StylusToTracker", timestamp=t), wait=True)
        sent["transforms"].append({"t": t, "matrix": matrix(i + 1 + k)[:3, :].tolist()})
    huge = bytearray(pyigtl.TransformMessage(matrix(0), device_name="StylusToTracker").pack()[:58])
    huge[42:50] = struct.pack(">Q", 1 << 60)
    server.send_message(Raw(bytes(huge)), wait=True)
    time.sleep(1.0)
    server.stop()
    print(json.dumps(sent), flush=True)


if __name__ == "__main__":
    main()
