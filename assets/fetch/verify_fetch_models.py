#!/usr/bin/env python3
"""Check PIPER's Fetch MJCF files against the compiled numbers of the Gymnasium-Robotics originals.

Usage (from the repo root):
    python3 assets/fetch/verify_fetch_models.py [SPEC_DIR]

SPEC_DIR defaults to ../shared/spec relative to the repo root and should contain
    fetch_v4_model.json         every body/joint/geom/site/actuator/equality/exclude of the four task
                                models as MuJoCo 3.11.0 compiled Gymnasium-Robotics 1.4.2's XML
    fetch_v4_dynamics.json      M, M_no_armature, qfrc_bias, gravity-only bias, qfrc_passive of the
                                Push model at 4 configurations
    fetch_v4_reset_states.json  per-task initial_qpos / initial_qvel after the construction warm-up
If SPEC_DIR has no fetch_v4_dynamics.json, the copy in oracle/tests/fixtures/ is used; the model and
reset-state checks are skipped (reported as SKIP) when their files are missing.

Needs python3 with numpy and mujoco (the numbers were produced with mujoco==3.11.0).

Checked: nq/nv/counts, per body (by name) parent, pos, quat, mass, ipos, iquat, inertia, mocap;
per joint type, body, pos, axis, limited, range, qpos0, springref, stiffness, damping, armature,
frictionloss, solreflimit/solimplimit, and the joint (hence qpos/dof) order; per geom (in order)
type, size, pos, quat, friction, condim, contype, conaffinity, solref, solimp, margin, where a mesh
geom of the original must be a box spanning the mesh's bounding box; sites; equality; excludes;
actuators; option. For push.xml: M (mj_fullM), M without armature, qfrc_bias, mj_rne(flg_acc=0),
gravity-only bias and qfrc_passive at every configuration of fetch_v4_dynamics.json. For arm.xml:
its inertial/joint numbers against push's, its base pose against the Push reset state, and its
M / gravity bias / passive force against the 9x9 arm+finger block of push's numbers.

Pass criterion for every real number: |ours - ref| <= 1e-12 * max(|ref|, 1)
(1e-12 relative with a 1e-12 absolute floor). Exit status 0 only if everything passes.
"""
import json
import os
import sys

import numpy as np
import mujoco

TOL = 1e-12
HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.dirname(os.path.dirname(HERE))
TASKS = [('reach', 'FetchReach-v4'), ('push', 'FetchPush-v4'), ('slide', 'FetchSlide-v4'),
         ('pick_and_place', 'FetchPickAndPlace-v4')]
ARM_JOINTS = ['robot0:shoulder_pan_joint', 'robot0:shoulder_lift_joint', 'robot0:upperarm_roll_joint',
              'robot0:elbow_flex_joint', 'robot0:forearm_roll_joint', 'robot0:wrist_flex_joint',
              'robot0:wrist_roll_joint', 'robot0:r_gripper_finger_joint', 'robot0:l_gripper_finger_joint']
# Joint-limit solver parameters are not in fetch_v4_model.json; these are the spec's (fetch_v4.md §6):
# fingers use class robot0:fetchGripper's values, every other joint MuJoCo's defaults.
FINGER_SOLREF, FINGER_SOLIMP = [0.01, 1.0], [0.99, 0.999, 0.01, 0.5, 2.0]
DEFAULT_SOLREF, DEFAULT_SOLIMP = [0.02, 1.0], [0.9, 0.95, 0.001, 0.5, 2.0]
GEOM_TYPES = {mujoco.mjtGeom.mjGEOM_PLANE: 'plane', mujoco.mjtGeom.mjGEOM_BOX: 'box',
              mujoco.mjtGeom.mjGEOM_CYLINDER: 'cylinder', mujoco.mjtGeom.mjGEOM_SPHERE: 'sphere',
              mujoco.mjtGeom.mjGEOM_CAPSULE: 'capsule', mujoco.mjtGeom.mjGEOM_MESH: 'mesh',
              mujoco.mjtGeom.mjGEOM_ELLIPSOID: 'ellipsoid'}
JOINT_TYPES = {0: 'free', 1: 'ball', 2: 'slide', 3: 'hinge'}


class Report:
    def __init__(self):
        self.failures = []

    def fail(self, what):
        self.failures.append(what)
        print('  MISMATCH ' + what)

    def exact(self, what, ours, ref):
        if ours != ref:
            self.fail(f'{what}: ours {ours!r} != ref {ref!r}')

    def close(self, what, ours, ref, quiet=True):
        """Compare real arrays; returns (max abs, max rel, max scaled) and records a failure.

        max rel is taken over entries with |ref| >= 1e-12; scaled = |err| / max(|ref|, 1) is the
        pass criterion (<= 1e-12)."""
        a = np.asarray(ours, dtype=float).ravel()
        b = np.asarray(ref, dtype=float).ravel()
        if a.shape != b.shape:
            self.fail(f'{what}: shape {a.shape} != {b.shape}')
            return (np.inf, np.inf, np.inf)
        if a.size == 0:
            return (0.0, 0.0, 0.0)
        err = np.abs(a - b)
        # relative error over the entries above the absolute floor (below it only |err| is meaningful)
        big = np.abs(b) >= TOL
        rel = float(np.max(err[big] / np.abs(b[big]))) if big.any() else 0.0
        scaled = float(np.max(err / np.maximum(np.abs(b), 1.0)))
        if not scaled <= TOL:
            i = int(np.argmax(err / np.maximum(np.abs(b), 1.0)))
            self.fail(f'{what}: max |err| {np.max(err):.3e} (scaled {scaled:.3e}) at [{i}]: '
                      f'ours {float(a[i])!r} ref {float(b[i])!r}')
        return (float(np.max(err)), rel, scaled)


class Acc:
    """Max errors accumulated over many comparisons of one kind."""

    def __init__(self):
        self.abs = self.rel = self.scaled = 0.0

    def add(self, t):
        self.abs = max(self.abs, t[0])
        self.rel = max(self.rel, t[1])
        self.scaled = max(self.scaled, t[2])

    def __str__(self):
        return f'max abs {self.abs:.3e}  max rel {self.rel:.3e}  (scaled {self.scaled:.3e})'


def name(m, objtype, i):
    return mujoco.mj_id2name(m, objtype, i)


def load(task):
    return mujoco.MjModel.from_xml_path(os.path.join(HERE, task + '.xml'))


def qpos0_of(m, j):
    adr = m.jnt_qposadr[j]
    n = 7 if m.jnt_type[j] == 0 else 4 if m.jnt_type[j] == 1 else 1
    return m.qpos0[adr:adr + n]


def check_model(task, ref, rep):
    m = load(task)
    acc = Acc()
    B, J, G, S = mujoco.mjtObj.mjOBJ_BODY, mujoco.mjtObj.mjOBJ_JOINT, mujoco.mjtObj.mjOBJ_GEOM, mujoco.mjtObj.mjOBJ_SITE
    rep.exact(f'{task} nq', m.nq, ref['nq'])
    rep.exact(f'{task} nv', m.nv, ref['nv'])
    for attr, key in [('nbody', 'bodies'), ('njnt', 'joints'), ('ngeom', 'geoms'), ('nsite', 'sites'),
                      ('nu', 'actuators'), ('neq', 'equality'), ('nexclude', 'exclude')]:
        rep.exact(f'{task} {attr}', getattr(m, attr), len(ref[key]))
    acc.add(rep.close(f'{task} timestep', m.opt.timestep, ref['timestep']))
    acc.add(rep.close(f'{task} gravity', m.opt.gravity, ref['gravity']))
    # Options the spec (§6) says are MuJoCo defaults in the originals.
    rep.exact(f'{task} integrator', int(m.opt.integrator), int(mujoco.mjtIntegrator.mjINT_EULER))
    rep.exact(f'{task} cone', int(m.opt.cone), int(mujoco.mjtCone.mjCONE_PYRAMIDAL))
    rep.exact(f'{task} solver', int(m.opt.solver), int(mujoco.mjtSolver.mjSOL_NEWTON))
    rep.exact(f'{task} iterations', int(m.opt.iterations), 100)
    rep.exact(f'{task} ls_iterations', int(m.opt.ls_iterations), 50)
    acc.add(rep.close(f'{task} tolerance', m.opt.tolerance, 1e-8))
    acc.add(rep.close(f'{task} impratio', m.opt.impratio, 1.0))
    rep.exact(f'{task} noslip_iterations', int(m.opt.noslip_iterations), 0)
    rep.exact(f'{task} disableflags', int(m.opt.disableflags), 0)

    rnames = [b['name'] for b in ref['bodies']]
    for i, rb in enumerate(ref['bodies']):
        bid = mujoco.mj_name2id(m, B, rb['name']) if i else 0
        if bid < 0:
            rep.fail(f'{task} body {rb["name"]} missing')
            continue
        w = f'{task} body {rb["name"]}'
        rep.exact(w + ' id', bid, i)
        rep.exact(w + ' parent', name(m, B, m.body_parentid[bid]) if bid else 'world', rnames[rb['parent']])
        rep.exact(w + ' mocap', int(m.body_mocapid[bid]), rb['mocap'])
        for fld, arr in [('pos', m.body_pos), ('quat', m.body_quat), ('mass', m.body_mass),
                         ('ipos', m.body_ipos), ('iquat', m.body_iquat), ('inertia', m.body_inertia)]:
            acc.add(rep.close(f'{w} {fld}', arr[bid], rb[fld]))

    for i, rj in enumerate(ref['joints']):
        jid = mujoco.mj_name2id(m, J, rj['name'])
        w = f'{task} joint {rj["name"]}'
        if jid < 0:
            rep.fail(w + ' missing')
            continue
        rep.exact(w + ' id (qpos/dof order)', jid, i)
        rep.exact(w + ' type', JOINT_TYPES[int(m.jnt_type[jid])], rj['type'])
        rep.exact(w + ' body', name(m, B, m.jnt_bodyid[jid]), rnames[rj['body']])
        rep.exact(w + ' limited', bool(m.jnt_limited[jid]), rj['limited'])
        dof = m.jnt_dofadr[jid]
        for fld, ours in [('pos', m.jnt_pos[jid]), ('axis', m.jnt_axis[jid]), ('range', m.jnt_range[jid]),
                          ('qpos0', qpos0_of(m, jid)), ('stiffness', m.jnt_stiffness[jid]),
                          ('springref', m.qpos_spring[m.jnt_qposadr[jid]]), ('damping', m.dof_damping[dof]),
                          ('armature', m.dof_armature[dof]), ('frictionloss', m.dof_frictionloss[dof])]:
            acc.add(rep.close(f'{w} {fld}', ours, rj[fld]))
        finger = rj['name'].endswith('gripper_finger_joint')
        acc.add(rep.close(w + ' solreflimit', m.jnt_solref[jid], FINGER_SOLREF if finger else DEFAULT_SOLREF))
        acc.add(rep.close(w + ' solimplimit', m.jnt_solimp[jid], FINGER_SOLIMP if finger else DEFAULT_SOLIMP))
        if rj['type'] == 'free':
            ndof = 6
            acc.add(rep.close(w + ' damping (all dofs)', m.dof_damping[dof:dof + ndof], [rj['damping']] * ndof))
            acc.add(rep.close(w + ' armature (all dofs)', m.dof_armature[dof:dof + ndof], [rj['armature']] * ndof))

    n_mesh = 0
    for i, rg in enumerate(ref['geoms']):
        w = f'{task} geom {i} ({rg["name"]})'
        if i >= m.ngeom:
            rep.fail(w + ' missing')
            continue
        rep.exact(w + ' name', name(m, G, i), rg['name'])
        rep.exact(w + ' body', name(m, B, m.geom_bodyid[i]) if m.geom_bodyid[i] else 'world', rnames[rg['body']])
        typ = GEOM_TYPES.get(int(m.geom_type[i]), str(int(m.geom_type[i])))
        if rg['type'] == 'mesh':
            n_mesh += 1
            # Mesh replaced by a box spanning the mesh's AABB in the mesh geom's frame.
            rep.exact(w + ' type (mesh -> box)', typ, 'box')
            c = np.array(rg['aabb'][:3])
            rc = np.zeros(3)
            mujoco.mju_rotVecQuat(rc, c, np.array(rg['quat'], dtype=float))
            exp_pos, exp_size = np.array(rg['pos']) + rc, rg['aabb'][3:]
        else:
            rep.exact(w + ' type', typ, rg['type'])
            exp_pos, exp_size = rg['pos'], rg['size']
            if rg['type'] == 'plane':
                exp_size = rg['size'][:2]  # the third entry is the rendering grid spacing
        size = m.geom_size[i][:2] if rg['type'] == 'plane' else m.geom_size[i]
        if rg['type'] == 'cylinder':
            size, exp_size = m.geom_size[i][:2], rg['size'][:2]
        for fld, ours, exp in [('size', size, exp_size), ('pos', m.geom_pos[i], exp_pos),
                               ('quat', m.geom_quat[i], rg['quat']), ('friction', m.geom_friction[i], rg['friction']),
                               ('solref', m.geom_solref[i], rg['solref']), ('solimp', m.geom_solimp[i], rg['solimp']),
                               ('margin', m.geom_margin[i], rg['margin'])]:
            acc.add(rep.close(f'{w} {fld}', ours, exp))
        for fld, ours in [('condim', m.geom_condim[i]), ('contype', m.geom_contype[i]),
                          ('conaffinity', m.geom_conaffinity[i])]:
            rep.exact(f'{w} {fld}', int(ours), rg[fld])

    for rs in ref['sites']:
        sid = mujoco.mj_name2id(m, S, rs['name'])
        w = f'{task} site {rs["name"]}'
        if sid < 0:
            rep.fail(w + ' missing')
            continue
        rep.exact(w + ' body', name(m, B, m.site_bodyid[sid]), rnames[rs['body']])
        acc.add(rep.close(w + ' pos', m.site_pos[sid], rs['pos']))
        acc.add(rep.close(w + ' quat', m.site_quat[sid], rs['quat']))

    for i, re_ in enumerate(ref['equality']):
        w = f'{task} equality {i}'
        if i >= m.neq:
            rep.fail(w + ' missing')
            continue
        rep.exact(w + ' type', int(m.eq_type[i]), re_['type'])
        rep.exact(w + ' body1', name(m, B, m.eq_obj1id[i]), rnames[re_['obj1']])
        rep.exact(w + ' body2', name(m, B, m.eq_obj2id[i]), rnames[re_['obj2']])
        acc.add(rep.close(w + ' solref', m.eq_solref[i], re_['solref']))
        acc.add(rep.close(w + ' solimp', m.eq_solimp[i], re_['solimp']))
        rep.exact(w + ' active', bool(m.eq_active0[i]), True)

    ours_ex = sorted(tuple(sorted((name(m, B, s >> 16), name(m, B, s & 0xFFFF)))) for s in m.exclude_signature)
    ref_ex = sorted(tuple(sorted((rnames[a], rnames[b]))) for a, b in ref['exclude'])
    rep.exact(f'{task} contact excludes', ours_ex, ref_ex)

    for i, ra in enumerate(ref['actuators']):
        w = f'{task} actuator {ra["name"]}'
        aid = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_ACTUATOR, ra['name'])
        if aid < 0:
            rep.fail(w + ' missing')
            continue
        rep.exact(w + ' id', aid, i)
        rep.exact(w + ' joint', name(m, J, m.actuator_trnid[aid][0]), ra['joint'])
        rep.exact(w + ' trntype', int(m.actuator_trntype[aid]), int(mujoco.mjtTrn.mjTRN_JOINT))
        acc.add(rep.close(w + ' gainprm', m.actuator_gainprm[aid][:3], ra['gainprm']))
        acc.add(rep.close(w + ' biasprm', m.actuator_biasprm[aid][:3], ra['biasprm']))
        acc.add(rep.close(w + ' ctrlrange', m.actuator_ctrlrange[aid], ra['ctrlrange']))
        acc.add(rep.close(w + ' gear', m.actuator_gear[aid], [1, 0, 0, 0, 0, 0]))
        rep.exact(w + ' ctrllimited', bool(m.actuator_ctrllimited[aid]), True)
        rep.exact(w + ' forcelimited', bool(m.actuator_forcelimited[aid]), False)
        rep.exact(w + ' dyntype', int(m.actuator_dyntype[aid]), int(mujoco.mjtDyn.mjDYN_NONE))
        rep.exact(w + ' gaintype', int(m.actuator_gaintype[aid]), int(mujoco.mjtGain.mjGAIN_FIXED))
        rep.exact(w + ' biastype', int(m.actuator_biastype[aid]), int(mujoco.mjtBias.mjBIAS_AFFINE))
    return m, acc, n_mesh


def dynamics_quantities(m, qpos, qvel):
    """M, M without armature, qfrc_bias, rne(flg_acc=0), gravity-only bias, qfrc_passive."""
    d = mujoco.MjData(m)
    d.qpos[:] = qpos
    d.qvel[:] = qvel
    mujoco.mj_forward(m, d)
    M = np.zeros((m.nv, m.nv))
    mujoco.mj_fullM(m, d, M)
    rne = np.zeros(m.nv)
    mujoco.mj_rne(m, d, 0, rne)
    out = {'M': M.copy(), 'M_no_armature': M - np.diag(m.dof_armature), 'qfrc_bias': d.qfrc_bias.copy(),
           'mj_rne_flg0': rne, 'qfrc_passive': d.qfrc_passive.copy()}
    d.qvel[:] = 0
    mujoco.mj_forward(m, d)
    out['qfrc_gravity_only'] = d.qfrc_bias.copy()
    return out


QUANTS = ['M', 'M_no_armature', 'qfrc_bias', 'mj_rne_flg0', 'qfrc_gravity_only', 'qfrc_passive']


def check_dynamics(dyn, rep):
    m = load('push')
    print(f'push.xml dynamics vs fetch_v4_dynamics.json ({dyn["model_xml"]}, mujoco {dyn["mujoco_version"]}, '
          f'gymnasium-robotics {dyn["gymnasium_robotics_version"]})')
    rep.exact('dynamics nq', m.nq, dyn['nq'])
    rep.exact('dynamics nv', m.nv, dyn['nv'])
    dof_names = []
    for i in range(m.nv):
        j = m.dof_jntid[i]
        n = name(m, mujoco.mjtObj.mjOBJ_JOINT, j)
        dof_names.append(n if m.jnt_type[j] != 0 else f'{n}[{i - m.jnt_dofadr[j]}]')
    rep.exact('dynamics dof_names', dof_names, dyn['dof_names'])
    rep.close('dynamics dof_armature', m.dof_armature, dyn['dof_armature'])
    rep.close('dynamics dof_damping', m.dof_damping, dyn['dof_damping'])
    rep.close('dynamics gravity', m.opt.gravity, dyn['gravity'])
    worst = Acc()
    for c in dyn['configs']:
        q = dynamics_quantities(m, c['qpos'], c['qvel'])
        print(f'  config {c["name"]}:')
        for k in QUANTS:
            t = rep.close(f'dynamics {c["name"]} {k}', q[k], c[k])
            worst.add(t)
            print(f'    {k:18s} max abs {t[0]:.3e}  max rel {t[1]:.3e}  (scaled {t[2]:.3e})')
        a = q['M'][6:13, 6:13]
        print(f'    cond(arm M) {np.linalg.cond(a):.6g} (ref {c["arm_block_cond"]:.6g}); '
              f'cond(full M) {np.linalg.cond(q["M"]):.6g} (ref {c["full_M_cond"]:.6g})')
    print(f'  all configs: {worst}')
    return m


def check_arm(push_model_json, dyn, rep):
    """arm.xml: same inertials/joints as push; base pose = push reset; M etc. = push's arm block."""
    arm = mujoco.MjModel.from_xml_path(os.path.join(HERE, 'arm.xml'))
    push = load('push')
    acc = Acc()
    print('arm.xml (7 arm joints + 2 fingers, shoulder_pan_link welded to the world):')
    rep.exact('arm nq', arm.nq, 9)
    rep.exact('arm nv', arm.nv, 9)
    rep.exact('arm joints', [name(arm, mujoco.mjtObj.mjOBJ_JOINT, j) for j in range(arm.njnt)], ARM_JOINTS)
    B = mujoco.mjtObj.mjOBJ_BODY
    ref_bodies = {b['name']: b for b in push_model_json['bodies']} if push_model_json else None
    # Per-body inertial numbers against push.xml (and the spec JSON when available).
    for b in range(1, arm.nbody):
        bn = name(arm, B, b)
        pb = mujoco.mj_name2id(push, B, bn)
        if pb < 0:
            rep.fail(f'arm body {bn} not in push.xml')
            continue
        flds = [('mass', 'body_mass'), ('ipos', 'body_ipos'), ('iquat', 'body_iquat'), ('inertia', 'body_inertia')]
        if b > 1:
            flds += [('pos', 'body_pos'), ('quat', 'body_quat')]
            rep.exact(f'arm body {bn} parent', name(arm, B, arm.body_parentid[b]),
                      name(push, B, push.body_parentid[pb]))
        for fld, attr in flds:
            acc.add(rep.close(f'arm body {bn} {fld} vs push.xml', getattr(arm, attr)[b], getattr(push, attr)[pb]))
            if ref_bodies:
                acc.add(rep.close(f'arm body {bn} {fld} vs spec', getattr(arm, attr)[b], ref_bodies[bn][fld]))
    for j in range(arm.njnt):
        jn = name(arm, mujoco.mjtObj.mjOBJ_JOINT, j)
        pj = mujoco.mj_name2id(push, mujoco.mjtObj.mjOBJ_JOINT, jn)
        rep.exact(f'arm joint {jn} type', int(arm.jnt_type[j]), int(push.jnt_type[pj]))
        rep.exact(f'arm joint {jn} limited', int(arm.jnt_limited[j]), int(push.jnt_limited[pj]))
        for attr in ['jnt_pos', 'jnt_axis', 'jnt_range', 'jnt_stiffness', 'jnt_solref', 'jnt_solimp']:
            acc.add(rep.close(f'arm joint {jn} {attr}', getattr(arm, attr)[j], getattr(push, attr)[pj]))
        for attr in ['dof_damping', 'dof_armature', 'dof_frictionloss']:
            acc.add(rep.close(f'arm joint {jn} {attr}', getattr(arm, attr)[arm.jnt_dofadr[j]],
                              getattr(push, attr)[push.jnt_dofadr[pj]]))
        acc.add(rep.close(f'arm joint {jn} qpos0', arm.qpos0[arm.jnt_qposadr[j]], push.qpos0[push.jnt_qposadr[pj]]))
        acc.add(rep.close(f'arm joint {jn} springref', arm.qpos_spring[arm.jnt_qposadr[j]],
                          push.qpos_spring[push.jnt_qposadr[pj]]))
    # Base pose: the shoulder_pan_link frame (its own joint at 0) in the Push reset state.
    d = mujoco.MjData(push)
    d.qpos[:] = dyn['configs'][0]['qpos']
    mujoco.mj_kinematics(push, d)
    sp = mujoco.mj_name2id(push, B, 'robot0:shoulder_pan_link')
    par = push.body_parentid[sp]
    pos = np.zeros(3)
    mujoco.mju_rotVecQuat(pos, push.body_pos[sp], d.xquat[par])
    pos += d.xpos[par]
    quat = np.zeros(4)
    mujoco.mju_mulQuat(quat, d.xquat[par], push.body_quat[sp])
    acc.add(rep.close('arm base pos (Push reset)', arm.body_pos[1], pos))
    acc.add(rep.close('arm base quat (Push reset)', arm.body_quat[1], quat))
    print(f'  model numbers: {acc}')
    idx = list(range(6, 15))  # push dofs/qpos of the 7 arm joints + r, l finger (identical indices)
    worst = Acc()
    for c in dyn['configs']:
        # Only valid while the configuration's base/torso equal the reset state's (true for all 4 configs).
        same_base = np.array_equal(c['qpos'][:6], dyn['configs'][0]['qpos'][:6])
        rep.exact(f'arm config {c["name"]} base qpos equals reset', same_base, True)
        q = dynamics_quantities(arm, np.array(c['qpos'])[idx], np.array(c['qvel'])[idx])
        line = []
        # The arm's ancestors in push (base slides, torso_lift slide) only translate, so their
        # (nonzero) velocities add no velocity-product force on the arm dofs: qfrc_bias and
        # rne(flg_acc=0) of arm.xml must equal push's arm block too, up to rounding.
        for k in QUANTS:
            r = np.array(c[k])
            r = r[np.ix_(idx, idx)] if k.startswith('M') else r[idx]
            t = rep.close(f'arm {c["name"]} {k} vs push block', q[k], r)
            worst.add(t)
            line.append(f'{k} {t[0]:.2e}/{t[2]:.2e}')
        print(f'  config {c["name"]} (max abs/scaled): ' + ', '.join(line))
    print(f'  arm block, all configs: {worst}')


# Body pairs in contact in the ORIGINAL (mesh) models at the reset state (fetch_v4.md §6: after reset
# + one zero-action step; also what the mesh models show at initial_qpos itself).
ORIGINAL_RESET_CONTACTS = {
    'reach': {('floor', 'robot0:base_link')},
    'push': {('floor', 'robot0:base_link'), ('robot0:r_gripper_finger_link', 'table0'),
             ('robot0:l_gripper_finger_link', 'table0'), ('object0', 'table0')},
    'pick_and_place': {('floor', 'robot0:base_link'), ('object0', 'table0')},
}
ORIGINAL_RESET_CONTACTS['slide'] = ORIGINAL_RESET_CONTACTS['push']


def report_reset_contacts(rs):
    """Informational (never fails): contacts of our box geometry at each task's reset state.

    The mesh -> box replacement changes collision geometry only; this shows where that matters."""
    print('contacts at the reset states (informational; the box geometry is not the original meshes):')
    for task, env in TASKS:
        m = load(task)
        d = mujoco.MjData(m)
        d.qpos[:] = rs[env]['initial_qpos']
        d.qvel[:] = rs[env]['initial_qvel']
        mujoco.mj_forward(m, d)
        pairs = {}
        for i in range(d.ncon):
            c = d.contact[i]
            n = sorted(name(m, mujoco.mjtObj.mjOBJ_BODY, m.geom_bodyid[g]) or 'floor' for g in (c.geom1, c.geom2))
            n = tuple('floor' if x == 'world' else x for x in n)
            k = tuple(sorted(n))
            cnt, dist = pairs.get(k, (0, np.inf))
            pairs[k] = (cnt + 1, min(dist, c.dist))
        extra = sorted(set(pairs) - ORIGINAL_RESET_CONTACTS[task])
        txt = ', '.join(f'{a}-{b} x{c} (min dist {dd:+.4f})' for (a, b), (c, dd) in sorted(pairs.items()))
        print(f'  {task}: {txt}')
        if extra:
            print(f'    NOTE: not in contact in the original mesh model: {extra}')


def main():
    spec = sys.argv[1] if len(sys.argv) > 1 else os.path.join(REPO, '..', 'shared', 'spec')
    spec = os.path.abspath(spec)
    rep = Report()
    model_path = os.path.join(spec, 'fetch_v4_model.json')
    reset_path = os.path.join(spec, 'fetch_v4_reset_states.json')
    dyn_path = os.path.join(spec, 'fetch_v4_dynamics.json')
    if not os.path.exists(dyn_path):
        dyn_path = os.path.join(REPO, 'oracle', 'tests', 'fixtures', 'fetch_v4_dynamics.json')
    print(f'mujoco {mujoco.__version__}; spec dir {spec}')
    if mujoco.__version__ != '3.11.0':
        print('  note: reference numbers were made with mujoco 3.11.0')
    skipped = []
    ref_model = None
    if os.path.exists(model_path):
        ref_model = json.load(open(model_path))['tasks']
        for task, _ in TASKS:
            n0 = len(rep.failures)
            m, acc, n_mesh = check_model(task, ref_model[task], rep)
            status = 'OK' if len(rep.failures) == n0 else 'FAIL'
            print(f'{task}.xml: nq={m.nq} nv={m.nv} nbody={m.nbody} ngeom={m.ngeom} ({n_mesh} mesh->box) '
                  f'nu={m.nu}: model numbers {acc} {status}')
    else:
        skipped.append('model (no fetch_v4_model.json)')
    if os.path.exists(reset_path):
        rs = json.load(open(reset_path))
        for task, env in TASKS:
            m = load(task)
            rep.exact(f'{env} initial_qpos length', len(rs[env]['initial_qpos']), m.nq)
            rep.exact(f'{env} initial_qvel length', len(rs[env]['initial_qvel']), m.nv)
            print(f'{env}: initial_qpos {len(rs[env]["initial_qpos"])} (nq {m.nq}), '
                  f'initial_qvel {len(rs[env]["initial_qvel"])} (nv {m.nv})')
        report_reset_contacts(rs)
    else:
        skipped.append('reset states (no fetch_v4_reset_states.json)')
    dyn = json.load(open(dyn_path))
    print(f'dynamics reference: {dyn_path}')
    check_dynamics(dyn, rep)
    check_arm(ref_model['push'] if ref_model else None, dyn, rep)
    for s in skipped:
        print('SKIP ' + s)
    if rep.failures:
        print(f'FAILED: {len(rep.failures)} mismatches')
        return 1
    print('PASS: all checks within 1e-12 relative (1e-12 absolute floor)' +
          (f' ({len(skipped)} part(s) skipped)' if skipped else ''))
    return 0


if __name__ == '__main__':
    sys.exit(main())
