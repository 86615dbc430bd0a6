#!/usr/bin/env python3
"""An independent check of the support ellipse of each transition (numpy against mcplan).

Thesis §4.3.3 fits "data points of the polygon's convex hull to an ellipse", a least-squares
fit; mcplan's default (`motion.ellipse_fit = "least_squares"`) is Fitzgibbon's direct fit to
the hull's boundary weighted by length (crates/mcplan-stability/src/ellipse.rs). For a plan
folder written by `mcplan climb --out DIR`, this script rebuilds each move's support hull from
the transition posture (soles by their corners, via `mcplan kinematics`), fits it here with
numpy (Fitzgibbon's generalised eigenproblem on the boundary sampled every millimetre), and
prints beside mcplan's ellipse (transitions.json) the centre and semi-axes of both and where
the CoM lies: mcplan's d/s (> 1 outside) and numpy's normalised radius (< 1 inside). A plan
made with `"ellipse_fit": "inscribed"` shows how much smaller the inscribed ellipse is.

Not part of the test suite (the product and its tests need no Python); run it by hand:

    pip install numpy
    cargo build --release
    cargo run --release -- climb --no-simulate --out plan
    python3 scripts/thesis_ellipse_check.py plan [more plan folders]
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


def ellipse_of(conic):
    """Centre and semi-axes (major first) of the ellipse a·[x², xy, y², x, y, 1] = 0."""
    a, b, c, d, e, f = conic
    q = np.array([[a, b / 2], [b / 2, c]])
    centre = np.linalg.solve(2 * q, [-d, -e])
    f0 = f + 0.5 * (d * centre[0] + e * centre[1])
    lam = np.linalg.eigvalsh(q)
    return centre, np.sort(np.sqrt(np.abs(f0 / lam)))[::-1]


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
            # Uniform in length (the midpoints of 0.1 mm pieces), as mcplan weights the boundary.
            boundary = []
            for a, b in zip(h, np.roll(h, -1, axis=0)):
                n = max(1, int(round(np.linalg.norm(b - a) / 1e-4)))
                boundary.extend(a + (k + 0.5) / n * (b - a) for k in range(n))
            boundary = np.array(boundary)
            conic = fit_ellipse(boundary)
            e = move["ellipse"]
            ds = move["com_focal_sum"] / e["string_length"]
            r = normalised_radius(conic, com) if conic is not None else float("nan")
            centre, axes = ellipse_of(conic) if conic is not None else (np.full(2, np.nan), np.full(2, np.nan))
            print(f"{folder}: {'+'.join(move['breaks']) or '-'} -> {'+'.join(move['makes']) or '-'}: "
                  f"mcplan centre ({e['center'][0]:.4f}, {e['center'][1]:.4f}) axes ({e['semi_axes'][0]:.4f}, {e['semi_axes'][1]:.4f}) d/s {ds:.3f}; "
                  f"numpy centre ({centre[0]:.4f}, {centre[1]:.4f}) axes ({axes[0]:.4f}, {axes[1]:.4f}) radius {r:.3f}")


if __name__ == "__main__":
    if len(sys.argv) < 2:
        sys.exit(__doc__)
    for folder in sys.argv[1:]:
        check(folder)
