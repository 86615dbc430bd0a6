#!/usr/bin/env python3
"""Does the CoM of each transition posture lie in the thesis's support ellipse?

mcplan fits the *inscribed* moment ellipse to Csup's support polygon (it certifies
CoM-in-polygon; see crates/mcplan-stability/src/ellipse.rs). Thesis §4.3.3 instead fits
"data points of the polygon's convex hull to an ellipse", a least-squares fit. This script
measures, for a plan folder written by `mcplan climb --out DIR`, where each move's CoM lies
relative to both: the inscribed ellipse's d/s (from transitions.json, > 1 is outside) and the
least-squares ellipse's normalised radius (< 1 is inside), that ellipse fitted by Fitzgibbon's
direct least squares to the hull's boundary sampled densely.

Not part of the test suite (the product and its tests need no Python); run it by hand:

    pip install numpy
    cargo build --release
    cargo run --release -- climb --no-simulate --out plan
    python3 scripts/thesis_ellipse_check.py plan [more plan folders]

Measured 2026-12-24 at the RFoot->RKnee move (the one move outside the inscribed ellipse):
normalised radius 0.79 / 0.81 / 0.87 at 0.25 / 0.275 / 0.31 m (d/s 1.03 / 1.05 / 1.11).
"""
import json, os, subprocess, sys, tempfile, tomllib

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from author_demo import hull  # noqa: E402  (the convex hull, counter-clockwise)

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
MCPLAN = os.path.join(ROOT, "target", "release", "mcplan")


def fit_ellipse(boundary):
    """Fitzgibbon, Pilu & Fisher (1999): the conic a·[x², xy, y², x, y, 1] = 0 minimising the
    algebraic error subject to 4ac − b² = 1; None when no ellipse fits."""
    x, y = boundary[:, 0], boundary[:, 1]
    d = np.vstack([x * x, x * y, y * y, x, y, np.ones_like(x)]).T
    scatter = d.T @ d
    c = np.zeros((6, 6))
    c[0, 2] = c[2, 0] = 2
    c[1, 1] = -1
    w, v = np.linalg.eig(np.linalg.solve(scatter, c))
    for i in range(6):
        a = np.real(v[:, i])
        if 4 * a[0] * a[2] - a[1] ** 2 > 0:
            return a
    return None


def normalised_radius(conic, p):
    """s with centre + (p − centre)/s on the ellipse: < 1 inside."""
    a, b, c, d, e, f = conic
    value = lambda q: a * q[0] ** 2 + b * q[0] * q[1] + c * q[1] ** 2 + d * q[0] + e * q[1] + f
    centre = np.linalg.solve([[2 * a, b], [b, 2 * c]], [-d, -e])
    inside = np.sign(value(centre))
    lo, hi = 1e-9, 1e9
    for _ in range(200):
        mid = (lo * hi) ** 0.5
        if np.sign(value(centre + (p - centre) / mid)) == inside:
            hi = mid
        else:
            lo = mid
    return lo


def rotation(q):
    x, y, z, w = q
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
    ])


def surface_contacts(robot):
    """Corners (contact frame) of the profile's surface contacts, by name."""
    profile = {"coman": "coman.toml", "coman29": "coman29.toml"}[robot]
    with open(os.path.join(ROOT, "assets", "models", "coman", profile), "rb") as f:
        contacts = tomllib.load(f)["contacts"]
    return {c["name"]: [list(np.add(v, c.get("offset", [0, 0, 0]))) for v in c["vertices"]] for c in contacts if c["kind"] == "surface"}


def check(folder):
    motion = json.load(open(os.path.join(folder, "motion.json")))
    surfaces = surface_contacts(motion["robot"])
    transitions = json.load(open(os.path.join(folder, "transitions.json")))
    trajectory = motion["trajectory"]
    labels = motion["labels"]
    for t in transitions:
        for move in t["moves"]:
            if not move.get("ellipse") or not move.get("waypoints"):
                continue
            # The move's transition posture: its first waypoint labelled "transition".
            start, end = move["waypoints"]
            ks = [k for k in range(start, end + 1) if labels[k]["kind"] == "transition"]
            if not ks:
                continue
            k = ks[0]
            config = {"base": motion["base"][k], "joints": dict(zip(trajectory["joint_names"], trajectory["waypoints"][k]))}
            with tempfile.NamedTemporaryFile("w", suffix=".json", delete=False) as f:
                json.dump(config, f)
            out = subprocess.run(
                [MCPLAN, "kinematics", "--robot", motion["robot"], "--config", f.name, "--frames", ",".join(move["supports"])],
                capture_output=True, text=True, check=True,
            ).stdout
            os.unlink(f.name)
            fk = json.loads(out)
            # Point contacts touch their (horizontal) surface below their centres (same x, y);
            # surface contacts (soles) by their polygon's corners.
            points = []
            for fr in fk["frames"]:
                corners = surfaces.get(fr["name"])
                if corners is None:
                    points.append(fr["position"][:2])
                else:
                    r = rotation(fr["quaternion_xyzw"])
                    points.extend((np.array(fr["position"]) + r @ np.array(v))[:2] for v in corners)
            points = np.array(points)
            com = np.array(fk["com"][:2])
            h = np.array(hull([tuple(p) for p in points]))
            if len(h) < 3:
                continue
            boundary = np.array([a + s * (b - a) for a, b in zip(h, np.roll(h, -1, axis=0)) for s in np.linspace(0, 1, 50, endpoint=False)])
            conic = fit_ellipse(boundary)
            ds = move["com_focal_sum"] / move["ellipse"]["string_length"]
            r = normalised_radius(conic, com) if conic is not None else float("nan")
            print(f"{folder}: {'+'.join(move['breaks']) or '-'} -> {'+'.join(move['makes']) or '-'}: "
                  f"inscribed d/s {ds:.3f}, least-squares radius {r:.3f}")


if __name__ == "__main__":
    if len(sys.argv) < 2:
        sys.exit(__doc__)
    for folder in sys.argv[1:]:
        check(folder)
