"""OpenIGTLink messages packed by an independent implementation, for the recorder's tests:
pyigtl (PyPI; the SlicerIGT project's Python OpenIGTLink), written to OUT as one stream.

    igtl_vectors.py OUT

Writes, in order: a TRANSFORM in header version 1 and one in version 2 with metadata, a
uint8 IMAGE (2D) and an int16 IMAGE (3D, big-endian pixels), and prints JSON describing each
(type, device, version, timestamp, matrix or pixels' sum and shape, metadata).
"""

import json
import sys

import numpy as np
import pyigtl


def main():
    out = []
    described = []
    m = np.array([[0.0, -1.0, 0.0, 10.5], [1.0, 0.0, 0.0, -20.25], [0.0, 0.0, 1.0, 30.0], [0, 0, 0, 1]])
    t1 = pyigtl.TransformMessage(m, device_name="StylusToTracker", timestamp=1700000000.25)
    t1.header_version = 1
    t2 = pyigtl.TransformMessage(m * [[1], [1], [1], [1]], device_name="ProbeToTracker", timestamp=1700000001.5)
    t2.header_version = 2
    t2.metadata = {"Status": "OK", "Unit": "mm"}
    for t in (t1, t2):
        out.append(t.pack())
        described.append({
            "type": "TRANSFORM", "device": t.device_name, "version": t.header_version,
            "timestamp": t.timestamp, "matrix": t.matrix[:3, :].tolist(), "metadata": t.metadata,
        })
    img = (np.arange(40 * 30, dtype=np.uint8).reshape(30, 40) * 7) % 251
    i1 = pyigtl.ImageMessage(img, device_name="Image_Reference", timestamp=1700000002.0)
    vol = np.arange(2 * 3 * 4, dtype=">i2").reshape(2, 3, 4) - 5
    i2 = pyigtl.ImageMessage(vol, device_name="Volume", timestamp=1700000003.0)
    for i in (i1, i2):
        out.append(i.pack())
        described.append({
            "type": "IMAGE", "device": i.device_name, "version": i.header_version,
            "timestamp": i.timestamp, "shape": list(i.image.shape),
            "pixels": i.image.astype(np.int64).flatten().tolist(),
        })
    with open(sys.argv[1], "wb") as f:
        f.write(b"".join(out))
    print(json.dumps(described))


if __name__ == "__main__":
    main()
