#!/usr/bin/env python3
"""Reference test vectors for the URDF loader and the rigid-body dynamics, computed with Pinocchio.

How to run (from the repository root; versions pinned to the ones the committed JSON files came from):

    python3 -m venv v && v/bin/pip install pin==4.1.0 example-robot-data==6.0.0 numpy==2.4.6 \
        && v/bin/python tests/vectors/gen_pinocchio.py

example-robot-data is not read by this script (the URDFs are the vendored copies under config/robots/,
see config/robots/README.md); it is listed only so the environment matches the one the copies came from.

For each robot in ROBOTS it writes tests/vectors/<name>_pinocchio.json.

The chain rule is the one of our Rust loader:
  * the model's bodies are exactly the links on the kinematic path from base_link down to tip_link;
  * fixed joints on that path are merged into their parent body (the child's inertial is moved into
    the parent's frame and added);
  * joints beyond the tip and side branches are ignored (the user carries them as payload);
  * every movable joint on the path must be revolute or continuous.
The script builds a trimmed URDF (the path's links without visual/collision, and the path's joints,
each copied verbatim) and loads it with pin.buildModelFromXML (fixed base; Pinocchio itself merges
the fixed joints). It also does the merge on its own (numpy) and checks it against Pinocchio's body
inertias, and checks the tip pose against its own forward kinematics.

Conventions in the JSON:
  * q, v, a, tau in chain order (joint_names). For continuous joints q is the angle (Pinocchio's
    (cos q, sin q) parametrisation is internal to this script).
  * tau = rnea(q, v, a) with gravity (0, 0, -9.81) in the base_link frame; no friction, no damping,
    no armature/rotor inertia. The URDF <dynamics damping/friction> values are recorded per joint
    ("damping", "friction"; 0 where absent) but NOT used in tau.
  * tip_translation / tip_rotation: pose of the tip_link frame in the base_link frame, rotation
    row-major.
  * mass_matrix: pin.crba, symmetrised.
  * inertials: per body (one per movable joint, in the frame of that joint = its child link frame,
    fixed children on the path merged): mass, com [x, y, z], inertia about the com
    [ixx, ixy, ixz, iyy, iyz, izz].
  * gravity_torque_at_zero: rnea(q=0, v=0, a=0); q=0 may lie outside the joint limits.
Sampling: numpy.random.default_rng(12), one generator per robot; per sample q ~ U(limits)
(continuous: U(-pi, pi)), then v ~ U(-2, 2), then a ~ U(-5, 5), each a vector of n draws.
"""

import copy
import json
import math
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pinocchio as pin

ROOT = Path(__file__).resolve().parents[2]
OUT = ROOT / "tests" / "vectors"

# name, URDF path relative to the repo root, base_link, tip_link
ROBOTS = [
    ("ur5", "config/robots/ur5/ur5_robot.urdf", "base_link", "tool0"),
    ("ur10", "config/robots/ur10/ur10_robot.urdf", "base_link", "tool0"),
    ("panda", "config/robots/panda/panda.urdf", "panda_link0", "panda_link8"),
    ("kinova", "config/robots/kinova/kinova.urdf", "j2s6s200_link_base", "j2s6s200_link_6"),
    ("xarm7", "config/robots/xarm7/xarm7.urdf", "link_base", "link_eef"),
    ("z1", "config/robots/z1/z1.urdf", "link00", "link06"),
]

N_SAMPLES = 20
SEED = 12
GRAVITY = [0.0, 0.0, -9.81]


# ---------------------------------------------------------------- URDF helpers (independent of pin)

def fvec(text, default):
    if text is None:
        return np.array(default, dtype=float)
    return np.array([float(x) for x in text.split()], dtype=float)


def rpy_to_R(rpy):
    r, p, y = rpy
    cr, sr, cp, sp, cy, sy = math.cos(r), math.sin(r), math.cos(p), math.sin(p), math.cos(y), math.sin(y)
    rx = np.array([[1, 0, 0], [0, cr, -sr], [0, sr, cr]])
    ry = np.array([[cp, 0, sp], [0, 1, 0], [-sp, 0, cp]])
    rz = np.array([[cy, -sy, 0], [sy, cy, 0], [0, 0, 1]])
    return rz @ ry @ rx


def origin_of(elem):
    """(R, p) of the <origin> child of elem (identity if absent)."""
    o = elem.find("origin") if elem is not None else None
    if o is None:
        return np.eye(3), np.zeros(3)
    return rpy_to_R(fvec(o.get("rpy"), [0, 0, 0])), fvec(o.get("xyz"), [0, 0, 0])


def axis_rot(axis, q):
    """Rotation by q about the unit axis (Rodrigues)."""
    k = axis / np.linalg.norm(axis)
    kx = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + math.sin(q) * kx + (1 - math.cos(q)) * kx @ kx


def link_inertial(link):
    """mass, com (link frame), inertia about com (link frame axes) of a <link>; zeros if no <inertial>."""
    ine = link.find("inertial")
    if ine is None:
        return 0.0, np.zeros(3), np.zeros((3, 3))
    R, p = origin_of(ine)
    m_el = ine.find("mass")
    m = float(m_el.get("value")) if m_el is not None else 0.0
    i_el = ine.find("inertia")
    g = (lambda k: float(i_el.get(k, "0"))) if i_el is not None else (lambda k: 0.0)
    I = np.array([[g("ixx"), g("ixy"), g("ixz")], [g("ixy"), g("iyy"), g("iyz")], [g("ixz"), g("iyz"), g("izz")]])
    return m, p, R @ I @ R.T


def add_inertials(a, b):
    """Sum of two (mass, com, Icom) in the same frame."""
    ma, ca, Ia = a
    mb, cb, Ib = b
    m = ma + mb
    if m == 0.0:
        return 0.0, np.zeros(3), Ia + Ib
    c = (ma * ca + mb * cb) / m

    def shift(mass, com, I):  # inertia about c of a body whose com is `com`
        d = com - c
        return I + mass * (np.dot(d, d) * np.eye(3) - np.outer(d, d))

    return m, c, shift(ma, ca, Ia) + shift(mb, cb, Ib)


def chain(root, base, tip):
    """Joints (elements) on the path base -> tip, in order. Only direct children of <robot> count
    (<joint> elements inside <transmission>, <ros2_control>, <gazebo> are not joints)."""
    links = {l.get("name"): l for l in root.findall("link")}
    by_child = {}
    for j in root.findall("joint"):
        c = j.find("child").get("link")
        if c in by_child:
            raise ValueError(f"link {c} has two parent joints")
        by_child[c] = j
    if base not in links or tip not in links:
        raise ValueError(f"base {base} or tip {tip} not a link")
    path = []
    cur = tip
    while cur != base:
        if cur not in by_child:
            raise ValueError(f"{tip} is not below {base}")
        j = by_child[cur]
        path.append(j)
        cur = j.find("parent").get("link")
    path.reverse()
    for j in path:
        t = j.get("type")
        if t not in ("revolute", "continuous", "fixed"):
            raise ValueError(f"joint {j.get('name')} on the path has type {t}")
    return links, path


def trimmed_urdf(root, links, path, base):
    out = ET.Element("robot", {"name": root.get("name", "robot")})
    names = [base] + [j.find("child").get("link") for j in path]
    for n in names:
        l = copy.deepcopy(links[n])
        for tag in ("visual", "collision"):
            for e in l.findall(tag):
                l.remove(e)
        out.append(l)
    for j in path:
        out.append(copy.deepcopy(j))
    return ET.tostring(out, encoding="unicode")


def own_model(links, path, base):
    """Own merge and FK data: list of movable joints with (R0, p0, axis, merged inertial) and
    the tip offset (R, p) from the last movable joint's frame."""
    bodies = []  # each: dict(joint, R, p, axis, inertial) ; R,p = placement in parent body frame
    # placement accumulated through fixed joints since the last body (or base)
    accR, accp = np.eye(3), np.zeros(3)
    for j in path:
        R, p = origin_of(j)
        # joint frame in current body frame
        jR, jp = accR @ R, accR @ p + accp
        child = links[j.find("child").get("link")]
        m, c, I = link_inertial(child)
        if j.get("type") == "fixed":
            # move the child's inertial into the current body frame and add it
            if bodies:
                b = bodies[-1]
                b["inertial"] = add_inertials(b["inertial"], (m, jR @ c + jp, jR @ I @ jR.T))
                b["links"].append(child.get("name"))
            accR, accp = jR, jp
        else:
            ax = fvec(j.find("axis").get("xyz") if j.find("axis") is not None else None, [1, 0, 0])
            bodies.append(dict(joint=j, R=jR, p=jp, axis=ax, inertial=(m, c, I), links=[child.get("name")]))
            accR, accp = np.eye(3), np.zeros(3)
    return bodies, (accR, accp)


def own_fk(bodies, tip_off, q):
    R, p = np.eye(3), np.zeros(3)
    for b, qi in zip(bodies, q):
        p = p + R @ b["p"]
        R = R @ b["R"] @ axis_rot(b["axis"], qi)
    tR, tp = tip_off
    return R @ tR, R @ tp + p


# ---------------------------------------------------------------- generation

def fl(x):
    return [float(v) for v in np.asarray(x).ravel()]


def mat(x):
    return [[float(v) for v in row] for row in np.asarray(x)]


def gen(name, urdf_rel, base, tip):
    urdf_path = ROOT / urdf_rel
    root = ET.parse(urdf_path).getroot()
    links, path = chain(root, base, tip)
    movable = [j for j in path if j.get("type") != "fixed"]
    n = len(movable)

    xml = trimmed_urdf(root, links, path, base)
    model = pin.buildModelFromXML(xml)
    data = model.createData()
    assert model.njoints == n + 1 and model.nv == n, (model.njoints, model.nv, n)
    assert [model.names[i] for i in range(1, model.njoints)] == [j.get("name") for j in movable]
    assert np.allclose(np.array(model.gravity.linear), GRAVITY)
    model.armature[:] = 0.0
    if hasattr(model, "rotorInertia"):
        model.rotorInertia[:] = 0.0
    assert np.all(np.asarray(model.armature) == 0.0)

    # per joint facts from the URDF
    info = []
    for j in movable:
        lim = j.find("limit")
        dyn = j.find("dynamics")
        g = lambda e, k: (float(e.get(k)) if e is not None and e.get(k) is not None else None)
        ax = j.find("axis")
        info.append(dict(
            name=j.get("name"), type=j.get("type"),
            axis=fl(fvec(ax.get("xyz") if ax is not None else None, [1, 0, 0])),
            lower=g(lim, "lower"), upper=g(lim, "upper"), velocity=g(lim, "velocity"), effort=g(lim, "effort"),
            damping=g(dyn, "damping") or 0.0, friction=g(dyn, "friction") or 0.0,
        ))

    continuous = [ji["type"] == "continuous" for ji in info]
    lo = np.array([-math.pi if c else ji["lower"] for c, ji in zip(continuous, info)])
    hi = np.array([math.pi if c else ji["upper"] for c, ji in zip(continuous, info)])

    def to_pin(q):
        out = []
        for i in range(1, model.njoints):
            qi = q[i - 1]
            if model.joints[i].nq == 2:
                out += [math.cos(qi), math.sin(qi)]
            else:
                out.append(qi)
        return np.array(out)

    tip_id = model.getFrameId(tip, pin.FrameType.BODY)
    assert model.frames[tip_id].name == tip

    bodies, tip_off = own_model(links, path, base)

    # inertials: Pinocchio's bodies, cross-checked against the own merge
    inertials = []
    for i in range(1, model.njoints):
        Y = model.inertias[i]
        m, c, I = bodies[i - 1]["inertial"]
        assert abs(Y.mass - m) <= 1e-12 * max(1.0, m), (name, i, Y.mass, m)
        assert np.allclose(Y.lever, c, atol=1e-12, rtol=0), (name, i, Y.lever, c)
        assert np.allclose(Y.inertia, I, atol=1e-12, rtol=0), (name, i, Y.inertia, I)
        Ic = np.asarray(Y.inertia)
        inertials.append(dict(
            joint=model.names[i], links=bodies[i - 1]["links"], mass=float(Y.mass), com=fl(Y.lever),
            inertia=[float(Ic[0, 0]), float(Ic[0, 1]), float(Ic[0, 2]), float(Ic[1, 1]), float(Ic[1, 2]), float(Ic[2, 2])],
        ))

    rng = np.random.default_rng(SEED)
    samples = []
    for _ in range(N_SAMPLES):
        q = rng.uniform(lo, hi)
        v = rng.uniform(-2.0, 2.0, n)
        a = rng.uniform(-5.0, 5.0, n)
        qp = to_pin(q)
        tau = pin.rnea(model, data, qp, v, a).copy()
        M = pin.crba(model, data, qp).copy()
        M = np.triu(M) + np.triu(M, 1).T
        pin.forwardKinematics(model, data, qp)
        pin.updateFramePlacements(model, data)
        X = data.oMf[tip_id]
        Rt, pt = np.array(X.rotation), np.array(X.translation)

        # sanity: tau = M a + rnea(q, v, 0)
        h = pin.rnea(model, data, qp, v, np.zeros(n)).copy()
        err = np.linalg.norm(tau - (M @ a + h))
        assert err <= 1e-9 * max(1.0, np.linalg.norm(tau)), (name, err)
        # sanity: own FK
        oR, op = own_fk(bodies, tip_off, q)
        assert np.allclose(oR, Rt, atol=1e-12) and np.allclose(op, pt, atol=1e-12), (name, oR, Rt, op, pt)

        samples.append(dict(q=fl(q), v=fl(v), a=fl(a), tau=fl(tau),
                            tip_translation=fl(pt), tip_rotation=mat(Rt), mass_matrix=mat(M)))

    g0 = pin.rnea(model, data, to_pin(np.zeros(n)), np.zeros(n), np.zeros(n)).copy()

    doc = dict(
        robot=name, urdf=urdf_rel, base_link=base, tip_link=tip,
        joint_names=[ji["name"] for ji in info],
        pin_version=pin.__version__, gravity=GRAVITY,
        seed=SEED,
        sampling=dict(q_lower=fl(lo), q_upper=fl(hi), v=[-2.0, 2.0], a=[-5.0, 5.0]),
        joints=[{k: ji[k] for k in ("name", "type", "axis", "lower", "upper", "velocity", "effort")} for ji in info],
        damping=[ji["damping"] for ji in info],
        friction=[ji["friction"] for ji in info],
        inertials=inertials,
        samples=samples,
        gravity_torque_at_zero=fl(g0),
    )
    out = OUT / f"{name}_pinocchio.json"
    out.write_text(json.dumps(doc, indent=1) + "\n")
    print(f"{name}: {n} joints, {base} -> {tip}, wrote {out.relative_to(ROOT)}")


def main():
    only = set(sys.argv[1:])
    for r in ROBOTS:
        if not only or r[0] in only:
            gen(*r)


if __name__ == "__main__":
    main()
