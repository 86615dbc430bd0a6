#!/usr/bin/env python3
"""Independent BVH forward kinematics (pure Python, rotation matrices, no mcplan code): prints
the world position (file units and axes) of the named joints at the given frames. The values
in mcplan-mocap's tests/readers.rs came from

    python3 scripts/bvh_fk_oracle.py assets/mocap/cmu_05_11_dance_dazfriendly.bvh 1,300 lFoot,rHand,head
    python3 scripts/bvh_fk_oracle.py assets/mocap/cmu_01_08_playground_climb_iclone.bvh 0,400 CC_Base_L_Foot,CC_Base_R_Hand
"""
import math
import sys


def rot(axis, deg):
    c, s = math.cos(math.radians(deg)), math.sin(math.radians(deg))
    return {"X": [[1, 0, 0], [0, c, -s], [0, s, c]],
            "Y": [[c, 0, s], [0, 1, 0], [-s, 0, c]],
            "Z": [[c, -s, 0], [s, c, 0], [0, 0, 1]]}[axis]


def mul(a, b):
    return [[sum(a[i][k] * b[k][j] for k in range(3)) for j in range(3)] for i in range(3)]


def apply(m, v):
    return [sum(m[i][k] * v[k] for k in range(3)) for i in range(3)]


def main():
    path, frames, names = sys.argv[1], [int(f) for f in sys.argv[2].split(",")], sys.argv[3].split(",")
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
    for f in frames:
        row = [float(x) for x in data[f * width:(f + 1) * width]]
        k, world = 0, []
        for j in joints:
            t, r = list(j["offset"]), [[1, 0, 0], [0, 1, 0], [0, 0, 1]]
            for c in j["channels"]:
                v = row[k]
                k += 1
                if c.endswith("position"):
                    t["XYZ".index(c[0])] += v
                else:
                    r = mul(r, rot(c[0], v))
            if j["parent"] is None:
                world.append((t, r))
            else:
                pp, pr = world[j["parent"]]
                world.append(([a + b for a, b in zip(pp, apply(pr, t))], mul(pr, r)))
        for n in names:
            p = world[[j["name"] for j in joints].index(n)][0]
            print("frame %d %s [%.6f, %.6f, %.6f]" % (f, n, p[0], p[1], p[2]))
    assert nframes > max(frames)


main()
