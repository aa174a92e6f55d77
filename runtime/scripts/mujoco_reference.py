#!/usr/bin/env python3
"""MuJoCo reference trajectories for the shipped PR2 right arm (runtime/assets/pr2_right_arm.urdf).

What it does
------------
Loads the URDF with MuJoCo's own URDF importer (``mujoco.MjModel.from_xml_path``), pins the
simulation options (1 ms timestep, Euler integrator -- implicit in joint damping --, gravity
(0, 0, -9.81), contacts off, the URDF's ``<dynamics damping>``, armature 0.01 kg*m^2 and no
friction loss on all 7 arm DoFs), cross-checks MuJoCo's import against an independent numpy
model built straight from the URDF (fused-body inertias, gravity torque, mass matrix), and then
simulates a few 2 s cases. In every 1 ms step k (t = k * 0.001 s) the joint torque, computed from
the state at the start of the step, is

    tau_j(t) = g_j(q_k) + sum_{i=1..3} A_ji * sin(2*pi*f_ji*t + phi_ji)

where g(q) is MuJoCo's gravity generalized force (``qfrc_bias`` at qvel = 0 in a second MjData)
and (A, f, phi) are drawn from a seeded numpy Generator (f in [0.2, 3] Hz, phi in [0, 2*pi)); the
amplitudes of a case are scaled down (factor recorded) until its trajectory stays at least
0.1 rad inside every joint limit. The torque goes into ``qfrc_applied`` (no actuators, so it is
never clamped to the URDF's effort limits), then ``mj_step`` is called once.

MuJoCo's Euler step, as checked numerically by this script (h = timestep, D = diag(damping),
M includes armature, c = qfrc_bias(q_k, v_k) = Coriolis/centrifugal + gravity):

    (M(q_k) + h*D) * (v_{k+1} - v_k) / h = tau_k - c(q_k, v_k) - D*v_k
    q_{k+1} = q_k + h * v_{k+1}

i.e. semi-implicit Euler with the damping force taken at v_{k+1}.

How to run it (from the repository root)
----------------------------------------
    python3 -m venv .venv
    .venv/bin/pip install -r runtime/scripts/requirements-mujoco.txt
    .venv/bin/python runtime/scripts/mujoco_reference.py

Optional: ``--out PATH`` (default runtime/tests/fixtures/mujoco_arm_trajectories.json),
``--seed N`` (default 20240611).

What it writes
--------------
runtime/tests/fixtures/mujoco_arm_trajectories.json: the model and option summary, the joint
names/limits, for each case its q0/qd0, the sine triples [amplitude_nm, frequency_hz, phase_rad]
per joint (already multiplied by amplitude_scale, which is recorded for information) and the
trajectory sampled every 10 steps (t = 0, 0.01, ..., 2.0 s: 201 rows of 7 joint angles and
velocities), plus "static_checks": MuJoCo's gravity torque, bias force at (q0, qd0) and 7x7
joint-space mass matrix (armature included) at each case's q0. All arrays are in the joint order
of "joint_names"; floats are rounded to 12 significant digits.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
import xml.etree.ElementTree as ET

import mujoco
import numpy as np

REPO = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))
URDF_REL = "runtime/assets/pr2_right_arm.urdf"
OUT_REL = "runtime/tests/fixtures/mujoco_arm_trajectories.json"
SCRIPT_REL = "runtime/scripts/mujoco_reference.py"

JOINT_NAMES = [
    "r_shoulder_pan_joint",
    "r_shoulder_lift_joint",
    "r_upper_arm_roll_joint",
    "r_elbow_flex_joint",
    "r_forearm_roll_joint",
    "r_wrist_flex_joint",
    "r_wrist_roll_joint",
]
NDOF = len(JOINT_NAMES)

TIMESTEP_S = 0.001
GRAVITY = (0.0, 0.0, -9.81)
ARMATURE_KGM2 = 0.01
DURATION_S = 2.0
RECORD_EVERY = 10
LIMIT_MARGIN_RAD = 0.1  # the trajectory must stay this far inside every limited joint's range
SCALE_SHRINK = 0.8  # amplitude_scale *= this until the margin holds
N_SINES = 3
FREQ_RANGE_HZ = (0.2, 3.0)
# Per-sine amplitude scale, N*m: each of a joint's 3 amplitudes is base * U(0.5, 1.0). Tuned so
# each joint moves a few tenths of a radian in 2 s: the shoulder pan and lift carry
# 10 N*m*s/rad of damping, so they get more than the 2 N*m first guess; the upper-arm, forearm
# and wrist rolls (0.1 N*m*s/rad, light) and the wrist flex get less.
AMPLITUDE_BASE_NM = [8.0, 6.0, 0.5, 2.0, 0.1, 0.1, 0.15]
AMPLITUDE_DRAW = (0.5, 1.0)

# q0 rad, qd0 rad/s, in JOINT_NAMES order. Each q0 is at least 0.3 rad inside every limit.
CASES = [
    {
        "name": "elbow_bent_rolled",
        "q0": [-0.3, 0.3, -1.5, -1.2, 1.5, -1.0, 0.0],
        "qd0": [0.0] * 7,
    },
    {
        "name": "reach_forward",
        "q0": [-0.2, 0.5, 0.0, -1.0, 0.0, -0.6, 0.0],
        "qd0": [0.0] * 7,
    },
    {
        "name": "high_guard",
        "q0": [-0.8, 0.1, -0.8, -1.8, -1.0, -1.2, 1.0],
        "qd0": [0.0] * 7,
    },
    {
        "name": "moving_start",
        "q0": [-0.5, 0.7, -1.2, -1.0, 0.5, -0.9, -0.5],
        "qd0": [0.5, -0.4, 0.5, 0.5, 0.0, 0.0, 0.6],
    },
    {
        # No random torque at all: gravity compensation only, from a moving start. Isolates the
        # Coriolis/centrifugal terms and the damping from the torque input.
        "name": "coast_gravity_comp_only",
        "q0": [-0.4, 0.4, -1.0, -1.4, 0.8, -1.0, 0.3],
        "qd0": [0.5, 0.4, -0.3, 0.4, 0.3, -0.3, 0.3],
        "no_sines": True,
    },
]


def r12(x: float) -> float:
    """Round to 12 significant digits (plain float for JSON)."""
    x = float(x)
    if not math.isfinite(x):
        raise ValueError(f"non-finite value {x}")
    if x == 0.0:
        return 0.0
    return float(f"{x:.12g}")


def rnd(a):
    """Round a nested list/array to 12 significant digits."""
    if isinstance(a, np.ndarray):
        a = a.tolist()
    if isinstance(a, (list, tuple)):
        return [rnd(v) for v in a]
    if isinstance(a, (bool, np.bool_)):
        return bool(a)
    if isinstance(a, (int, np.integer)):
        return int(a)
    if isinstance(a, (float, np.floating)):
        return r12(a)
    return a


# ---------------------------------------------------------------------------------------------
# The URDF read directly (xml.etree): damping, limits, and an independent rigid-body model.
# ---------------------------------------------------------------------------------------------


def rpy_matrix(rpy) -> np.ndarray:
    r, p, y = rpy
    cr, sr, cp, sp, cy, sy = math.cos(r), math.sin(r), math.cos(p), math.sin(p), math.cos(y), math.sin(y)
    rx = np.array([[1, 0, 0], [0, cr, -sr], [0, sr, cr]])
    ry = np.array([[cp, 0, sp], [0, 1, 0], [-sp, 0, cp]])
    rz = np.array([[cy, -sy, 0], [sy, cy, 0], [0, 0, 1]])
    return rz @ ry @ rx


def axis_angle(axis, angle) -> np.ndarray:
    a = np.asarray(axis, float)
    a = a / np.linalg.norm(a)
    k = np.array([[0, -a[2], a[1]], [a[2], 0, -a[0]], [-a[1], a[0], 0]])
    return np.eye(3) + math.sin(angle) * k + (1 - math.cos(angle)) * (k @ k)


def floats(s, default):
    return [float(v) for v in s.split()] if s is not None else list(default)


class UrdfModel:
    """The URDF's tree, read with xml.etree: enough for FK, gravity and the mass matrix."""

    def __init__(self, path: str):
        root = ET.parse(path).getroot()
        self.links = {}
        for link in root.findall("link"):
            inertial = link.find("inertial")
            if inertial is None:
                self.links[link.get("name")] = None
                continue
            origin = inertial.find("origin")
            xyz = floats(origin.get("xyz") if origin is not None else None, [0, 0, 0])
            rpy = floats(origin.get("rpy") if origin is not None else None, [0, 0, 0])
            mass = float(inertial.find("mass").get("value"))
            i = inertial.find("inertia")
            g = lambda k: float(i.get(k, "0"))  # noqa: E731
            inertia = np.array(
                [[g("ixx"), g("ixy"), g("ixz")], [g("ixy"), g("iyy"), g("iyz")], [g("ixz"), g("iyz"), g("izz")]]
            )
            rot = rpy_matrix(rpy)
            self.links[link.get("name")] = (mass, np.array(xyz), rot @ inertia @ rot.T)
        self.joints = {}
        self.children = {}
        child_links = set()
        for j in root.findall("joint"):
            origin = j.find("origin")
            xyz = floats(origin.get("xyz") if origin is not None else None, [0, 0, 0])
            rpy = floats(origin.get("rpy") if origin is not None else None, [0, 0, 0])
            ax = j.find("axis")
            lim = j.find("limit")
            dyn = j.find("dynamics")
            rec = {
                "name": j.get("name"),
                "type": j.get("type"),
                "parent": j.find("parent").get("link"),
                "child": j.find("child").get("link"),
                "xyz": np.array(xyz),
                "rot": rpy_matrix(rpy),
                "axis": np.array(floats(ax.get("xyz") if ax is not None else None, [1, 0, 0])),
                "lower": float(lim.get("lower", "0")) if lim is not None else 0.0,
                "upper": float(lim.get("upper", "0")) if lim is not None else 0.0,
                "effort": float(lim.get("effort", "0")) if lim is not None else 0.0,
                "velocity": float(lim.get("velocity", "0")) if lim is not None else 0.0,
                "damping": float(dyn.get("damping", "0")) if dyn is not None else 0.0,
                "friction": float(dyn.get("friction", "0")) if dyn is not None else 0.0,
            }
            self.joints[rec["name"]] = rec
            self.children.setdefault(rec["parent"], []).append(rec)
            child_links.add(rec["child"])
        roots = [n for n in self.links if n not in child_links]
        assert len(roots) == 1, roots
        self.root = roots[0]

    def walk(self, q: dict):
        """World pose of every link and, per moving joint, (world axis, world origin, subtree links)."""
        poses = {self.root: (np.eye(3), np.zeros(3))}
        jinfo = {}
        order = []

        def rec(link):
            order.append(link)
            rl, pl = poses[link]
            for j in self.children.get(link, []):
                rj = rl @ j["rot"]
                pj = pl + rl @ j["xyz"]
                if j["type"] in ("revolute", "continuous"):
                    axis_w = rj @ (j["axis"] / np.linalg.norm(j["axis"]))
                    jinfo[j["name"]] = (axis_w, pj)
                    rj = rj @ axis_angle(j["axis"], q[j["name"]])
                elif j["type"] != "fixed":
                    raise ValueError(f"unsupported joint type {j['type']}")
                poses[j["child"]] = (rj, pj)
                rec(j["child"])

        rec(self.root)
        return poses, jinfo

    def subtree(self, joint_name):
        out = []

        def rec(link):
            out.append(link)
            for j in self.children.get(link, []):
                rec(j["child"])

        rec(self.joints[joint_name]["child"])
        return out

    def gravity_and_mass(self, qvec, gravity=GRAVITY, armature=ARMATURE_KGM2):
        """Gravity generalized force g(q) (the torque that holds the arm still) and M(q)."""
        q = dict(zip(JOINT_NAMES, qvec))
        poses, jinfo = self.walk(q)
        gvec = np.array(gravity)
        subtrees = {n: set(self.subtree(n)) for n in JOINT_NAMES}
        g = np.zeros(NDOF)
        M = np.zeros((NDOF, NDOF))
        for name, body in self.links.items():
            if body is None:
                continue
            mass, com_local, inertia_local = body
            rl, pl = poses[name]
            com = pl + rl @ com_local
            inertia = rl @ inertia_local @ rl.T
            jv = np.zeros((3, NDOF))
            jw = np.zeros((3, NDOF))
            for k, jn in enumerate(JOINT_NAMES):
                if name in subtrees[jn]:
                    a, o = jinfo[jn]
                    jv[:, k] = np.cross(a, com - o)
                    jw[:, k] = a
            g -= mass * (jv.T @ gvec)
            M += mass * jv.T @ jv + jw.T @ inertia @ jw
        M += armature * np.eye(NDOF)
        return g, M


# ---------------------------------------------------------------------------------------------
# MuJoCo
# ---------------------------------------------------------------------------------------------


def load_model(urdf_path: str, urdf: UrdfModel, notes: list):
    m = mujoco.MjModel.from_xml_path(urdf_path)
    print(f"MuJoCo {mujoco.__version__}: nbody={m.nbody} njnt={m.njnt} nv={m.nv} ngeom={m.ngeom}")
    print("  bodies:", [m.body(i).name for i in range(m.nbody)])
    print("  joints (MuJoCo order):", [m.joint(i).name for i in range(m.njnt)])
    assert m.nv == NDOF and m.njnt == NDOF, (m.nv, m.njnt)

    qadr = [int(m.joint(n).qposadr[0]) for n in JOINT_NAMES]
    dadr = [int(m.joint(n).dofadr[0]) for n in JOINT_NAMES]
    for n in JOINT_NAMES:
        assert m.jnt_type[m.joint(n).id] == mujoco.mjtJoint.mjJNT_HINGE, n

    # Options.
    assert np.allclose(m.opt.gravity, GRAVITY), m.opt.gravity
    m.opt.gravity[:] = GRAVITY
    if m.opt.timestep != TIMESTEP_S:
        notes.append(f"timestep: imported {m.opt.timestep} s, set to {TIMESTEP_S} s")
    m.opt.timestep = TIMESTEP_S
    m.opt.integrator = mujoco.mjtIntegrator.mjINT_EULER
    m.opt.disableflags |= mujoco.mjtDisableBit.mjDSBL_CONTACT
    assert not (m.opt.disableflags & mujoco.mjtDisableBit.mjDSBL_EULERDAMP)
    assert not (m.opt.disableflags & mujoco.mjtDisableBit.mjDSBL_DAMPER)

    # Damping from the URDF's <dynamics damping>; MuJoCo's importer should agree.
    urdf_damping = [urdf.joints[n]["damping"] for n in JOINT_NAMES]
    imported = [float(m.dof_damping[a]) for a in dadr]
    if np.allclose(imported, urdf_damping, rtol=0, atol=1e-12):
        notes.append(f"dof_damping: MuJoCo's URDF import read <dynamics damping> = {imported}")
    else:
        notes.append(f"dof_damping: MuJoCo imported {imported}, overwritten with the URDF's {urdf_damping}")
    for a, dmp in zip(dadr, urdf_damping):
        m.dof_damping[a] = dmp
    imported_arm = [float(m.dof_armature[a]) for a in dadr]
    notes.append(f"dof_armature: imported {imported_arm}, set to {ARMATURE_KGM2} on all 7 DoFs")
    imported_fl = [float(m.dof_frictionloss[a]) for a in dadr]
    notes.append(f"dof_frictionloss: imported {imported_fl}, set to 0")
    for a in dadr:
        m.dof_armature[a] = ARMATURE_KGM2
        m.dof_frictionloss[a] = 0.0
    # Nothing else passive: no springs, no gravity compensation by body_gravcomp.
    assert np.all(m.jnt_stiffness == 0), m.jnt_stiffness
    assert np.all(m.body_gravcomp == 0), m.body_gravcomp
    assert np.all(m.jnt_margin == 0), m.jnt_margin
    assert m.nu == 0 and m.neq == 0, (m.nu, m.neq)

    # Limits as imported; they must match the URDF.
    for n in JOINT_NAMES:
        j = urdf.joints[n]
        jid = m.joint(n).id
        lim = bool(m.jnt_limited[jid])
        assert lim == (j["type"] == "revolute"), (n, lim, j["type"])
        if lim:
            assert np.allclose(m.jnt_range[jid], [j["lower"], j["upper"]], atol=1e-12), (n, m.jnt_range[jid])
    return m, qadr, dadr


def check_fused_bodies(m, urdf: UrdfModel, notes: list):
    """MuJoCo fuses the fixed-joint links (fusestatic); check each body's mass/COM/inertia."""
    # Group URDF links by the moving joint above them: the MuJoCo body that carries them.
    groups = {}

    def rec(link, owner, r, p):
        groups.setdefault(owner, []).append((link, r, p))
        for j in urdf.children.get(link, []):
            if j["type"] == "fixed":
                rec(j["child"], owner, r @ j["rot"], p + r @ j["xyz"])
            else:
                rec(j["child"], j["child"], np.eye(3), np.zeros(3))

    rec(urdf.root, "world", np.eye(3), np.zeros(3))
    report = []
    for owner, members in groups.items():
        names = [l for l, _, _ in members]
        if owner == "world":
            report.append(f"world <- {names} (welded to the world; their mass plays no part)")
            continue
        bid = m.body(owner).id
        mass = 0.0
        msum = np.zeros(3)
        parts = []
        for link, r, p in members:
            body = urdf.links[link]
            if body is None:
                continue
            bm, com, inertia = body
            c = p + r @ com
            parts.append((bm, c, r @ inertia @ r.T))
            mass += bm
            msum += bm * c
        com = msum / mass
        inertia = np.zeros((3, 3))
        for bm, c, ic in parts:
            d = c - com
            inertia += ic + bm * (np.dot(d, d) * np.eye(3) - np.outer(d, d))
        rq = np.zeros(9)
        mujoco.mju_quat2Mat(rq, m.body_iquat[bid])
        rq = rq.reshape(3, 3)
        mj_inertia = rq @ np.diag(m.body_inertia[bid]) @ rq.T
        assert abs(m.body_mass[bid] - mass) < 1e-9, (owner, m.body_mass[bid], mass)
        assert np.allclose(m.body_ipos[bid], com, atol=1e-9), (owner, m.body_ipos[bid], com)
        assert np.allclose(mj_inertia, inertia, atol=1e-9), (owner, mj_inertia, inertia)
        if len(names) > 1:
            report.append(f"{owner} <- {names}: mass {mass:.6g} kg")
    notes.append("fused bodies (mass, COM and inertia tensor match a numpy fusion of the URDF): " + "; ".join(report))
    return report


def forward_at(m, dg, qadr, dadr, q, qd=None):
    """Put the arm at q (and qd, else at rest), every other coordinate zero, and run mj_forward."""
    dg.qpos[:] = 0.0
    dg.qvel[:] = 0.0
    for k in range(NDOF):
        dg.qpos[qadr[k]] = q[k]
        if qd is not None:
            dg.qvel[dadr[k]] = qd[k]
    mujoco.mj_forward(m, dg)


def gravity_torque(m, dg, qadr, dadr, q):
    """MuJoCo's gravity generalized force at q (qfrc_bias with zero velocity)."""
    forward_at(m, dg, qadr, dadr, q)
    return np.array([dg.qfrc_bias[dadr[k]] for k in range(NDOF)])


def mass_matrix(m, dg, qadr, dadr, q):
    forward_at(m, dg, qadr, dadr, q)
    full = np.zeros((m.nv, m.nv))
    mujoco.mj_fullM(m, dg, full)
    return full[np.ix_(dadr, dadr)]


def bias_force(m, dg, qadr, dadr, q, qd):
    forward_at(m, dg, qadr, dadr, q, qd)
    return np.array([dg.qfrc_bias[dadr[k]] for k in range(NDOF)])


def check_euler_step(m, qadr, dadr):
    """One step from a moving state against the update formula in this file's docstring."""
    d = mujoco.MjData(m)
    q = np.array([-0.4, 0.5, -1.0, -1.1, 0.6, -0.9, 0.2])
    v = np.array([0.3, -0.5, 0.7, 0.4, -0.6, 0.8, 1.0])
    tau = np.array([1.0, -2.0, 0.5, 0.7, 0.1, -0.05, 0.08])
    for k in range(NDOF):
        d.qpos[qadr[k]] = q[k]
        d.qvel[dadr[k]] = v[k]
        d.qfrc_applied[dadr[k]] = tau[k]
    dg = mujoco.MjData(m)
    M = mass_matrix(m, dg, qadr, dadr, q)
    c = bias_force(m, dg, qadr, dadr, q, v)
    D = np.diag([m.dof_damping[a] for a in dadr])
    h = m.opt.timestep
    v1 = v + h * np.linalg.solve(M + h * D, tau - c - D @ v)
    q1 = q + h * v1
    mujoco.mj_step(m, d)
    got_v = np.array([d.qvel[a] for a in dadr])
    got_q = np.array([d.qpos[a] for a in qadr])
    assert np.allclose(got_v, v1, rtol=0, atol=1e-12), (got_v, v1)
    assert np.allclose(got_q, q1, rtol=0, atol=1e-12), (got_q, q1)
    assert d.nefc == 0
    # And the explicit-damping variant is measurably different (so the check has teeth).
    v1e = v + h * np.linalg.solve(M, tau - c - D @ v)
    return float(np.max(np.abs(got_v - v1))), float(np.max(np.abs(v1e - v1)))


def draw_sines(rng: np.random.Generator):
    """Per joint, 3 [amplitude_nm, frequency_hz, phase_rad] with unit amplitude_scale."""
    sines = []
    for k in range(NDOF):
        amp = AMPLITUDE_BASE_NM[k] * rng.uniform(*AMPLITUDE_DRAW, size=N_SINES)
        freq = rng.uniform(*FREQ_RANGE_HZ, size=N_SINES)
        phase = rng.uniform(0.0, 2.0 * math.pi, size=N_SINES)
        sines.append([[float(a), float(f), float(p)] for a, f, p in zip(amp, freq, phase)])
    return sines


def sine_torque(sines, t):
    return np.array([sum(a * math.sin(2.0 * math.pi * f * t + p) for a, f, p in js) for js in sines])


def simulate(m, qadr, dadr, q0, qd0, sines):
    """2 s at 1 kHz; returns (t, q, qd) sampled every RECORD_EVERY steps, min limit margin, max |tau|."""
    d = mujoco.MjData(m)
    dg = mujoco.MjData(m)
    for k in range(NDOF):
        d.qpos[qadr[k]] = q0[k]
        d.qvel[dadr[k]] = qd0[k]
    mujoco.mj_forward(m, d)
    nsteps = int(round(DURATION_S / TIMESTEP_S))
    limited = [bool(m.jnt_limited[m.joint(n).id]) for n in JOINT_NAMES]
    ranges = [m.jnt_range[m.joint(n).id].copy() for n in JOINT_NAMES]
    ts, qs, qds = [], [], []
    min_margin = math.inf
    max_tau = np.zeros(NDOF)
    max_qd = np.zeros(NDOF)

    def state():
        return (np.array([d.qpos[a] for a in qadr]), np.array([d.qvel[a] for a in dadr]))

    for step in range(nsteps + 1):
        q, qd = state()
        if not (np.all(np.isfinite(q)) and np.all(np.isfinite(qd))):
            return None
        for k in range(NDOF):
            if limited[k]:
                min_margin = min(min_margin, q[k] - ranges[k][0], ranges[k][1] - q[k])
        max_qd = np.maximum(max_qd, np.abs(qd))
        if step % RECORD_EVERY == 0:
            ts.append(step * TIMESTEP_S)
            qs.append(q)
            qds.append(qd)
        if step == nsteps:
            break
        t = step * TIMESTEP_S
        tau = gravity_torque(m, dg, qadr, dadr, q) + sine_torque(sines, t)
        max_tau = np.maximum(max_tau, np.abs(tau))
        d.qfrc_applied[:] = 0.0
        for k in range(NDOF):
            d.qfrc_applied[dadr[k]] = tau[k]
        mujoco.mj_step(m, d)
        if d.nefc != 0:
            return None  # a joint limit became active: the caller shrinks the amplitudes
        assert abs(d.time - (step + 1) * TIMESTEP_S) < 1e-9
    return np.array(ts), np.array(qs), np.array(qds), min_margin, max_tau, max_qd


# ---------------------------------------------------------------------------------------------
# JSON: one array row per line so the fixture stays small and diffable.
# ---------------------------------------------------------------------------------------------


def dump(obj, indent=0):
    pad = "  " * indent
    inner = "  " * (indent + 1)
    if isinstance(obj, dict):
        if not obj:
            return "{}"
        items = [f"{inner}{json.dumps(k)}: {dump(v, indent + 1)}" for k, v in obj.items()]
        return "{\n" + ",\n".join(items) + "\n" + pad + "}"
    if isinstance(obj, list):
        if all(not isinstance(v, (dict, list)) for v in obj):
            return "[" + ", ".join(json.dumps(v) for v in obj) + "]"
        if all(isinstance(v, list) and all(not isinstance(w, (dict, list)) for w in v) for v in obj) and len(obj) <= 4:
            # a joint's sine triples stay on one line
            return "[" + ", ".join(dump(v) for v in obj) + "]"
        items = [inner + dump(v, indent + 1) for v in obj]
        return "[\n" + ",\n".join(items) + "\n" + pad + "]"
    return json.dumps(obj)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--out", default=os.path.join(REPO, OUT_REL))
    ap.add_argument("--seed", type=int, default=20240611)
    args = ap.parse_args(argv)

    urdf_path = os.path.join(REPO, URDF_REL)
    urdf = UrdfModel(urdf_path)
    notes = []
    m, qadr, dadr = load_model(urdf_path, urdf, notes)
    fused = check_fused_bodies(m, urdf, notes)
    step_err, explicit_diff = check_euler_step(m, qadr, dadr)
    notes.append(
        "Euler step matches (M + h*D)(v1 - v0)/h = tau - c - D*v0, q1 = q0 + h*v1 to "
        f"{step_err:.1e} rad/s (explicit damping would differ by {explicit_diff:.1e} rad/s)"
    )
    for n in notes:
        print("  " + n)

    limited = [bool(m.jnt_limited[m.joint(n).id]) for n in JOINT_NAMES]
    ranges = [m.jnt_range[m.joint(n).id].tolist() if lim else None for n, lim in zip(JOINT_NAMES, limited)]

    rng = np.random.default_rng(args.seed)
    dg = mujoco.MjData(m)
    cases_out, static_out = [], []
    worst_model_gap = (0.0, 0.0)
    print(f"\nseed {args.seed}; {DURATION_S} s per case at {TIMESTEP_S * 1000:g} ms")
    for case in CASES:
        q0 = np.array(case["q0"], float)
        qd0 = np.array(case["qd0"], float)
        for k in range(NDOF):
            if limited[k]:
                margin = min(q0[k] - ranges[k][0], ranges[k][1] - q0[k])
                assert margin >= 0.3, (case["name"], JOINT_NAMES[k], margin)
        unit = draw_sines(rng)  # drawn for every case so each case's draw is fixed by the seed
        if case.get("no_sines"):
            unit = [[] for _ in range(NDOF)]
        scale = 1.0
        while True:
            # Rounded as written, so the file reproduces the torques exactly.
            sines = rnd([[[a * scale, f, p] for a, f, p in js] for js in unit])
            res = simulate(m, qadr, dadr, q0, qd0, sines)
            if res is not None and res[3] >= LIMIT_MARGIN_RAD:
                break
            if case.get("no_sines"):
                raise SystemExit(f"{case['name']}: leaves the limit margin with no sines; change q0/qd0")
            scale *= SCALE_SHRINK
            assert scale > 1e-3, case["name"]
        ts, qs, qds, min_margin, max_tau, max_qd = res
        max_dq = np.max(np.abs(qs - q0), axis=0)

        g0 = gravity_torque(m, dg, qadr, dadr, q0)
        M0 = mass_matrix(m, dg, qadr, dadr, q0)
        c0 = bias_force(m, dg, qadr, dadr, q0, qd0)
        assert np.allclose(M0, M0.T, atol=1e-12)
        # Independent numpy model from the URDF.
        g_np, M_np = urdf.gravity_and_mass(q0)
        gap = (float(np.max(np.abs(g_np - g0))), float(np.max(np.abs(M_np - M0))))
        assert gap[0] < 1e-9 and gap[1] < 1e-9, (case["name"], gap)
        worst_model_gap = (max(worst_model_gap[0], gap[0]), max(worst_model_gap[1], gap[1]))

        effort = np.array([urdf.joints[n]["effort"] for n in JOINT_NAMES])
        vlim = np.array([urdf.joints[n]["velocity"] for n in JOINT_NAMES])
        print(
            f"  {case['name']:<24} scale {scale:.4g}  min margin to limits {min_margin:.3f} rad\n"
            f"    max|q-q0| rad   {np.array2string(max_dq, precision=3)}\n"
            f"    max|qd| rad/s   {np.array2string(max_qd, precision=3)}  (URDF velocity limits exceeded: "
            f"{[JOINT_NAMES[k] for k in range(NDOF) if max_qd[k] > vlim[k]]})\n"
            f"    max|tau| N*m    {np.array2string(max_tau, precision=3)}  (URDF effort limits exceeded: "
            f"{[JOINT_NAMES[k] for k in range(NDOF) if max_tau[k] > effort[k]]})"
        )
        cases_out.append(
            {
                "name": case["name"],
                "q0_rad": rnd(q0),
                "qd0_radps": rnd(qd0),
                "amplitude_scale": rnd(scale),
                "sines": sines,
                "summary": {
                    "max_abs_dq_rad": rnd(max_dq),
                    "min_limit_margin_rad": rnd(min_margin),
                    "max_abs_qd_radps": rnd(max_qd),
                    "max_abs_tau_nm": rnd(max_tau),
                },
                "trajectory": {
                    "t_s": rnd(ts),
                    "q_rad": rnd(qs),
                    "qd_radps": rnd(qds),
                },
            }
        )
        static_out.append(
            {
                "name": case["name"],
                "q_rad": rnd(q0),
                "qd_radps": rnd(qd0),
                "gravity_torque_nm": rnd(g0),
                "bias_torque_at_qd_nm": rnd(c0),
                "mass_matrix_kgm2": rnd(M0),
            }
        )
    print(
        f"  numpy model from the URDF vs MuJoCo at every q0: gravity {worst_model_gap[0]:.1e} N*m, "
        f"mass matrix {worst_model_gap[1]:.1e} kg*m^2"
    )

    out = {
        "generator": SCRIPT_REL,
        "description": (
            "MuJoCo reference trajectories of runtime/assets/pr2_right_arm.urdf loaded with MuJoCo's URDF "
            "importer. Per 1 ms step k (t = k*timestep_s), tau = g(q_k) + sum over the joint's sines of "
            "amplitude_nm*sin(2*pi*frequency_hz*t + phase_rad), applied as qfrc_applied (never clamped), then "
            "one mj_step. g(q) = qfrc_bias at zero velocity: the generalized force that holds the arm still "
            "(M*qdd + c(q,qd) + D*qd = tau, c including gravity). Samples every 10 steps. Arrays in joint_names "
            "order. Sine amplitudes already include amplitude_scale."
        ),
        "mujoco_version": mujoco.__version__,
        "numpy_version": np.__version__,
        "seed": args.seed,
        "timestep_s": TIMESTEP_S,
        "duration_s": DURATION_S,
        "record_every_steps": RECORD_EVERY,
        "integrator": "mjINT_EULER",
        "integrator_update": (
            "(M(q_k) + h*D)(v_{k+1} - v_k)/h = tau_k - c(q_k, v_k) - D*v_k; q_{k+1} = q_k + h*v_{k+1} "
            "(semi-implicit Euler, damping implicit; M includes armature)"
        ),
        "gravity_mps2": list(GRAVITY),
        "contacts": "disabled (mjDSBL_CONTACT)",
        "armature_kgm2": [ARMATURE_KGM2] * NDOF,
        "damping_nms_per_rad": rnd([m.dof_damping[a] for a in dadr]),
        "frictionloss_nm": [0.0] * NDOF,
        "joint_names": JOINT_NAMES,
        "joint_limited": limited,
        "joint_range_rad": rnd(ranges),
        "effort_limit_nm": rnd([urdf.joints[n]["effort"] for n in JOINT_NAMES]),
        "velocity_limit_radps": rnd([urdf.joints[n]["velocity"] for n in JOINT_NAMES]),
        "limit_margin_required_rad": LIMIT_MARGIN_RAD,
        "nbody": int(m.nbody),
        "nv": int(m.nv),
        "bodies": [m.body(i).name for i in range(m.nbody)],
        "body_mass_kg": rnd(m.body_mass),
        "import_notes": notes,
        "amplitude_base_nm": AMPLITUDE_BASE_NM,
        "amplitude_draw": (
            f"per joint {N_SINES} sines: amplitude = amplitude_base_nm * U{AMPLITUDE_DRAW}, frequency "
            f"U{FREQ_RANGE_HZ} Hz, phase U(0, 2pi), then * amplitude_scale (shrunk by {SCALE_SHRINK} until the "
            f"trajectory keeps limit_margin_required_rad)"
        ),
        "cases": cases_out,
        "static_checks": {
            "description": (
                "At each case's q0: gravity_torque_nm = qfrc_bias at zero velocity; bias_torque_at_qd_nm = "
                "qfrc_bias at (q0, qd0) (Coriolis/centrifugal + gravity); mass_matrix_kgm2 = mj_fullM (7x7)."
            ),
            "mass_matrix_includes_armature": True,
            "cases": static_out,
        },
    }
    text = dump(out) + "\n"
    json.loads(text)  # round-trip sanity
    os.makedirs(os.path.dirname(args.out), exist_ok=True)
    with open(args.out, "w") as f:
        f.write(text)
    print(f"\nwrote {os.path.relpath(args.out, REPO)} ({len(text) / 1024:.0f} KiB)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
