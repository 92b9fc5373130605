"""An independent client of the NDI Combined API for the recorder's tests: PlusToolkit's
ndicapi (PyPI `ndicapi`, module `ndicapy`, the C library scikit-surgerynditracker is built on,
written by other people), driving the tracker on serial port PORT the way
scikit-surgerynditracker's NDITracker does for an Aurora: ndiProbe, ndiOpen, INIT, COMM to
115200, PINIT and PENA (mode D) for every handle, VER:0, TSTART, POLLS polls of MODE (BX or TX,
reply option 0801), TSTOP, close.

    ndicapi_client.py PORT POLLS MODE

Prints one JSON object: {"probe": code, "ver": text, "handles": [..], "polls": [[{"handle",
"frame", "transform" (q0 qx qy qz x y z error, or "MISSING"/"DISABLED")}]], "errors": [..]}.
"""

import json
import sys

import ndicapy as n


def main():
    port, polls, mode = sys.argv[1], int(sys.argv[2]), sys.argv[3]
    out = {"probe": n.ndiProbe(port), "errors": [], "polls": []}
    dev = n.ndiOpen(port)
    if not dev:
        out["errors"].append("ndiOpen failed")
        print(json.dumps(out))
        return

    def command(text):
        reply = n.ndiCommand(dev, text)
        err = n.ndiGetError(dev)
        if err != n.NDI_OKAY:
            out["errors"].append(f"{text}: {n.ndiErrorString(err)}")
        return reply

    command("INIT:")
    command("COMM:{:d}{:03d}{:d}".format(n.NDI_115200, n.NDI_8N1, n.NDI_NOHANDSHAKE))
    handles = []
    command("PHSR:02")
    while n.ndiGetPHSRNumberOfHandles(dev) > 0:
        for i in range(n.ndiGetPHSRNumberOfHandles(dev)):
            h = n.ndiGetPHSRHandle(dev, i)
            handles.append(h)
            command("PINIT:{0:02x}".format(h))
        command("PHSR:02")
    command("PHSR:03")
    for i in range(n.ndiGetPHSRNumberOfHandles(dev)):
        command("PENA:{0:02x}D".format(n.ndiGetPHSRHandle(dev, i)))
    out["ver"] = n.ndiVER(dev, 0)
    out["handles"] = handles
    command("TSTART:")
    for _ in range(polls):
        command(f"{mode}:0801")
        frame = []
        for h in handles:
            # The accessors take the handle as one byte.
            b = bytes([h])
            if mode == "BX":
                t = n.ndiGetBXTransform(dev, b)
                f = n.ndiGetBXFrame(dev, b)
            else:
                t = n.ndiGetTXTransform(dev, b)
                f = n.ndiGetTXFrame(dev, b)
            frame.append({"handle": h, "frame": f, "transform": t if isinstance(t, str) else list(t)})
        out["polls"].append(frame)
    command("TSTOP:")
    n.ndiClose(dev)
    print(json.dumps(out))


if __name__ == "__main__":
    main()
