#!/usr/bin/env python3
"""mcplan's whole-body IK against Pink (quadprog backend) on the same problems, side by side.

Not part of the test suite (the product and its tests need no Python); run it by hand:

    pip install pin pin-pink quadprog qpsolvers
    cargo build --release
    taskset -c 1 python3 scripts/pink_compare.py [--rounds 5] [--solves 30]

Problems: examples/ik/crouch_box.json and standing.json (COMAN-23 from its home posture). Pink
gets the same tasks and weights (Pink's cost is √weight), its default configuration limits
(joint limits) and dt = 1. Pink has one level: the hard tasks go into its cost with weight
`--hard-weight` (1e6) and every task has Levenberg–Marquardt damping `--lm-damping` (0.1); that
pair gave Pink its fewest iterations under the stopping rule over weights 1e4–1e8 and dampings
1e-3–1 (`--hard-weight 0` puts the hard tasks in Pink's equality `constraints` instead, where
quadprog finds the first full step infeasible against the joint limits).

The stopping rule is the same on both sides, mcplan's `Converged`: every hard task within 1e-6
(m, rad) and the weighted soft cost Σ wᵢ‖eᵢ‖² changed by less than 0.01 % of itself in the last
iteration (or is below 1e-12), at most 200 iterations. Pink's loop checks it from Pinocchio's
forward kinematics before each step, as mcplan does inside its solve.

Rounds alternate: Pink solves the problem `--solves` times, then `mcplan ik` does (one process,
one reused solver; its `solve_time_us`), and so on. Wall-time medians over every solve of every
round, and CPU-time medians (Pink's process time per solve; mcplan's per round, from the child
processes' CPU time, a run of `solves` + 1 problems less a run of one), which a loaded machine
distorts less.
The residuals of both answers are computed here, by Pinocchio, from the configurations.
"""
import argparse, json, os, resource, statistics, subprocess, sys, tempfile, time, tomllib

import numpy as np
import pinocchio as pin
import pink
import qpsolvers
from pink.tasks import ComTask, FrameTask, PostureTask
from pink.tasks.task import Task

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
PROFILE = os.path.join(ROOT, "assets/models/coman/coman.toml")
SOLVER = "quadprog"


class WorldPointTask(Task):
    """A frame origin's world position on chosen axes (mcplan's frame_position, base_position)."""

    def __init__(self, frame, target, axes, cost=1.0, lm_damping=0.0):
        self.frame, self.target, self.axes = frame, np.asarray(target, float), list(axes)
        super().__init__(cost=cost, lm_damping=lm_damping)

    def compute_error(self, configuration):
        p = configuration.data.oMf[configuration.model.getFrameId(self.frame)].translation
        return (p - self.target)[self.axes]

    def compute_jacobian(self, configuration):
        fid = configuration.model.getFrameId(self.frame)
        j = pin.getFrameJacobian(configuration.model, configuration.data, fid, pin.LOCAL_WORLD_ALIGNED)
        return j[:3][self.axes]

    def __repr__(self):
        return f"WorldPointTask({self.frame}, {self.target}, {self.axes})"


class ComAxesTask(Task):
    """The CoM on chosen world axes (mcplan's com task with a 2- or 3-entry target)."""

    def __init__(self, target, axes, cost=1.0, lm_damping=0.0):
        self.target, self.axes = np.asarray(target, float), list(axes)
        super().__init__(cost=cost, lm_damping=lm_damping)

    def compute_error(self, configuration):
        com = pin.centerOfMass(configuration.model, configuration.data, configuration.q, False)
        return (com - self.target)[self.axes]

    def compute_jacobian(self, configuration):
        return pin.jacobianCenterOfMass(configuration.model, configuration.data, configuration.q)[self.axes]

    def __repr__(self):
        return f"ComAxesTask({self.target}, {self.axes})"


AXES = {"x": [0], "y": [1], "z": [2], "xy": [0, 1], "xyz": [0, 1, 2]}


def build_model(profile):
    model = pin.buildModelFromUrdf(os.path.join(ROOT, "assets/models/coman", profile["urdf"]), pin.JointModelFreeFlyer())
    # The profile's contact points as frames (LHand = l_wrist + offset, …).
    for c in profile["contacts"]:
        parent = model.frames[model.getFrameId(c["frame"])]
        placement = parent.placement * pin.SE3(np.eye(3), np.array(c["offset"], float))
        model.addFrame(pin.Frame("contact:" + c["name"], parent.parentJoint, model.getFrameId(c["frame"]), placement, pin.FrameType.OP_FRAME))
    return model


def frame_name(model, name):
    """mcplan's frame names: a contact point first, then a URDF link (`urdf:NAME` forces it)."""
    if not name.startswith("urdf:") and model.existFrame("contact:" + name):
        return "contact:" + name
    return name.removeprefix("urdf:")


def root_frame(model):
    """The root link's frame (mcplan's base_position task)."""
    return next(f.name for f in model.frames if f.type == pin.FrameType.BODY and f.parentJoint == 1)


def to_pin_q(model, conf):
    q = pin.neutral(model)
    q[:3] = conf["base"]["position"]
    q[3:7] = conf["base"]["quaternion_xyzw"]
    for name, value in conf["joints"].items():
        q[model.joints[model.getJointId(name)].idx_q] = value
    return q


def mcplan(binary, paths):
    out = subprocess.run([binary, "ik", "--problem", *paths], check=True, capture_output=True, text=True).stdout
    return [json.loads(line) for line in out.splitlines()]


def children_cpu():
    r = resource.getrusage(resource.RUSAGE_CHILDREN)
    return r.ru_utime + r.ru_stime


def mcplan_cpu_per_solve(binary, path, solves):
    """CPU seconds per solve of `mcplan ik`: one process with `solves` + 1 problems less one with 1
    (the robot's loading and the process start cancel out)."""
    c0 = children_cpu()
    mcplan(binary, [path])
    c1 = children_cpu()
    lines = mcplan(binary, [path] * (solves + 1))
    c2 = children_cpu()
    return ((c2 - c1) - (c1 - c0)) / solves, lines


class Problem:
    """One problem file, as residual functions (for the stopping rule and the table) and Pink tasks."""

    def __init__(self, model, spec, hard_weight, lm_damping=0.0):
        """`hard_weight`: the hard tasks' weight in Pink's cost; `None` makes them its equality
        constraints instead."""
        self.model, self.spec = model, spec
        self.hard, self.soft = [], []  # (label, error(data, q) -> (kind, vector), weight)
        self.constraints, self.costs = [], []
        for t in spec["tasks"]:
            hard = t["priority"] == "hard"
            w = float(t["weight"]) if not hard else (hard_weight or 1.0)
            kind = t["kind"]
            if kind == "frame_pose":
                f = frame_name(model, t["frame"])
                target = pin.XYZQUATToSE3(np.array(t["target"]["position"] + t["target"]["quaternion_xyzw"], float))
                err = self._pose_error(f, target)
                task = FrameTask(f, position_cost=np.sqrt(w), orientation_cost=np.sqrt(w), lm_damping=lm_damping)
                task.set_target(target)
            elif kind == "frame_position":
                f = frame_name(model, t["frame"])
                axes = AXES[t.get("axes", "xyz")]
                err = self._point_error(f, np.array(t["target"], float), axes)
                task = WorldPointTask(f, t["target"], axes, cost=np.sqrt(w), lm_damping=lm_damping)
            elif kind == "base_position":
                axes = AXES[t.get("axes", "xyz")]
                err = self._point_error(root_frame(model), np.array(t["target"], float), axes)
                task = WorldPointTask(root_frame(model), t["target"], axes, cost=np.sqrt(w), lm_damping=lm_damping)
            elif kind == "com":
                target = np.array(t["target"] + [0.0] * (3 - len(t["target"])), float)
                axes = list(range(len(t["target"])))
                err = self._com_error(target, axes)
                task = ComAxesTask(target, axes, cost=np.sqrt(w), lm_damping=lm_damping)
            elif kind == "posture":
                target = pin.neutral(model)
                cost = np.zeros(model.nv - 6)
                idx = []
                for name, value in t["target"].items():
                    j = model.joints[model.getJointId(name)]
                    target[j.idx_q] = value
                    cost[j.idx_v - 6] = np.sqrt(w)
                    idx.append(j.idx_q)
                err = self._posture_error(target, idx)
                task = PostureTask(cost=cost, lm_damping=lm_damping)
                task.set_target(target)
            else:
                raise SystemExit(f"task kind {kind} is not compared")
            (self.hard if hard else self.soft).append((kind, err, w))
            (self.constraints if hard and hard_weight is None else self.costs).append(task)

    def _pose_error(self, f, target):
        fid = self.model.getFrameId(f)

        def e(data, q):
            x = data.oMf[fid]
            return "pose", (np.linalg.norm(target.translation - x.translation), np.linalg.norm(pin.log3(target.rotation @ x.rotation.T)))

        return e

    def _point_error(self, f, target, axes):
        fid = self.model.getFrameId(f)
        return lambda data, q: ("position", (np.linalg.norm((target - data.oMf[fid].translation)[axes]),))

    def _com_error(self, target, axes):
        return lambda data, q: ("position", (np.linalg.norm((target - data.com[0])[axes]),))

    def _posture_error(self, target, idx):
        return lambda data, q: ("joints", (np.linalg.norm(target[idx] - q[idx]),))

    def evaluate(self, data, q):
        """(largest hard residual, weighted soft cost Σ w‖e‖², soft residuals) at q (kinematics done)."""
        hard = max(max(e(data, q)[1]) for _, e, _ in self.hard)
        soft_parts = [max(e(data, q)[1]) for _, e, _ in self.soft]
        cost = sum(w * v * v for (_, _, w), v in zip(self.soft, soft_parts))
        return hard, cost, soft_parts

    def kinematics(self, data, q):
        pin.forwardKinematics(self.model, data, q)
        pin.updateFramePlacements(self.model, data)
        pin.centerOfMass(self.model, data, q, False)

    def residuals(self, q):
        data = self.model.createData()
        self.kinematics(data, q)
        return self.evaluate(data, q)


def solve_pink(problem, seed, tolerance, max_iterations, soft_tolerance, damping):
    """Pink from `seed` under mcplan's stopping rule; returns (q, iterations)."""
    model = problem.model
    configuration = pink.Configuration(model, model.createData(), seed.copy())
    previous = np.inf
    for it in range(max_iterations + 1):
        pin.centerOfMass(model, configuration.data, configuration.q, False)
        hard, cost, _ = problem.evaluate(configuration.data, configuration.q)
        settled = abs(previous - cost) <= soft_tolerance * cost or cost <= tolerance**2
        previous = cost
        if (hard <= tolerance and settled) or it == max_iterations:
            return configuration.q.copy(), it
        v = pink.solve_ik(configuration, problem.costs, 1.0, solver=SOLVER, damping=damping, constraints=problem.constraints)
        configuration.integrate_inplace(v, 1.0)
    raise AssertionError


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--rounds", type=int, default=5)
    ap.add_argument("--solves", type=int, default=30)
    ap.add_argument("--damping", type=float, default=1e-12, help="Pink's Tikhonov damping (its default)")
    ap.add_argument("--hard-weight", type=float, default=1e6,
                    help="the hard tasks' weight in Pink's cost (0: Pink's equality constraints)")
    ap.add_argument("--lm-damping", type=float, default=0.1, help="Pink's per-task Levenberg–Marquardt damping")
    ap.add_argument("--binary", default=os.path.join(ROOT, "target/release/mcplan"))
    ap.add_argument("problems", nargs="*", default=["crouch_box", "standing"])
    args = ap.parse_args()
    with open(PROFILE, "rb") as f:
        profile = tomllib.load(f)
    model = build_model(profile)
    print(f"Pink {pink.__version__} ({SOLVER}, qpsolvers {qpsolvers.__version__}), Pinocchio {pin.__version__}, "
          f"python {sys.version.split()[0]}; mcplan {args.binary}; hard weight {args.hard_weight:g}, "
          f"LM damping {args.lm_damping:g}, damping {args.damping:g}")
    tmp = tempfile.mkdtemp()
    rows = []
    for name in args.problems:
        path = os.path.join(ROOT, "examples/ik", name + ".json")
        spec = json.load(open(path))
        problem = Problem(model, spec, args.hard_weight or None, args.lm_damping)
        tolerance, max_iterations = spec.get("tolerance", 1e-6), spec.get("max_iterations", 200)
        # mcplan's own seed (the robot's home), read back through a zero-iteration solve.
        zero = os.path.join(tmp, name + "_seed.json")
        json.dump({**spec, "max_iterations": 0}, open(zero, "w"))
        seed = to_pin_q(model, mcplan(args.binary, [zero])[0]["configuration"])
        pink_times, pink_cpu, ours_times, ours_cpu, pink_q, ours = [], [], [], [], None, None
        for _ in range(args.rounds):
            for _ in range(args.solves):
                t0, c0 = time.perf_counter(), time.process_time()
                pink_q, pink_iterations = solve_pink(problem, seed, tolerance, max_iterations, 1e-4, args.damping)
                pink_times.append(time.perf_counter() - t0)
                pink_cpu.append(time.process_time() - c0)
            cpu, lines = mcplan_cpu_per_solve(args.binary, path, args.solves)
            ours_cpu.append(cpu)
            ours_times += [line["solve_time_us"] * 1e-6 for line in lines[1:]]
            ours = lines[-1]
        ours_q = to_pin_q(model, ours["configuration"])
        pr, ore = problem.residuals(pink_q), problem.residuals(ours_q)
        pm, om = statistics.median(pink_times), statistics.median(ours_times)
        pc_, oc = statistics.median(pink_cpu), statistics.median(ours_cpu)
        rows.append((name, pink_iterations, pm, pc_, pr, ours["iterations"], ours["status"], om, oc, ore))
        print(f"{name}: Pink {pink_iterations} it, median {pm * 1e3:.3f} ms wall, {pc_ * 1e3:.3f} ms CPU | mcplan "
              f"{ours['iterations']} it ({ours['status']}), median {om * 1e3:.3f} ms wall, {oc * 1e3:.3f} ms CPU "
              f"(per round) | ratio {pm / om:.1f}x wall, {pc_ / oc:.1f}x CPU")
        print(f"  residuals (Pinocchio): hard max Pink {pr[0]:.1e} / mcplan {ore[0]:.1e}; "
              f"soft cost Pink {pr[1]:.6f} / mcplan {ore[1]:.6f}; soft parts Pink "
              f"{[f'{v:.4f}' for v in pr[2]]} / mcplan {[f'{v:.4f}' for v in ore[2]]}")
    print("\n| problem | Pink it | Pink median wall / CPU | mcplan it | mcplan median wall / CPU | ratio wall / CPU "
          "| largest hard residual Pink / mcplan | soft residuals Pink / mcplan | soft cost Σw‖e‖² Pink / mcplan |")
    print("|---|---|---|---|---|---|---|---|---|")
    for name, pi, pm, pc_, pr, oi, _, om, oc, ore in rows:
        parts = ", ".join(f"{a:.4f} / {b:.4f}" for a, b in zip(pr[2], ore[2]))
        print(f"| {name} | {pi} | {pm * 1e3:.2f} / {pc_ * 1e3:.2f} ms | {oi} | {om * 1e3:.3f} / {oc * 1e3:.3f} ms | "
              f"**{pm / om:.0f}× / {pc_ / oc:.0f}×** | {pr[0]:.1e} / {ore[0]:.1e} | {parts} | {pr[1]:.4f} / {ore[1]:.4f} |")

if __name__ == "__main__":
    main()
