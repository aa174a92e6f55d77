#!/usr/bin/env python3
"""The PR2 right arm in MuJoCo as arm hardware for `fencing sysid record --hardware mujoco`.

What it does
------------
Loads the shipped URDF (runtime/assets/pr2_right_arm.urdf) with MuJoCo's URDF importer and the
same pinned options as runtime/scripts/mujoco_reference.py (1 ms timestep, Euler, contacts off;
its `load_model`), then sets each DoF's damping, armature and friction loss from the command
line -- the "real robot" whose parameters the fit does not know. The PR2's spring
counterbalance is modelled as the runtime's plant does: a passive torque of
``counterbalance * g(q)`` on the shoulder lift and upper-arm roll, g the gravity torque
(MuJoCo's qfrc_bias at rest in a second MjData).

The Rust side (runtime/src/robot/mujoco_bridge.rs) is the controller: it drives this process
through its stdin/stdout, little-endian float64s, one message per 1 ms control period:

    request  b"S" + 7 torques (N*m)     step once with these motor torques
    request  b"J" + 7 q + 7 qd           set the joint state
    request  b"Q"                        quit
    reply    7 q (rad) + 7 qd (rad/s)    the joint state after the request

Nothing else is written to stdout (the loader's report goes to stderr).

How to run it: not by hand; `fencing sysid record --hardware mujoco --python .venv/bin/python`
starts it (set-up: python3 -m venv .venv && .venv/bin/pip install -r
runtime/scripts/requirements-mujoco.txt).
"""

from __future__ import annotations

import argparse
import contextlib
import os
import struct
import sys

import mujoco
import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import mujoco_reference as ref  # noqa: E402

COUNTERBALANCED = (1, 2)  # shoulder lift, upper-arm roll (runtime/src/robot/plant.rs)


def floats(text: str, n: int, name: str) -> list[float]:
    values = [float(v) for v in text.split(",")]
    if len(values) != n or not all(np.isfinite(values)):
        raise SystemExit(f"--{name}: expected {n} finite comma-separated numbers, got {text!r}")
    return values


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--damping", required=True, help="7 joint dampings, N*m*s/rad")
    ap.add_argument("--armature", required=True, help="7 armatures, kg*m^2")
    ap.add_argument("--frictionloss", required=True, help="7 friction losses, N*m")
    ap.add_argument("--counterbalance", type=float, required=True)
    ap.add_argument("--q0", required=True, help="7 initial joint angles, rad")
    args = ap.parse_args(argv)
    n = ref.NDOF
    damping = floats(args.damping, n, "damping")
    armature = floats(args.armature, n, "armature")
    friction = floats(args.frictionloss, n, "frictionloss")
    q0 = floats(args.q0, n, "q0")

    urdf_path = os.path.join(ref.REPO, ref.URDF_REL)
    with contextlib.redirect_stdout(sys.stderr):
        urdf = ref.UrdfModel(urdf_path)
        m, qadr, dadr = ref.load_model(urdf_path, urdf, [])
    for k in range(n):
        m.dof_damping[dadr[k]] = damping[k]
        m.dof_armature[dadr[k]] = armature[k]
        m.dof_frictionloss[dadr[k]] = friction[k]
    d = mujoco.MjData(m)
    dg = mujoco.MjData(m)
    for k in range(n):
        d.qpos[qadr[k]] = q0[k]
    mujoco.mj_forward(m, d)

    inp = sys.stdin.buffer
    out = sys.stdout.buffer
    state = struct.Struct("<14d")
    torques = struct.Struct("<7d")

    def reply():
        out.write(state.pack(*[d.qpos[a] for a in qadr], *[d.qvel[a] for a in dadr]))
        out.flush()

    while True:
        op = inp.read(1)
        if op in (b"", b"Q"):
            return 0
        if op == b"S":
            tau = list(torques.unpack(inp.read(torques.size)))
            q = [d.qpos[a] for a in qadr]
            g = ref.gravity_torque(m, dg, qadr, dadr, q)
            for k in COUNTERBALANCED:
                tau[k] += args.counterbalance * g[k]
            d.qfrc_applied[:] = 0.0
            for k in range(n):
                d.qfrc_applied[dadr[k]] = tau[k]
            mujoco.mj_step(m, d)
        elif op == b"J":
            values = state.unpack(inp.read(state.size))
            for k in range(n):
                d.qpos[qadr[k]] = values[k]
                d.qvel[dadr[k]] = values[n + k]
            mujoco.mj_forward(m, d)
        else:
            print(f"mujoco_arm_server: unknown request {op!r}", file=sys.stderr)
            return 2
        reply()


if __name__ == "__main__":
    sys.exit(main())
