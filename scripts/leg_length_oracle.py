#!/usr/bin/env python3
"""Independent leg lengths of the shipped recordings (pure Python, no mcplan code): per side,
the distance from the hip point to the foot point in every frame where both are tracked, its
90th percentile (nearest rank), and the mean of the two sides, as mcplan-mocap's
`Detection::leg_length` defines it. The points are the shipped mappings' (hip segment origin,
foot contact point), computed here from the raw files:

* C3D (CMU 41 markers): hip = mean(xFWT, xBWT), foot = mean(xHEE, xTOE, xMT5); samples with a
  negative residual (or all zero) are missing.
* BVH: forward kinematics from the OFFSETs and channels; hip = the thigh joint, foot = mean of
  the foot joint and the toe joint (or the foot end site); a cgspeed T-pose frame 0 is skipped.
* DeepMimic humanoid3d: hip → knee (revolute about z) → ankle → the foot box's centre
  (0.045, -0.0225, 0) in the ankle frame, from the character file's attach points.

It also prints the straight-leg length of each skeleton (all joint rotations zero), an upper
bound the percentile should approach from below. The bounds in tests/leg_length.rs came from

    python3 scripts/leg_length_oracle.py
"""
import json
import math
import struct

ROOT = __file__.rsplit("/scripts/", 1)[0] + "/assets/mocap/"


def p90(v):
    v = sorted(v)
    return v[max(1, math.ceil(0.9 * len(v))) - 1]


def mean(ps):
    return [sum(p[k] for p in ps) / len(ps) for k in range(3)]


# --- C3D -------------------------------------------------------------------------------------
def read_c3d(path):
    data = open(path, "rb").read()
    pblock = data[0]
    npoints, nanalog, first, last = struct.unpack_from("<HHHH", data, 2)
    scale, = struct.unpack_from("<f", data, 12)
    dblock, = struct.unpack_from("<H", data, 16)
    assert scale < 0 and nanalog == 0, "float points, no analog only"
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
    start = 512 * (dblock - 1)
    frames = []
    for f in range(last - first + 1):
        row = struct.unpack_from("<%df" % (4 * npoints), data, start + f * 16 * npoints)
        pts = []
        for i in range(npoints):
            x, y, z, r = row[4 * i:4 * i + 4]
            missing = r < 0 or (x == 0 and y == 0 and z == 0)
            pts.append(None if missing else (x / 1000, y / 1000, z / 1000))
        frames.append(pts)
    return [l.split(":")[-1] for l in labels], frames


def c3d_leg(path):
    labels, frames = read_c3d(path)
    out = {}
    for s in "LR":
        hip = [labels.index(s + m) for m in ("FWT", "BWT")]
        foot = [labels.index(s + m) for m in ("HEE", "TOE", "MT5")]
        d = []
        for p in frames:
            if all(p[i] is not None for i in hip + foot):
                d.append(math.dist(mean([p[i] for i in hip]), mean([p[i] for i in foot])))
        out[s] = (p90(d), len(d))
    return out, None


# --- BVH -------------------------------------------------------------------------------------
def rot(axis, deg):
    c, s = math.cos(math.radians(deg)), math.sin(math.radians(deg))
    return {"X": [[1, 0, 0], [0, c, -s], [0, s, c]],
            "Y": [[c, 0, s], [0, 1, 0], [-s, 0, c]],
            "Z": [[c, -s, 0], [s, c, 0], [0, 0, 1]]}[axis]


def mul(a, b):
    return [[sum(a[i][k] * b[k][j] for k in range(3)) for j in range(3)] for i in range(3)]


def apply(m, v):
    return [sum(m[i][k] * v[k] for k in range(3)) for i in range(3)]


def bvh_leg(path, sides, unit, skip_first):
    tokens = open(path).read().split()
    i, joints, stack = 0, [], []
    while tokens[i] != "MOTION":
        t = tokens[i]
        if t in ("ROOT", "JOINT"):
            joints.append({"name": tokens[i + 1], "parent": stack[-1] if stack else None})
            stack.append(len(joints) - 1)
            i += 2
        elif t == "End":
            joints.append({"name": joints[stack[-1]]["name"] + "_End", "parent": stack[-1],
                           "offset": [float(x) for x in tokens[i + 4:i + 7]], "channels": []})
            i += 8
        elif t == "OFFSET":
            joints[stack[-1]]["offset"] = [float(x) for x in tokens[i + 1:i + 4]]
            i += 4
        elif t == "CHANNELS":
            n = int(tokens[i + 1])
            joints[stack[-1]]["channels"] = tokens[i + 2:i + 2 + n]
            i += 2 + n
        elif t == "}":
            stack.pop()
            i += 1
        else:
            i += 1
    nframes = int(tokens[i + 2])
    data = tokens[i + 6:]
    width = sum(len(j["channels"]) for j in joints)
    names = [j["name"] for j in joints]
    # Only the joints on the way to the hips and feet are needed.
    wanted = {names.index(n) for s in sides.values() for n in [s[0]] + s[1]}
    need = set()
    for w in wanted:
        while w is not None:
            need.add(w)
            w = joints[w]["parent"]
    d = {s: [] for s in sides}
    for f in range(1 if skip_first else 0, nframes):
        row = [float(x) for x in data[f * width:(f + 1) * width]]
        k, world = 0, {}
        for ji, j in enumerate(joints):
            if ji not in need:
                k += len(j["channels"])
                continue
            t, r = list(j["offset"]), [[1, 0, 0], [0, 1, 0], [0, 0, 1]]
            for c in j["channels"]:
                v = row[k]
                k += 1
                if c.endswith("position"):
                    t["XYZ".index(c[0])] += v
                else:
                    r = mul(r, rot(c[0], v))
            if j["parent"] is None:
                world[ji] = (t, r)
            else:
                pp, pr = world[j["parent"]]
                world[ji] = ([a + b for a, b in zip(pp, apply(pr, t))], mul(pr, r))
        for s, (hip, feet) in sides.items():
            h = world[names.index(hip)][0]
            ft = mean([world[names.index(n)][0] for n in feet])
            d[s].append(math.dist(h, ft) * unit)
    # Straight leg: every rotation zero, offsets only.
    straight = {}
    for s, (hip, feet) in sides.items():
        def rest(n):
            p, j = [0.0, 0.0, 0.0], names.index(n)
            while j != names.index(hip):
                p = [a + b for a, b in zip(p, joints[j]["offset"])]
                j = joints[j]["parent"]
            return p
        straight[s] = math.dist([0, 0, 0], mean([rest(n) for n in feet])) * unit
    return {s: (p90(v), len(v)) for s, v in d.items()}, straight


# --- DeepMimic -------------------------------------------------------------------------------
def qmat(w, x, y, z):
    n = math.sqrt(w * w + x * x + y * y + z * z)
    w, x, y, z = w / n, x / n, y / n, z / n
    return [[1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]]


def deepmimic_leg(path):
    char = json.load(open(ROOT + "deepmimic/humanoid3d_character.txt"))
    joints = char["Skeleton"]["Joints"]
    attach = {j["Name"]: [j["AttachX"], j["AttachY"], j["AttachZ"]] for j in joints}
    foot = [b for b in char["BodyDefs"] if b["Name"] == "left_ankle"][0]
    foot_c = [foot["AttachX"], foot["AttachY"], foot["AttachZ"]]
    # Frame layout: duration, root position (3), root quaternion (4), then per joint in ID order.
    width = {"spherical": 4, "revolute": 1, "fixed": 0}
    offs, k = {}, 8
    for j in joints[1:]:
        offs[j["Name"]] = k
        k += width[j["Type"]]
    d = {"L": [], "R": []}
    for fr in json.load(open(path))["Frames"]:
        for s, side in (("L", "left"), ("R", "right")):
            rh = qmat(*fr[offs[side + "_hip"]:offs[side + "_hip"] + 4])
            a = fr[offs[side + "_knee"]]
            rk = [[math.cos(a), -math.sin(a), 0], [math.sin(a), math.cos(a), 0], [0, 0, 1]]
            ra = qmat(*fr[offs[side + "_ankle"]:offs[side + "_ankle"] + 4])
            in_knee = [p + q for p, q in zip(attach[side + "_ankle"], apply(ra, foot_c))]
            in_hip = [p + q for p, q in zip(attach[side + "_knee"], apply(rk, in_knee))]
            d[s].append(math.dist([0, 0, 0], apply(rh, in_hip)))
    rest = [a + b + c for a, b, c in zip(attach["left_knee"], attach["left_ankle"], foot_c)]
    straight = math.dist([0, 0, 0], rest)
    return {s: (p90(v), len(v)) for s, v in d.items()}, {"L": straight, "R": straight}


def report(name, res):
    sides, straight = res
    l = sum(v[0] for v in sides.values()) / len(sides)
    per = ", ".join("%s %.4f m (%d frames)" % (s, v[0], v[1]) for s, v in sides.items())
    extra = "" if straight is None else "; straight leg " + ", ".join(
        "%s %.4f" % kv for kv in straight.items())
    print("%s: %.4f m  [%s%s]" % (name, l, per, extra))


report("cmu_85_12_breakdance_long.c3d", c3d_leg(ROOT + "cmu_85_12_breakdance_long.c3d"))
report("cmu_01_08_playground_climb_iclone.bvh", bvh_leg(
    ROOT + "cmu_01_08_playground_climb_iclone.bvh",
    {"L": ("CC_Base_L_Thigh", ["CC_Base_L_Foot", "CC_Base_L_ToeBase"]),
     "R": ("CC_Base_R_Thigh", ["CC_Base_R_Foot", "CC_Base_R_ToeBase"])}, 0.01, False))
report("cmu_05_11_dance_dazfriendly.bvh", bvh_leg(
    ROOT + "cmu_05_11_dance_dazfriendly.bvh",
    {"L": ("lThigh", ["lFoot", "lFoot_End"]), "R": ("rThigh", ["rFoot", "rFoot_End"])},
    0.01, True))  # cm: the reader guesses cm from the rest height (≈ 1.6 m figure)
for clip in ("humanoid3d_crawl.txt", "humanoid3d_getup_facedown.txt"):
    report("deepmimic/" + clip, deepmimic_leg(ROOT + "deepmimic/" + clip))
