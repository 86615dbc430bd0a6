#!/usr/bin/env python3
"""Optional check of `mcplan export`: the MJCF loads in MuJoCo, its key-frames are the plan's,
and the exported trajectories read back (the MuJoCo qpos CSV, the ROS 2 YAML).

    pip install mujoco pyyaml
    mcplan climb --no-simulate --out plan
    mcplan export --plan plan --mjcf plan/mujoco --ros2 plan/climb.yaml
    python3 scripts/mjcf_check.py plan plan/mujoco plan/climb.yaml

Exits non-zero, saying why, on the first disagreement. Not part of the default tests (no
Python there), like the MuJoCo engine's tests behind the `mujoco` feature.
"""
import csv
import json
import sys

import mujoco
import numpy as np
import yaml


def main(plan, mjcf_dir, ros2_file):
    model = mujoco.MjModel.from_xml_path(f"{mjcf_dir}/climb.xml")
    data = mujoco.MjData(model)
    keyframes = json.load(open(f"{plan}/keyframes.json"))
    stable = [k for k in keyframes["states"] if k["status"] == "stable"]
    assert model.nkey == len(stable), f"{model.nkey} keys for {len(stable)} stable key-frames"
    worst = 0.0
    for i, k in enumerate(stable):
        key = model.key(i)
        assert key.name == f"state{k['index']}", key.name
        qpos = model.key_qpos[i]
        conf = k["configuration"]
        base = conf.get("base", {"position": [0, 0, 0], "quaternion_xyzw": [0, 0, 0, 1]})
        x, y, z, w = base["quaternion_xyzw"]
        worst = max(worst, np.abs(qpos[:7] - np.array(base["position"] + [w, x, y, z])).max())
        for j in range(model.njnt):
            if model.jnt_type[j] != mujoco.mjtJoint.mjJNT_HINGE:
                continue
            name = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_JOINT, j)
            worst = max(worst, abs(qpos[model.jnt_qposadr[j]] - conf["joints"].get(name, 0.0)))
        # The key loads: forward kinematics runs on it.
        mujoco.mj_resetDataKeyframe(model, data, i)
        mujoco.mj_forward(model, data)
    assert worst < 1e-12, f"key-frames differ from keyframes.json by {worst}"
    print(f"{model.nkey} keys equal keyframes.json (max difference {worst:.1e}); "
          f"{model.nbody} bodies, {model.njnt} joints, {model.ngeom} geoms")

    rows = list(csv.reader(open(f"{mjcf_dir}/trajectory_qpos.csv")))
    header, values = rows[0], np.array(rows[1:], dtype=float)
    names = ["root_x", "root_y", "root_z", "root_qw", "root_qx", "root_qy", "root_qz"]
    for j in range(1, model.njnt):
        names.append(mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_JOINT, j))
    assert header == ["time"] + names, "trajectory_qpos.csv columns are not the model's qpos order"
    assert values.shape[1] == model.nq + 1
    print(f"trajectory_qpos.csv: {len(values)} rows of time + {model.nq} qpos, in the model's order")

    msg = yaml.safe_load(open(ros2_file))
    motion = json.load(open(f"{plan}/motion.json"))
    assert msg["joint_names"] == motion["trajectory"]["joint_names"]
    assert len(msg["points"]) == len(motion["trajectory"]["waypoints"])
    for p, w, t in zip(msg["points"], motion["trajectory"]["waypoints"], motion["trajectory"]["knots"]):
        assert p["positions"] == w
        d = p["time_from_start"]
        assert abs(d["sec"] + 1e-9 * d["nanosec"] - t) < 1e-9
    print(f"{ros2_file}: JointTrajectory with {len(msg['points'])} points equal to motion.json's waypoints")


if __name__ == "__main__":
    if len(sys.argv) != 4:
        sys.exit(__doc__)
    main(*sys.argv[1:])
