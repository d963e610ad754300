"""Pinocchio's side of the URDF comparisons (urdf_corpus.py, corpus_fixtures.py).

`Reference(path, options)` loads a URDF with Pinocchio (fixed base) as armgen imports it with the
same options, and `Reference.evaluate(q, qd, qdd, tau)` gives M, nle, G, the inverse and the
forward dynamics, with the URDF's viscous damping, in armgen's joint conventions. The options
are those of `urdf::ImportOptions`:

- `mimic`: "couple" (default): a mimic joint m (q_m = r q_i + o) is not a degree of freedom.
  Pinocchio's model of the file without mimic support (every joint free) is evaluated at
  q_full = J q + o, qd_full = J qd, qdd_full = J qdd and projected by virtual work: M = J^T M J,
  nle = J^T nle, G = J^T G, rnea = J^T rnea (exact: the coupling is linear). Where Pinocchio's
  own mimic model loads (`buildModelFromUrdf(path, mimic=True)`; it refuses Talos and Romeo:
  "The parent joint of the mimic joint is not in the kinematic tree") and nothing is locked,
  its M, nle and rnea are checked to equal the projection. "lock" locks every mimic joint at
  its offset (`buildReducedModel`).
- `root`, `tip`: only the movable joints on the path from `root` down to `tip` stay degrees of
  freedom; every other movable joint is locked (`buildReducedModel`) at its `lock` value, else
  at 0 (a mimic joint at multiplier * its locked leader + offset; a mimic joint whose leader
  stays a degree of freedom stays coupled to it, on the path or not). So the rest of the tree beyond
  the root rides on the chain as fixed mass (the tool or gripper beyond the tip included), and
  what is not beyond the root cannot move the chain: with a fixed base its mass does not enter
  the chain's dynamics. Gravity is (0, 0, -9.81) in the root link's frame (armgen's convention
  for an imported model); the root's rotation in the URDF world at the locked configuration is
  then checked to be the identity, so the URDF's world and armgen's agree on "down" (a root
  turned away from the world is refused here rather than guessed).
- `lock`: [(joint, value), ...] joints fixed at a value, links merged.

Damping (URDF `<dynamics damping="b">`): armgen's joint `friction` is b, a viscous torque
b * qd opposing the motion: tau = M qdd + C qd + G + b qd. Pinocchio stores the damping but its
rnea, nonLinearEffects and aba ignore it, so it is added here: rnea + b qd, and
aba(q, qd, tau - b qd). A coupled mimic joint m (q_m = r q_i + o) carries its own damping b_m
along: its torque -b_m r qd_i does virtual work through dq_m/dq_i = r, so the leader i gets
b_i + r^2 b_m (J^T diag(b) J). Coulomb friction (URDF `<dynamics friction="f">`) is armgen's
joint `coulomb`, a torque f tanh(qd / eps) with eps = 1e-3 rad/s (armgen's
`mechanics::COULOMB_WIDTH`), a smooth sign; Pinocchio's algorithms have no Coulomb term, so it
is added here the same way, in the full coordinates and projected: J^T (f * tanh(J qd / eps)).

Forward dynamics with coupled mimic joints: Pinocchio's aba has no coupled form (and 4.1's
aba refuses JointModelMimic), so there `aba` = solve(M, tau - nle - b qd), checked against the
projected rnea.
"""

import math
import xml.etree.ElementTree as ET

import numpy as np
import pinocchio as pin

GRAVITY = [0.0, 0.0, -9.81]
# armgen's model::ROTATION_SNAP. Reference(snap=True) snaps Pinocchio's joint placement rotation
# entries this close to 0/+-1 as armgen does; the default compares with the file as Pinocchio reads
# it (on the corpus, snapping made g1_29dof_with_hand 1.1e-9 off instead of 2.7e-10: armgen's
# other snaps, of inertial and fixed-joint origins, cannot be repeated on Pinocchio's model).
SNAP = 1e-9
TOL_SELF = 1e-9  # self-checks (relative to max(1, max |value|))


# armgen's smooth sign for Coulomb friction (codegen/src/mechanics/mod.rs, COULOMB_WIDTH).
COULOMB_WIDTH = 1e-3


class UrdfJoints:
    """The joints of a URDF, read independently of Pinocchio: type, parent, child, limits,
    damping and mimic (leader, multiplier, offset)."""

    def __init__(self, path):
        root = ET.parse(path).getroot()
        self.root_links = None
        self.joints = {}
        for j in root.findall("joint"):
            limit, dyn, mimic = j.find("limit"), j.find("dynamics"), j.find("mimic")
            self.joints[j.get("name")] = {
                "type": j.get("type"),
                "parent": j.find("parent").get("link"),
                "child": j.find("child").get("link"),
                "lower": None if limit is None else float(limit.get("lower", "0")),
                "upper": None if limit is None else float(limit.get("upper", "0")),
                "damping": 0.0 if dyn is None else float(dyn.get("damping", "0")),
                "coulomb": 0.0 if dyn is None else float(dyn.get("friction", "0")),
                "mimic": None if mimic is None else (
                    mimic.get("joint"), float(mimic.get("multiplier", "1")),
                    float(mimic.get("offset", "0"))),
            }
        links = [l.get("name") for l in root.findall("link")]
        children = {j["child"] for j in self.joints.values()}
        self.roots = [l for l in links if l not in children]
        self.joint_of_child = {j["child"]: n for n, j in self.joints.items()}

    def has_mimic(self):
        return any(j["mimic"] for j in self.joints.values())

    def path(self, top, link):
        """Joint names from link `top` down to `link`, top first; None if `top` is not above."""
        out = []
        while link != top:
            if link not in self.joint_of_child:
                return None
            name = self.joint_of_child[link]
            out.append(name)
            link = self.joints[name]["parent"]
        return out[::-1]


def _snap(r):
    r = np.array(r)
    worst = 0.0
    for target in (0.0, 1.0, -1.0):
        near = np.abs(r - target) < SNAP
        worst = max(worst, float(np.abs(r - target)[near].max(initial=0.0)))
        r[near] = target
    return r, worst


def options_text(options):
    """The options as one short string for tables."""
    parts = []
    for key in ("tool", "root", "tip"):
        if options.get(key):
            parts.append(f"--{key} {options[key]}")
    if options.get("lock"):
        parts.append("--lock " + ",".join(f"{n}={v!r}" for n, v in options["lock"]))
    if options.get("mimic", "couple") != "couple":
        parts.append(f"--mimic {options['mimic']}")
    return " ".join(parts)


class Reference:
    def __init__(self, path, options=None, snap=False):
        options = dict(options or {})
        self.options = options
        self.urdf = UrdfJoints(path)
        joints = self.urdf.joints
        mode = options.get("mimic", "couple")
        assert mode in ("couple", "lock"), mode
        lock = dict(options.get("lock") or [])
        for name in lock:
            if name not in joints or joints[name]["type"] == "fixed":
                raise ValueError(f"--lock {name}: no such movable joint")
        movable = [n for n, j in joints.items() if j["type"] != "fixed"]
        # Joints that stay degrees of freedom (before mimic coupling).
        keep = set(movable)
        if options.get("root") or options.get("tip"):
            assert len(self.urdf.roots) == 1
            top = options.get("root") or self.urdf.roots[0]
            tip = options.get("tip")
            if tip is None:
                raise ValueError("a root without a tip: not compared")
            chain = self.urdf.path(top, tip)
            if chain is None:
                raise ValueError(f"--root {top} is not above --tip {tip}")
            keep = {n for n in chain if joints[n]["type"] != "fixed"}
        # A mimic joint whose leader is not a joint of the file couples nothing: it is an
        # independent joint (as armgen imports it, with a warning, and as Pinocchio's default
        # loader reads every mimic joint).
        self.dangling = sorted(n for n in movable
                               if joints[n]["mimic"] and joints[n]["mimic"][0] not in joints)
        for n in self.dangling:
            joints[n]["mimic"] = None
        mimics = {n for n in movable if joints[n]["mimic"]}
        if mode == "couple":  # a mimic joint moves with its leader, on the chain or not
            keep |= {n for n in mimics if joints[n]["mimic"][0] in keep}
        keep -= set(lock)
        for n in sorted(mimics):
            leader = joints[n]["mimic"][0]
            assert not joints[leader]["mimic"], f"{n}: mimics a mimic joint"
        if mode == "lock":
            keep -= mimics
        # A coupled mimic joint moves with its leader; if the leader is locked, it is too.
        for n in sorted(mimics & keep):
            if joints[n]["mimic"][0] not in keep:
                keep.discard(n)
        locked = [n for n in movable if n not in keep]
        self.coupled = sorted(mimics & keep)

        # Pinocchio's model without mimic support: every movable joint a degree of freedom.
        full = pin.buildModelFromUrdf(str(path))
        assert list(full.gravity.linear) == GRAVITY
        qref = pin.neutral(full)
        values = {n: lock.get(n, 0.0) for n in locked}
        for n in locked:  # mimic joints locked with (or as) their leader
            if joints[n]["mimic"] and n not in lock:
                leader, mult, off = joints[n]["mimic"]
                values[n] = (mult * values.get(leader, 0.0) + off) if mode == "couple" else off
        ids = []
        for n, v in values.items():
            jid = full.getJointId(n)
            assert jid < full.njoints, f"pinocchio has no joint {n}"
            set_angle(full.joints[jid], qref, v)
            ids.append(jid)
        self.locked = {n: values[n] for n in sorted(values)}
        model = pin.buildReducedModel(full, sorted(ids), qref) if ids else full
        # The root's rotation in the URDF world at the locked configuration.
        root = options.get("root")
        if root and root != self.urdf.roots[0]:
            d = full.createData()
            pin.framesForwardKinematics(full, d, qref)
            rot = d.oMf[full.getFrameId(root)].rotation
            if np.abs(rot - np.eye(3)).max() > 1e-12:
                raise ValueError(f"--root {root} is turned in the URDF world: gravity ambiguous")
        self.snapped = 0.0
        for i in range(1, model.njoints if snap else 1):
            pl = model.jointPlacements[i]
            r, w = _snap(pl.rotation)
            self.snapped = max(self.snapped, w)
            model.jointPlacements[i] = pin.SE3(r, pl.translation)
        self.model = model
        self.data = model.createData()
        # Pinocchio's degrees of freedom in its v order; ours are those less the coupled ones.
        self.full_names = []
        for i in range(1, model.njoints):
            jm = model.joints[i]
            assert jm.nv == 1 and jm.idx_v == len(self.full_names), f"{model.names[i]}: nv {jm.nv}"
            self.full_names.append(model.names[i])
        self.names = [n for n in self.full_names if n not in self.coupled]
        # q_full = J q + offset (a mimic joint: multiplier * leader + offset), so qd_full = J qd,
        # qdd_full = J qdd, and the coupled dynamics are J^T (full dynamics) by virtual work.
        self.J = np.zeros((len(self.full_names), len(self.names)))
        self.offset = np.zeros(len(self.full_names))
        for r, name in enumerate(self.full_names):
            if name in self.coupled:
                leader, mult, off = joints[name]["mimic"]
                self.J[r, self.names.index(leader)] = mult
                self.offset[r] = off
            else:
                self.J[r, self.names.index(name)] = 1.0
        self.full_damping = np.array([joints[n]["damping"] for n in self.full_names])
        self.damping = np.diag(self.J.T @ np.diag(self.full_damping) @ self.J)
        assert np.allclose(self.J.T @ np.diag(self.full_damping) @ self.J, np.diag(self.damping))
        self.full_coulomb = np.array([joints[n]["coulomb"] for n in self.full_names])
        self.mimic_model = None
        if self.coupled and not ids:
            try:  # Pinocchio's own mimic model, to cross-check the projection
                self.mimic_model = pin.buildModelFromUrdf(str(path), mimic=True)
            except Exception as e:  # noqa: BLE001
                self.mimic_refusal = str(e).splitlines()[0]

    def limits(self):
        """Sampling box per degree of freedom: the URDF limits, [-pi, pi] where there are none
        (continuous joints, lower == upper, |limit| >= 1e16) or where they are wider."""
        lo, hi = [], []
        for name in self.names:
            j = self.urdf.joints[name]
            a, b = j["lower"], j["upper"]
            if j["type"] == "continuous" or a is None or a >= b or max(abs(a), abs(b)) >= 1e16:
                a, b = -math.pi, math.pi
            if j["type"] != "prismatic":
                a, b = max(a, -math.pi), min(b, math.pi)
            lo.append(a)
            hi.append(b)
        return np.array(lo), np.array(hi)

    def states(self, seed, count):
        """State 0 is all zero; then `count` states from default_rng(seed), drawn per state in
        the order q, qd, qdd, tau: q uniform within `limits`, qd, qdd uniform in [-2, 2], tau
        uniform in [-5, 5]."""
        n = len(self.names)
        lo, hi = self.limits()
        rng = np.random.default_rng(seed)
        out = [(np.zeros(n), np.zeros(n), np.zeros(n), np.zeros(n))]
        for _ in range(count):
            q = rng.uniform(lo, hi)
            qd = rng.uniform(-2.0, 2.0, n)
            qdd = rng.uniform(-2.0, 2.0, n)
            tau = rng.uniform(-5.0, 5.0, n)
            out.append((q, qd, qdd, tau))
        return out

    def configuration(self, model, q_full):
        """Pinocchio's configuration vector for joint values `q_full` (continuous: cos, sin)."""
        x = pin.neutral(model)
        for k, v in enumerate(q_full):
            set_angle(model.joints[k + 1], x, v)
        return x

    def full(self, q, qd, qdd, tau):
        """M, nle, G, rnea of Pinocchio's model (every joint a degree of freedom) at the state
        of the coupled coordinates, projected: J^T M J, J^T nle, J^T G, J^T rnea."""
        m, d, J = self.model, self.data, self.J
        x = self.configuration(m, J @ q + self.offset)
        raw = np.array(pin.crba(m, d, x))
        M = J.T @ (np.triu(raw) + np.triu(raw, 1).T) @ J
        nle = J.T @ np.array(pin.nonLinearEffects(m, d, x, J @ qd))
        G = J.T @ np.array(pin.computeGeneralizedGravity(m, d, x))
        rnea = J.T @ np.array(pin.rnea(m, d, x, J @ qd, J @ qdd))
        return M, nle, G, rnea, x

    def coulomb_torque(self, qd):
        """Coulomb friction as armgen models it, f tanh(qd / eps), projected on the degrees of
        freedom."""
        return self.J.T @ (self.full_coulomb * np.tanh((self.J @ qd) / COULOMB_WIDTH))

    def evaluate(self, q, qd, qdd, tau):
        """M, nle (= C qd + G, no damping), G, h (= nle + b qd), rnea (= M qdd + h) and aba
        (= inv(M) (tau - h)), each checked against the others."""
        # Viscous and Coulomb friction, which Pinocchio's algorithms leave out.
        friction = self.damping * qd + self.coulomb_torque(qd)
        M, nle, G, rnea, x = self.full(q, qd, qdd, tau)
        np.linalg.cholesky(M)  # raises unless positive definite
        h = nle + friction
        rnea = rnea + friction
        if self.coupled:
            aba = np.linalg.solve(M, tau - h)  # Pinocchio's aba has no coupled form
            back = self.full(q, qd, aba, tau)[3] + friction
        else:
            aba = np.array(pin.aba(self.model, self.data, x, qd, tau - friction))
            back = np.array(pin.rnea(self.model, self.data, x, qd, aba)) + friction
        checks = [
            ("rnea == M qdd + h", rnea, M @ qdd + h),
            ("rnea(q, qd, aba) + b qd == tau", back, tau),
            ("G == nle at qd = 0", self.full(q, 0 * qd, 0 * qd, tau)[1], G),
        ]
        if self.mimic_model is not None:  # Pinocchio's mimic model gives the same numbers
            mm = self.mimic_model
            md = mm.createData()
            xm = pin.neutral(mm)
            for k, name in enumerate(self.names):
                set_angle(mm.joints[mm.getJointId(name)], xm, q[k])
            perm = [mm.joints[mm.getJointId(n)].idx_v for n in self.names]
            raw = np.array(pin.crba(mm, md, xm))
            Mm = np.triu(raw) + np.triu(raw, 1).T
            vd, vdd = np.zeros(mm.nv), np.zeros(mm.nv)
            vd[perm], vdd[perm] = qd, qdd
            checks += [
                ("mimic model M", Mm[np.ix_(perm, perm)], M),
                ("mimic model nle", np.array(pin.nonLinearEffects(mm, md, xm, vd))[perm], nle),
                ("mimic model rnea", np.array(pin.rnea(mm, md, xm, vd, vdd))[perm] + friction, rnea),
            ]
        # The round trip through aba loses about cond(M) * eps (icub's massless-inertia links
        # give cond(M) ~ 1e5); the other identities hold to TOL_SELF.
        cond = float(np.linalg.cond(M))
        for what, got, want in checks:
            err = relative_error(got, want)
            tol = max(TOL_SELF, 1e-13 * cond) if "aba" in what else TOL_SELF
            assert err <= tol, f"self-check {what}: {err:.2e} (cond(M) {cond:.1e})"
        out = {"M": M, "nle": nle, "G": G, "h": h, "rnea": rnea, "aba": aba}
        if not self.coupled:
            out.update(self.aba_derivatives(x, q, qd, tau, M))
        for k, v in out.items():
            assert np.all(np.isfinite(v)), k
        return out

    def aba_derivatives(self, x, q, qd, tau, M):
        """Pinocchio's computeABADerivatives at tau - b qd (the viscous friction, which its ABA
        leaves out; Coulomb friction is left out of the derivatives, as armgen's aba_derivatives
        and linearize leave it): daba_dq = ddq_dq, daba_dqd = ddq_dv - Minv diag(b), daba_dtau =
        Minv (checked against inv(M))."""
        dq, dv, minv = (np.array(m, dtype=float) for m in pin.computeABADerivatives(
            self.model, self.data, x, qd, tau - self.damping * qd))
        minv = np.triu(minv) + np.triu(minv, 1).T
        err = relative_error(minv, np.linalg.inv(M))
        assert err <= max(TOL_SELF, 1e-13 * float(np.linalg.cond(M))), f"Minv: {err:.2e}"
        return {"daba_dq": dq, "daba_dqd": dv - minv * self.damping[None, :], "daba_dtau": minv}


def set_angle(jm, x, v):
    """Writes joint value `v` into configuration `x` (continuous joints: cos, sin)."""
    if jm.nq == 2:
        x[jm.idx_q:jm.idx_q + 2] = [math.cos(v), math.sin(v)]
    else:
        assert jm.nq == 1, f"nq = {jm.nq}"
        x[jm.idx_q] = v


def relative_error(got, want):
    """max |got - want| / max(1, max |want|): the measure of every comparison."""
    got, want = np.asarray(got, dtype=float), np.asarray(want, dtype=float)
    assert got.shape == want.shape, (got.shape, want.shape)
    scale = max(1.0, float(np.abs(want).max(initial=0.0)))
    return float(np.abs(got - want).max(initial=0.0)) / scale
