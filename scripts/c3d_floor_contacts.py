#!/usr/bin/env python3
"""Independent check of floor contacts in a float C3D file (Intel processor, no analog):
reads the header, the POINT parameters and the frames with `struct` (no mcplan code, no
c3d library), then prints, per body part, the frame runs where its lowest marker is within
`--tol` of the floor and slower than `--speed`. Used to find the floor-work ranges of CMU
85_12 that mcplan-mocap's tests check.

    python3 scripts/c3d_floor_contacts.py assets/mocap/cmu_85_12_breakdance_long.c3d
"""
import argparse
import math
import struct

PARTS = {
    "LHand": ["LWRA", "LWRB", "LFIN"], "RHand": ["RWRA", "RWRB", "RFIN"],
    "LElbow": ["LELB"], "RElbow": ["RELB"],
    "LKnee": ["LKNE", "LSHN"], "RKnee": ["RKNE", "RSHN"],
    "LFoot": ["LHEE", "LTOE", "LMT5"], "RFoot": ["RHEE", "RTOE", "RMT5"],
}


def read_c3d(path):
    data = open(path, "rb").read()
    pblock = data[0]
    npoints, nanalog, first, last = struct.unpack_from("<HHHH", data, 2)
    scale, = struct.unpack_from("<f", data, 12)
    dblock, = struct.unpack_from("<H", data, 16)
    rate, = struct.unpack_from("<f", data, 20)
    assert scale < 0 and nanalog == 0, "float points, no analog only"
    # Parameters: walk the group/parameter records for POINT:LABELS.
    off = 512 * (pblock - 1) + 4
    groups, labels = {}, []
    while True:
        nlen = struct.unpack_from("<b", data, off)[0]
        if nlen == 0:
            break
        gid = struct.unpack_from("<b", data, off + 1)[0]
        name = data[off + 2:off + 2 + abs(nlen)].decode()
        noff = off + 2 + abs(nlen)
        nxt, = struct.unpack_from("<h", data, noff)
        if gid < 0:
            groups[-gid] = name
        else:
            ptype = struct.unpack_from("<b", data, noff + 2)[0]
            ndim = data[noff + 3]
            dims = list(data[noff + 4:noff + 4 + ndim])
            body = noff + 4 + ndim
            if groups.get(gid) == "POINT" and name == "LABELS" and ptype == -1:
                w, n = dims[0], dims[1] if ndim > 1 else 1
                labels = [data[body + i * w: body + (i + 1) * w].decode().strip() for i in range(n)]
        if nxt == 0:
            break
        off = noff + nxt
    frames = last - first + 1
    start = 512 * (dblock - 1)
    pts = []
    for f in range(frames):
        row = struct.unpack_from("<%df" % (4 * npoints), data, start + f * 16 * npoints)
        pts.append([(row[4 * i], row[4 * i + 1], row[4 * i + 2]) for i in range(npoints)])
    return rate, [l.split(":")[-1] for l in labels], pts


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("file")
    ap.add_argument("--tol", type=float, default=0.07, help="lowest marker below this (m)")
    ap.add_argument("--speed", type=float, default=0.5, help="slower than this (m/s)")
    ap.add_argument("--min-frames", type=int, default=12)
    a = ap.parse_args()
    rate, labels, pts = read_c3d(a.file)
    for part, markers in PARTS.items():
        idx = [labels.index(m) for m in markers]
        low = [min(p[i][2] for i in idx) / 1000.0 for p in pts]
        mean = [[sum(p[i][k] for i in idx) / len(idx) / 1000.0 for k in range(3)] for p in pts]
        on = []
        for f in range(len(pts)):
            g, h = max(f - 3, 0), min(f + 3, len(pts) - 1)
            v = math.dist(mean[g], mean[h]) * rate / (h - g)
            on.append(low[f] < a.tol and v < a.speed)
        runs, f = [], 0
        while f < len(on):
            if on[f]:
                s = f
                while f < len(on) and on[f]:
                    f += 1
                if f - s >= a.min_frames:
                    runs.append((s, f - 1))
            else:
                f += 1
        print(part, " ".join("%d-%d" % r for r in runs))


main()
