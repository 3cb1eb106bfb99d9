#!/usr/bin/env python3
"""Reference-fixture generator for the PIPER Rust dynamics oracle.

Purpose
    Loads every test model in oracle/tests/models/ (plus assets/fetch/arm.xml and
    assets/fetch/push.xml when they exist) with MuJoCo and writes, per model,
    oracle/tests/fixtures/<model stem>.json holding the compiled model quantities and,
    for 7 joint states (qpos0 at rest + 6 random states), MuJoCo's forward kinematics,
    site Jacobians, mass matrix (mj_fullM, incl. armature), qfrc_bias (RNEA with
    qacc = 0), gravity torque, passive forces (springs + dampers), energy and
    mj_applyFT.  The Rust oracle tests compare against these files.

    For the URDF model it writes two fixtures:
      urdf_arm.json          MuJoCo 3.11 exactly as it loads the URDF (note: 3.11 drops
                             the <inertial><origin rpy> rotation, MuJoCo issue #3559);
      urdf_arm_rpyfix.json   same URDF with the inertial rpy applied correctly
                             (I_link = R(rpy) I_urdf R(rpy)^T), i.e. URDF semantics /
                             MuJoCo after PR #3560.

Usage (from the repository root)
    python3 oracle/tools/gen_fixtures.py            # regenerate every fixture
    python3 oracle/tools/gen_fixtures.py --check    # also run the sanity checks verbosely

    Deterministic: numpy.random.default_rng(SEED) is re-created for every model, so
    each fixture is reproducible on its own; output is byte-identical across runs.

Requirements
    pip install mujoco==3.11.0 numpy
"""

import argparse
import json
import os
import sys
import xml.etree.ElementTree as ET

import mujoco
import numpy as np

SEED = 0
N_RANDOM_STATES = 6
GENERATOR = "oracle/tools/gen_fixtures.py"
EXPECTED_MUJOCO = "3.11.0"

REPO_ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))
MODELS_DIR = "oracle/tests/models"
FIXTURES_DIR = "oracle/tests/fixtures"

JNT_TYPE_NAMES = {
    int(mujoco.mjtJoint.mjJNT_FREE): "free",
    int(mujoco.mjtJoint.mjJNT_BALL): "ball",
    int(mujoco.mjtJoint.mjJNT_SLIDE): "slide",
    int(mujoco.mjtJoint.mjJNT_HINGE): "hinge",
}

# ---------------------------------------------------------------------------------------
# per-model notes (stored verbatim in the fixture's "notes")
# ---------------------------------------------------------------------------------------
COMMON_NOTE = (
    "States: state 0 = qpos0, qvel 0; states 1..6 random (numpy default_rng(seed), re-seeded "
    "per model): hinge U(range) if limited else U(-pi,pi); slide U(range) if limited else "
    "U(-0.3,0.3); ball = random unit quaternion (normalised N(0,1)^4, w>=0); free = pos "
    "U(-0.5,0.5)^3 + random unit quaternion; qvel U(-2,2) on every dof. Each state: mj_forward "
    "with mjENBL_ENERGY enabled, then mj_energyPos + mj_energyVel; M = mj_fullM (armature on the "
    "diagonal); qfrc_bias = mj_rne(flg_acc=0) result (Coriolis/centrifugal + gravity); "
    "'gravity' = qfrc_bias recomputed with qvel = 0 at the same qpos; qfrc_passive = "
    "qfrc_spring + qfrc_damper (no fluid/gravcomp/tendons here); site_xmat row-major 3x3; "
    "site_jacp/jacr = mj_jacSite (3 x nv each, world frame, jacp at the site origin); energy = "
    "[potential (gravity: -sum m_i g.xipos_i, plus joint springs 0.5 k |dq|^2), kinetic "
    "(0.5 qvel' M qvel, armature included)]; applied = mj_applyFT(force, torque, point "
    "(world), body) into a zero vector: J_p(point)' force + J_r(body)' torque. body_quat, "
    "site_quat etc. are MuJoCo's compiled (normalised) values. body_iquat / body_inertia "
    "are principal axes from an eigen-decomposition (axis order / sign convention is "
    "MuJoCo's; compare the reconstructed tensor R diag(I) R^T, not the quaternion)."
)

MODEL_NOTES = {
    "branched": (
        "Branched tree, angle=radian, non-default gravity (0.3,-0.2,-9.7). torso (slide+hinge) "
        "with 3 branches; several bodies with 2 joints; non-unit body quat '2 0 0 1' (normalised "
        "by MuJoCo); body quat/axisangle/euler/xyaxes forms; fullinertia (off-diagonal) inertials "
        "-> body_iquat from eigen-decomposition; armature, damping (from <default> and per "
        "joint), stiffness+springref, ref (qpos0 = ref). Worldbody geom/site (site_body 0). "
        "Contains contact/exclude, an inactive weld equality, motor + position actuators "
        "(position kp does not add damping: jnt_actuatorid = -1) and 2 sensors; none of them "
        "affect the recorded quantities."
    ),
    "ball_free": (
        "Free body 'base' (joint type=free with stiffness 5 + damping 0.4 + armature; its "
        "pos='0.05 0.02 0' attribute is ignored by MuJoCo: jnt_pos of a free joint is forced to "
        "0). qpos0/qpos_spring of a free joint = the body's compiled pos+quat. Body 'mix_hsb' has "
        "hinge, slide, ball (in that order, each with its own pos). 'mix_bs' has ball then slide "
        "(MuJoCo 3.11 rejects ball followed by hinge/ball in one body: 'ball followed by "
        "rotation'). 'ball_only' is a lone ball with stiffness. Ball/free qpos_spring "
        "orientation = qpos0 (identity for ball); ball/free spring torque = -k * subQuat(q, "
        "q_spring) (3-vector axis*angle), free translational spring = -k (p - p_spring). "
        "'puck' uses the <freejoint/> element, which does NOT take joint defaults (its damping "
        "is 0 although <default><joint damping=0.1/>)."
    ),
    "orient": (
        "angle=degree, eulerseq=zyx (intrinsic). Degree conversion applies to hinge "
        "range/ref/springref, ball range, axisangle angle and euler angles; NOT to slide "
        "range/ref. Includes orient_include.xml, which includes orient_include_nested.xml "
        "(inside a body). Bodies root/upper/fore have no <inertial>: mass/com/inertia come from "
        "their geoms (inertiafromgeom=auto): sphere, box, capsule (fromto), cylinder (fromto "
        "with mass=), ellipsoid (density=2000), cylinder (zaxis); default density 1000; class "
        "'wrist' density 300. Nested frames (pos + axisangle/xyaxes/euler) contain sites and a "
        "body; body 'aux' has a joint declared inside a <frame> (joint pos/axis are transformed "
        "by the frame). Joint defaults: top-level, class arm (childclass on 'upper'), class "
        "wrist (childclass on 'hand'), class slider; overrides per element."
    ),
    "degree_default": (
        "No compiler angle attribute -> MuJoCo default angle=degree, eulerseq=xyz. Hinge "
        "range/ref/springref, axisangle, euler and ball range converted from degrees; slide "
        "range/ref untouched. Bodies without <inertial> (inertia from geoms, density 1000)."
    ),
    "euler_extrinsic": (
        "eulerseq=XYZ (uppercase = extrinsic: q = qZ * qY * qX, each new rotation "
        "pre-multiplied), angle=radian, on a frame, bodies, inertial, geoms and a site."
    ),
    "geom_inertia": (
        "inertiafromgeom=true: every body's explicit <inertial> is ignored and replaced by the "
        "geom-derived mass/com/inertia. inertiagrouprange='0 2' so the group-3 box of g1 is "
        "excluded; the mass='0' sphere contributes nothing. Multi-geom bodies: com = mass-"
        "weighted geom centres, tensor = sum R_g diag(I_g) R_g' + m_g (|d|^2 E - d d'), then "
        "eigen-decomposed."
    ),
    "urdf_arm": (
        "URDF loaded directly by MuJoCo 3.11 with <mujoco><compiler discardvisual=true "
        "fusestatic=false/></mujoco>. Root link base_link has no parent joint -> a body welded "
        "to the world (the plain URDF loader never adds a free joint). Every URDF link becomes a "
        "body in URDF order (world, base_link, shoulder_link, upper_link, slider_link, "
        "mount_link, wrist_link, tool_link, camera_frame); fixed joints create NO MuJoCo joint "
        "(child body welded to parent with the joint origin as body pos/quat). revolute -> hinge "
        "(limited by <limit>), continuous -> unlimited hinge, prismatic -> slide, axis "
        "normalised ('1 1 0' -> (0.7071,0.7071,0)). origin rpy = extrinsic XYZ (R = Rz Ry Rx). "
        "<dynamics damping> -> dof_damping, friction -> dof_frictionloss, <limit effort> -> "
        "actfrcrange; armature 0; angle is always radian for URDF. No sites in a URDF "
        "(nsite = 0). tool_link has no <inertial>: mass/inertia from its collision box (density "
        "1000, mass 0.032; body iquat = geom quat). camera_frame is massless with no geom: "
        "MuJoCo copies the body's own pos/quat (relative to its parent!) into body_ipos/"
        "body_iquat, so its xipos is xpos + R*pos (mass 0, no dynamic effect). MuJoCo 3.11 BUG "
        "(issue #3559, fixed by PR #3560 after 3.12): the <inertial><origin rpy> rotation is "
        "DROPPED when compiling (body_iquat = principal axes of the raw URDF tensor), affecting "
        "upper_link (rpy 0.1 -0.2 0.3) and wrist_link (rpy 0.5 0 0); this fixture reproduces "
        "that 3.11 behaviour, see urdf_arm_rpyfix.json for correct URDF semantics. With the "
        "URDF default fusestatic=true (e.g. without the <mujoco> element) MuJoCo instead fuses "
        "every joint-less body into its parent: bodies become world, shoulder_link, upper_link, "
        "slider_link (mass 0.8+0.3 = 1.1, mount fused) and wrist_link (0.5+0.032, tool fused); "
        "base_link and camera_frame are fused into the world."
    ),
    "urdf_arm_rpyfix": (
        "SAME URDF as urdf_arm.json, but compiled with the <inertial><origin rpy> rotation "
        "applied the URDF way (fullinertia replaced by R(rpy) I_urdf R(rpy)^T before MuJoCo's "
        "eigen-decomposition, via MjSpec; equivalent to MuJoCo after PR #3560). Only "
        "upper_link and wrist_link differ from urdf_arm.json. Use this fixture if the Rust URDF "
        "parser implements URDF semantics; use urdf_arm.json to emulate MuJoCo 3.11 exactly."
    ),
    "arm": (
        "Fetch arm model from assets/fetch/arm.xml (written by another helper), processed "
        "unchanged."
    ),
    "push": (
        "Fetch push model from assets/fetch/push.xml (written by another helper), processed "
        "unchanged; the object's free joint gets random states like any free joint."
    ),
}

# (model path relative to repo root, fixture stem, optional spec-transform)
LOCAL_MODELS = [
    ("branched.xml", "branched"),
    ("ball_free.xml", "ball_free"),
    ("orient.xml", "orient"),
    ("degree_default.xml", "degree_default"),
    ("euler_extrinsic.xml", "euler_extrinsic"),
    ("geom_inertia.xml", "geom_inertia"),
    ("urdf_arm.urdf", "urdf_arm"),
]
FETCH_MODELS = [
    ("assets/fetch/arm.xml", "arm"),
    ("assets/fetch/push.xml", "push"),
]


# ---------------------------------------------------------------------------------------
# helpers
# ---------------------------------------------------------------------------------------
def tolist(a):
    """numpy -> nested lists of Python floats (full precision via repr in json)."""
    return np.asarray(a, dtype=np.float64).tolist()


def names(m, objtype, n):
    return [mujoco.mj_id2name(m, objtype, i) for i in range(n)]


def rpy_quat(rpy):
    q = np.zeros(4)
    mujoco.mju_euler2Quat(q, np.asarray(rpy, dtype=np.float64), "XYZ")
    return q


def quat_mat(q):
    r = np.zeros(9)
    mujoco.mju_quat2Mat(r, np.asarray(q, dtype=np.float64))
    return r.reshape(3, 3)


def urdf_rpyfix_model(path):
    """Compile a URDF with <inertial><origin rpy> applied correctly (work-around for #3559)."""
    root = ET.parse(path).getroot()
    rpy_of = {}
    for link in root.findall("link"):
        inert = link.find("inertial")
        if inert is None:
            continue
        origin = inert.find("origin")
        if origin is not None and origin.get("rpy"):
            rpy = [float(x) for x in origin.get("rpy").split()]
            if any(abs(x) > 0 for x in rpy):
                rpy_of[link.get("name")] = rpy
    spec = mujoco.MjSpec.from_file(path)
    for body in spec.bodies:
        if body.name not in rpy_of:
            continue
        fi = np.array(body.fullinertia, dtype=np.float64)
        full = np.array([[fi[0], fi[3], fi[4]],
                         [fi[3], fi[1], fi[5]],
                         [fi[4], fi[5], fi[2]]])
        R = quat_mat(rpy_quat(rpy_of[body.name]))
        rot = R @ full @ R.T
        body.fullinertia = [rot[0, 0], rot[1, 1], rot[2, 2], rot[0, 1], rot[0, 2], rot[1, 2]]
        body.iquat = [1.0, 0.0, 0.0, 0.0]
    return spec.compile(), sorted(rpy_of)


def random_state(m, rng):
    """Random (qpos, qvel) following the rules in COMMON_NOTE. Fixed draw order."""
    qpos = m.qpos0.copy()
    for j in range(m.njnt):
        adr = m.jnt_qposadr[j]
        t = m.jnt_type[j]
        lim = bool(m.jnt_limited[j])
        lo, hi = m.jnt_range[j]
        if t == mujoco.mjtJoint.mjJNT_HINGE:
            qpos[adr] = rng.uniform(lo, hi) if lim else rng.uniform(-np.pi, np.pi)
        elif t == mujoco.mjtJoint.mjJNT_SLIDE:
            qpos[adr] = rng.uniform(lo, hi) if lim else rng.uniform(-0.3, 0.3)
        elif t == mujoco.mjtJoint.mjJNT_BALL:
            qpos[adr:adr + 4] = unit_quat(rng)
        elif t == mujoco.mjtJoint.mjJNT_FREE:
            qpos[adr:adr + 3] = rng.uniform(-0.5, 0.5, size=3)
            qpos[adr + 3:adr + 7] = unit_quat(rng)
    qvel = rng.uniform(-2.0, 2.0, size=m.nv)
    return qpos, qvel


def unit_quat(rng):
    q = rng.standard_normal(4)
    q /= np.linalg.norm(q)
    if q[0] < 0:
        q = -q
    return q


def evaluate(m, qpos, qvel, rng, checks):
    """Run MuJoCo at (qpos, qvel) and collect every recorded quantity."""
    nv, nbody, nsite = m.nv, m.nbody, m.nsite
    d = mujoco.MjData(m)
    d.qpos[:] = qpos
    d.qvel[:] = qvel
    mujoco.mj_forward(m, d)
    mujoco.mj_energyPos(m, d)
    mujoco.mj_energyVel(m, d)

    M = np.zeros((nv, nv))
    mujoco.mj_fullM(m, d, M)

    jacp = np.zeros((nsite, 3, nv))
    jacr = np.zeros((nsite, 3, nv))
    for s in range(nsite):
        mujoco.mj_jacSite(m, d, jacp[s], jacr[s], s)

    # gravity-only bias: same qpos, qvel = 0
    dg = mujoco.MjData(m)
    dg.qpos[:] = qpos
    dg.qvel[:] = 0
    mujoco.mj_forward(m, dg)
    grav = dg.qfrc_bias.copy()

    # mj_applyFT with a random body / point / force / torque
    body = int(rng.integers(1, nbody)) if nbody > 1 else 0
    point = d.xipos[body] + rng.uniform(-0.2, 0.2, size=3)
    force = rng.uniform(-5.0, 5.0, size=3)
    torque = rng.uniform(-1.0, 1.0, size=3)
    qfrc = np.zeros(nv)
    mujoco.mj_applyFT(m, d, force, torque, point, body, qfrc)

    st = {
        "qpos": tolist(qpos),
        "qvel": tolist(qvel),
        "M": tolist(M),
        "qfrc_bias": tolist(d.qfrc_bias),
        "gravity": tolist(grav),
        "qfrc_passive": tolist(d.qfrc_passive),
        "qfrc_spring": tolist(d.qfrc_spring),
        "qfrc_damper": tolist(d.qfrc_damper),
        "xpos": tolist(d.xpos),
        "xquat": tolist(d.xquat),
        "xipos": tolist(d.xipos),
        "site_xpos": tolist(d.site_xpos),
        "site_xmat": tolist(d.site_xmat),
        "site_jacp": tolist(jacp),
        "site_jacr": tolist(jacr),
        "energy": tolist(d.energy),
        "applied": {"body": body, "point": tolist(point), "force": tolist(force),
                    "torque": tolist(torque), "qfrc": tolist(qfrc)},
    }
    sanity(m, d, M, grav, jacp, jacr, qfrc, body, point, force, torque, checks)
    return st


def sanity(m, d, M, grav, jacp, jacr, qfrc, body, point, force, torque, checks):
    """Cross-checks of the recorded numbers; failures raise."""
    nv = m.nv
    scale = max(1.0, np.abs(M).max())
    asym = np.abs(M - M.T).max() / scale
    assert asym < 1e-12, f"M not symmetric ({asym})"
    eig = np.linalg.eigvalsh(0.5 * (M + M.T))
    assert eig.min() > 0, f"M not positive definite (min eig {eig.min()})"
    checks["min_eig"] = min(checks.get("min_eig", np.inf), eig.min())

    # qfrc_bias == mj_rne(flg_acc=0)
    rne = np.zeros(nv)
    mujoco.mj_rne(m, d, 0, rne)
    assert np.allclose(rne, d.qfrc_bias, rtol=1e-12, atol=1e-12), "qfrc_bias != mj_rne(0)"

    # velocity terms present iff qvel != 0
    dv = np.abs(d.qfrc_bias - grav).max()
    if np.abs(d.qvel).max() > 0:
        assert dv > 1e-9, "qfrc_bias == gravity although qvel != 0"
        checks["vel_terms_seen"] = checks.get("vel_terms_seen", 0) + 1
    else:
        assert dv < 1e-12, "qfrc_bias != gravity at qvel = 0"

    # passive = spring + damper (no fluid / gravcomp / tendons in these models)
    ps = d.qfrc_spring + d.qfrc_damper
    assert np.allclose(d.qfrc_passive, ps, rtol=1e-12, atol=1e-9 * max(1, np.abs(ps).max())), \
        "qfrc_passive != spring + damper"
    # damper = -damping * qvel
    assert np.allclose(d.qfrc_damper, -m.dof_damping * d.qvel, rtol=1e-12, atol=1e-12 *
                       max(1, np.abs(d.qfrc_damper).max())), "qfrc_damper != -b qvel"

    # kinetic energy = 0.5 v' M v
    ke = 0.5 * d.qvel @ M @ d.qvel
    assert abs(ke - d.energy[1]) <= 1e-10 * max(1.0, abs(ke)), "kinetic energy mismatch"

    # site jacobians vs. mj_objectVelocity (world frame, [rot; lin])
    for s in range(m.nsite):
        vel = np.zeros(6)
        mujoco.mj_objectVelocity(m, d, mujoco.mjtObj.mjOBJ_SITE, s, vel, 0)
        assert np.allclose(jacr[s] @ d.qvel, vel[:3], atol=1e-9), "jacr . qvel != site angvel"
        assert np.allclose(jacp[s] @ d.qvel, vel[3:], atol=1e-9), "jacp . qvel != site linvel"

    # mj_applyFT == J_p(point)' f + J_r(body)' t
    jp = np.zeros((3, nv))
    jr = np.zeros((3, nv))
    mujoco.mj_jac(m, d, jp, jr, point, body)
    assert np.allclose(qfrc, jp.T @ force + jr.T @ torque, atol=1e-10), "applyFT mismatch"

    # potential energy: gravity + springs (hinge/slide/ball/free, linear stiffness only)
    pe = -sum(m.body_mass[i] * m.opt.gravity @ d.xipos[i] for i in range(1, m.nbody))
    for j in range(m.njnt):
        k = m.jnt_stiffness[j]
        if k == 0:
            continue
        a = m.jnt_qposadr[j]
        t = m.jnt_type[j]
        if t in (mujoco.mjtJoint.mjJNT_HINGE, mujoco.mjtJoint.mjJNT_SLIDE):
            pe += 0.5 * k * (d.qpos[a] - m.qpos_spring[a]) ** 2
        else:
            if t == mujoco.mjtJoint.mjJNT_FREE:
                pe += 0.5 * k * np.sum((d.qpos[a:a + 3] - m.qpos_spring[a:a + 3]) ** 2)
                a += 3
            dif = np.zeros(3)
            mujoco.mju_subQuat(dif, d.qpos[a:a + 4], m.qpos_spring[a:a + 4])
            pe += 0.5 * k * dif @ dif
    assert abs(pe - d.energy[0]) <= 1e-10 * max(1.0, abs(pe)), "potential energy mismatch"


def compiled_block(m):
    return {
        "body_parent": [int(x) for x in m.body_parentid],
        "body_pos": tolist(m.body_pos),
        "body_quat": tolist(m.body_quat),
        "body_mass": tolist(m.body_mass),
        "body_ipos": tolist(m.body_ipos),
        "body_iquat": tolist(m.body_iquat),
        "body_inertia": tolist(m.body_inertia),
        "jnt_type": [JNT_TYPE_NAMES[int(t)] for t in m.jnt_type],
        "jnt_pos": tolist(m.jnt_pos),
        "jnt_axis": tolist(m.jnt_axis),
        "jnt_range": tolist(m.jnt_range),
        "jnt_limited": [bool(x) for x in m.jnt_limited],
        "qpos0": tolist(m.qpos0),
        "qpos_spring": tolist(m.qpos_spring),
        "jnt_stiffness": tolist(m.jnt_stiffness),
        "dof_damping": tolist(m.dof_damping),
        "dof_armature": tolist(m.dof_armature),
        "dof_frictionloss": tolist(m.dof_frictionloss),
        "site_body": [int(x) for x in m.site_bodyid],
        "site_pos": tolist(m.site_pos),
        "site_quat": tolist(m.site_quat),
        "gravity": tolist(m.opt.gravity),
        "timestep": float(m.opt.timestep),
    }


def unsupported_features(m):
    """Fail loudly if a model uses something the fixtures do not describe."""
    problems = []
    if m.ntendon:
        problems.append("tendons")
    if np.any(m.jnt_stiffnesspoly != 0) or np.any(m.dof_dampingpoly != 0):
        problems.append("polynomial stiffness/damping")
    if np.any(m.jnt_actuatorid != -1):
        problems.append("actuator-inherited damping/armature (jnt_actuatorid != -1)")
    if np.any(m.body_gravcomp != 0):
        problems.append("gravcomp")
    if m.opt.density != 0 or m.opt.viscosity != 0:
        problems.append("fluid forces")
    return problems


def generate(m, model_rel, stem, checks):
    rng = np.random.default_rng(SEED)
    m.opt.enableflags |= int(mujoco.mjtEnableBit.mjENBL_ENERGY)

    states = [evaluate(m, m.qpos0.copy(), np.zeros(m.nv), rng, checks)]
    for _ in range(N_RANDOM_STATES):
        qpos, qvel = random_state(m, rng)
        states.append(evaluate(m, qpos, qvel, rng, checks))

    problems = unsupported_features(m)
    notes = MODEL_NOTES.get(stem, "") + " " + COMMON_NOTE
    if problems:
        notes += " WARNING: model uses features outside the oracle's scope: " + ", ".join(problems)

    return {
        "model": model_rel,
        "generator": GENERATOR,
        "mujoco_version": mujoco.__version__,
        "seed": SEED,
        "nq": int(m.nq), "nv": int(m.nv), "nbody": int(m.nbody),
        "njnt": int(m.njnt), "nsite": int(m.nsite),
        "body_names": names(m, mujoco.mjtObj.mjOBJ_BODY, m.nbody),
        "joint_names": names(m, mujoco.mjtObj.mjOBJ_JOINT, m.njnt),
        "site_names": names(m, mujoco.mjtObj.mjOBJ_SITE, m.nsite),
        "dof_joint": [int(x) for x in m.dof_jntid],
        "compiled": compiled_block(m),
        "states": states,
        "notes": notes,
    }, problems


def write(fixture, stem):
    path = os.path.join(REPO_ROOT, FIXTURES_DIR, stem + ".json")
    with open(path, "w") as f:
        json.dump(fixture, f, indent=1, allow_nan=False)
        f.write("\n")
    return path


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--check", action="store_true", help="print sanity-check summary per model")
    args = ap.parse_args()

    if mujoco.__version__ != EXPECTED_MUJOCO:
        print(f"warning: mujoco {mujoco.__version__} != {EXPECTED_MUJOCO}; fixtures will differ",
              file=sys.stderr)
    os.makedirs(os.path.join(REPO_ROOT, FIXTURES_DIR), exist_ok=True)

    jobs = []  # (stem, model_rel, loader)
    for fname, stem in LOCAL_MODELS:
        rel = f"{MODELS_DIR}/{fname}"
        jobs.append((stem, rel, lambda p: mujoco.MjModel.from_xml_path(p)))
        if fname.endswith(".urdf"):
            jobs.append((stem + "_rpyfix", rel, lambda p: urdf_rpyfix_model(p)[0]))
    for rel, stem in FETCH_MODELS:
        if os.path.exists(os.path.join(REPO_ROOT, rel)):
            jobs.append((stem, rel, lambda p: mujoco.MjModel.from_xml_path(p)))
        else:
            print(f"skip {rel} (not present)")

    for stem, rel, loader in jobs:
        m = loader(os.path.join(REPO_ROOT, rel))
        checks = {}
        fixture, problems = generate(m, rel, stem, checks)
        path = write(fixture, stem)
        msg = (f"{os.path.relpath(path, REPO_ROOT)}: nq={m.nq} nv={m.nv} nbody={m.nbody} "
               f"njnt={m.njnt} nsite={m.nsite}")
        if args.check:
            msg += (f"  [ok: M sym/PD (min eig {checks['min_eig']:.3e}), bias=rne, "
                    f"vel-terms in {checks.get('vel_terms_seen', 0)} states, passive=spring+damper, "
                    f"KE/PE, jac vs objectVelocity, applyFT]")
        if problems:
            msg += "  WARNING: " + ", ".join(problems)
        print(msg)


if __name__ == "__main__":
    main()
