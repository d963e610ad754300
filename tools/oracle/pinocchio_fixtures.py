#!/usr/bin/env python3
"""Independent-engine oracle: write Pinocchio reference values as JSON fixtures.

For each model (models/ur5.urdf, models/panda.urdf) this loads the URDF with Pinocchio,
draws a few joint states with a fixed seed, and records mass matrix, bias forces, gravity,
RNEA, ABA, the analytic ABA derivatives and the tool frame's position and linear Jacobian
into tests/fixtures/pinocchio/<name>.json.

Nothing is written unless every self-check passes (see check_model and evaluate).
CI never runs this script; the Rust tests only read the JSON.  See README.md beside it.

Usage (from the repository root, in the venv described in README.md):
    python tools/oracle/pinocchio_fixtures.py           # (re)write the fixtures
    python tools/oracle/pinocchio_fixtures.py --check   # exit 1 if the files would change
"""

import argparse
import hashlib
import json
import math
import os
import platform
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pinocchio as pin

REPO = Path(__file__).resolve().parents[2]
GENERATOR = "tools/oracle/pinocchio_fixtures.py"
OUT_DIR = "tests/fixtures/pinocchio"
SEED = 42
N_RANDOM = 6
GRAVITY = [0.0, 0.0, -9.81]

MODELS = [
    # (fixture name, URDF path relative to the repository root, tool frame, q sampling clip):
    # the UR5's ±2π limits are clipped to ±π for sampling; the Panda's limits are used as is.
    ("ur5", "models/ur5.urdf", "tool0", math.pi),
    ("panda", "models/panda.urdf", "panda_hand_tcp", None),
]

# Self-check tolerances.
TOL_SYM = 1e-12  # |M - M^T|, |Minv - Minv^T| before symmetrising (absolute)
TOL_ROUNDTRIP = 1e-9  # |rnea(q, qd, aba(q, qd, tau)) - tau| (absolute, N m)
TOL_FD_REL = 1e-5  # central differences vs computeABADerivatives, relative
TOL_MINV_REL = 1e-9  # |daba_dtau - inv(M)| / |inv(M)|
TOL_IDENTITY = 1e-9  # rnea == M qdd + nle, aba == Minv (tau - nle), nle(qd=0) == G
TOL_PLACEMENT = 1e-14  # pinocchio joint placements vs our own reading of the URDF text
TOL_FK = 1e-12  # pinocchio frame positions vs our own URDF forward kinematics (m)
TOL_JAC_FD = 1e-7  # jacobian vs central differences of fk_tool
FD_STEP = 1e-6


# ---------------------------------------------------------------------------------------
# Our own reading of the URDF, to check Pinocchio's (joint order, numbers used as is).


def _floats(text, default):
    if text is None:
        return np.array(default, dtype=float)
    return np.array([float(t) for t in text.split()], dtype=float)


def _rpy_matrix(rpy):
    r, p, y = rpy
    cr, sr, cp, sp, cy, sy = math.cos(r), math.sin(r), math.cos(p), math.sin(p), math.cos(y), math.sin(y)
    rx = np.array([[1, 0, 0], [0, cr, -sr], [0, sr, cr]])
    ry = np.array([[cp, 0, sp], [0, 1, 0], [-sp, 0, cp]])
    rz = np.array([[cy, -sy, 0], [sy, cy, 0], [0, 0, 1]])
    return rz @ ry @ rx  # URDF: fixed-axis roll about x, then pitch about y, then yaw about z


def _axis_angle(axis, angle):
    axis = axis / np.linalg.norm(axis)
    k = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
    return np.eye(3) + math.sin(angle) * k + (1 - math.cos(angle)) * (k @ k)


def _hom(rot, pos):
    t = np.eye(4)
    t[:3, :3] = rot
    t[:3, 3] = pos
    return t


class Urdf:
    def __init__(self, path):
        root = ET.parse(path).getroot()
        self.links = [l.get("name") for l in root.findall("link")]
        self.joints = {}
        for j in root.findall("joint"):
            origin = j.find("origin")
            axis = j.find("axis")
            limit = j.find("limit")
            dyn = j.find("dynamics")
            self.joints[j.get("name")] = {
                "type": j.get("type"),
                "parent": j.find("parent").get("link"),
                "child": j.find("child").get("link"),
                "xyz": _floats(None if origin is None else origin.get("xyz"), [0, 0, 0]),
                "rpy": _floats(None if origin is None else origin.get("rpy"), [0, 0, 0]),
                "axis": _floats(None if axis is None else axis.get("xyz"), [1, 0, 0]),
                "lower": None if limit is None else float(limit.get("lower", "0")),
                "upper": None if limit is None else float(limit.get("upper", "0")),
                "dynamics": None if dyn is None else dict(dyn.attrib),
            }
        children = {j["child"] for j in self.joints.values()}
        roots = [l for l in self.links if l not in children]
        assert len(roots) == 1, f"URDF must have one root link, found {roots}"
        self.root = roots[0]
        self.joint_of_child = {j["child"]: name for name, j in self.joints.items()}
        self.snap = False  # set once the pinocchio model's rotations are snapped

    def path_to(self, link):
        """Joint names from the root link down to `link`, root first."""
        path = []
        while link != self.root:
            name = self.joint_of_child[link]
            path.append(name)
            link = self.joints[name]["parent"]
        return path[::-1]

    def movable(self, path):
        return [n for n in path if self.joints[n]["type"] != "fixed"]

    def origin(self, name):
        j = self.joints[name]
        r = _rpy_matrix(j["rpy"])
        if self.snap:
            for target in (0.0, 1.0, -1.0):
                r[np.abs(r - target) < SNAP] = target
        return _hom(r, j["xyz"])

    def fk(self, link, qmap):
        """World pose of `link`; qmap: movable joint name -> angle."""
        t = np.eye(4)
        for name in self.path_to(link):
            j = self.joints[name]
            t = t @ self.origin(name)
            if j["type"] != "fixed":
                t = t @ _hom(_axis_angle(j["axis"], qmap[name]), np.zeros(3))
        return t


# ---------------------------------------------------------------------------------------
# Model-level checks.


def check_model(model, urdf, tool_frame):
    """Checks the conventions written into `notes`; returns facts for the notes."""
    assert model.nq == model.nv, "only revolute chains expected (nq == nv)"
    names = list(model.names)[1:]
    # Every movable URDF joint is revolute (bounded limits) and the tree is a serial chain
    # ending at the tool frame: its movable joints, root first, are exactly pinocchio's joints.
    for n, j in urdf.joints.items():
        assert j["type"] in ("revolute", "fixed"), f"{n}: joint type {j['type']} not handled"
    assert urdf.links.count(tool_frame) == 1, f"{tool_frame} is not a URDF link"
    assert model.existFrame(tool_frame), f"pinocchio has no frame {tool_frame}"
    chain = urdf.movable(urdf.path_to(tool_frame))
    assert chain == names, f"pinocchio joint order {names} != URDF chain order {chain}"
    assert len(chain) == len([j for j in urdf.joints.values() if j["type"] != "fixed"]), \
        "a movable joint is off the root-to-tool chain: not a serial chain"
    for i in range(1, model.njoints):
        assert model.joints[i].idx_q == i - 1 and model.joints[i].idx_v == i - 1
        assert model.parents[i] == i - 1, "pinocchio tree is not a serial chain"
        assert model.joints[i].nq == 1
    # Gravity.
    assert list(model.gravity.linear) == GRAVITY and list(model.gravity.angular) == [0, 0, 0]
    # URDF numbers used as is: each joint placement equals the product of the URDF origins
    # (fixed joints before it folded in) computed here from the raw text, with no snapping of
    # e.g. 1.57079632679 to pi/2 (that would move entries by ~5e-12, far above the tolerance).
    for i, name in enumerate(names, start=1):
        path = urdf.path_to(urdf.joints[name]["child"])  # ends with `name`
        k = path.index(names[i - 2]) + 1 if i > 1 else 0  # fixed joints since the previous one
        t = np.eye(4)
        for n in path[k:]:
            t = t @ urdf.origin(n)
        pl = model.jointPlacements[i]
        assert np.abs(pl.rotation - t[:3, :3]).max() <= TOL_PLACEMENT, f"{name}: rotation"
        assert np.abs(pl.translation - t[:3, 3]).max() <= TOL_PLACEMENT, f"{name}: translation"
    # Damping / friction.
    dynamics = {n: j["dynamics"] for n, j in urdf.joints.items() if j["dynamics"] is not None}
    lower = np.array([urdf.joints[n]["lower"] for n in names])
    upper = np.array([urdf.joints[n]["upper"] for n in names])
    assert np.array_equal(lower, model.lowerPositionLimit)
    assert np.array_equal(upper, model.upperPositionLimit)
    return {"dynamics": dynamics, "lower": lower, "upper": upper}


def symmetrised_from_upper(a):
    """Full symmetric matrix from the upper triangle (what Pinocchio's C++ fills)."""
    a = np.array(a, dtype=float)
    return np.triu(a) + np.triu(a, 1).T


def check_close(name, got, want, tol, relative=False):
    got, want = np.asarray(got), np.asarray(want)
    err = np.abs(got - want).max()
    scale = max(1.0, np.abs(want).max()) if relative else 1.0
    assert np.all(np.isfinite(got)) and err <= tol * scale, \
        f"{name}: max error {err:.3e} > {tol:.1e} (scale {scale:.3e})"
    return err / scale


# ---------------------------------------------------------------------------------------
# One state.


def evaluate(model, urdf, fid, tool_frame, q, qd, qdd, tau):
    n = model.nv
    d = model.createData()

    m_raw = pin.crba(model, d, q).copy()
    if np.abs(np.tril(m_raw, -1)).max() > 0:  # bindings may or may not fill the lower part
        check_close("M symmetric (raw)", np.tril(m_raw, -1), np.triu(m_raw, 1).T, TOL_SYM)
    M = symmetrised_from_upper(m_raw)
    np.linalg.cholesky(M)  # raises unless positive definite
    assert np.all(np.linalg.eigvalsh(M) > 0), "M not positive definite"

    nle = pin.nonLinearEffects(model, d, q, qd).copy()
    G = pin.computeGeneralizedGravity(model, d, q).copy()
    rnea = pin.rnea(model, d, q, qd, qdd).copy()
    aba = pin.aba(model, d, q, qd, tau).copy()
    tau_back = pin.rnea(model, d, q, qd, aba).copy()
    check_close("rnea(q, qd, aba(q, qd, tau)) == tau", tau_back, tau, TOL_ROUNDTRIP)
    check_close("rnea == M qdd + nle", rnea, M @ qdd + nle, TOL_IDENTITY, relative=True)
    check_close("nle(q, 0) == G", pin.nonLinearEffects(model, d, q, np.zeros(n)), G, TOL_IDENTITY,
                relative=True)
    check_close("rnea(q, 0, 0) == G", pin.rnea(model, d, q, np.zeros(n), np.zeros(n)), G,
                TOL_IDENTITY, relative=True)

    dd = model.createData()
    ddq_dq, ddq_dqd, ddq_dtau = (np.array(x, dtype=float) for x in
                                 pin.computeABADerivatives(model, dd, q, qd, tau))
    check_close("computeABADerivatives ddq == aba", dd.ddq, aba, TOL_IDENTITY, relative=True)
    if np.abs(np.tril(ddq_dtau, -1)).max() > 0:  # bindings may or may not fill the lower part
        check_close("Minv symmetric (raw)", np.tril(ddq_dtau, -1), np.triu(ddq_dtau, 1).T, TOL_SYM,
                    relative=True)
    minv = symmetrised_from_upper(ddq_dtau)
    check_close("daba_dtau == inv(M)", minv, np.linalg.inv(M), TOL_MINV_REL, relative=True)
    check_close("aba == Minv (tau - nle)", aba, minv @ (tau - nle), TOL_IDENTITY, relative=True)

    # Central differences of aba; revolute joints only, so q + h e_j is pin.integrate.
    fd_q = np.zeros((n, n))
    fd_qd = np.zeros((n, n))
    fdd = model.createData()
    for j in range(n):
        e = np.zeros(n)
        e[j] = FD_STEP
        fd_q[:, j] = (pin.aba(model, fdd, q + e, qd, tau) - pin.aba(model, fdd, q - e, qd, tau)) \
            / (2 * FD_STEP)
        fd_qd[:, j] = (pin.aba(model, fdd, q, qd + e, tau) - pin.aba(model, fdd, q, qd - e, tau)) \
            / (2 * FD_STEP)
    err_q = check_close("daba_dq vs central differences", ddq_dq, fd_q, TOL_FD_REL, relative=True)
    err_qd = check_close("daba_dqd vs central differences", ddq_dqd, fd_qd, TOL_FD_REL,
                         relative=True)

    # Tool frame.
    pin.framesForwardKinematics(model, d, q)
    fk = d.oMf[fid].translation.copy()
    jac = pin.computeFrameJacobian(model, d, q, fid, pin.LOCAL_WORLD_ALIGNED)[:3, :].copy()
    qmap = dict(zip(list(model.names)[1:], q))
    for f in model.frames:  # every link frame against our own URDF forward kinematics
        if f.type == pin.FrameType.BODY:
            t = urdf.fk(f.name, qmap)
            check_close(f"fk {f.name} translation", d.oMf[model.getFrameId(f.name)].translation,
                        t[:3, 3], TOL_FK)
            check_close(f"fk {f.name} rotation", d.oMf[model.getFrameId(f.name)].rotation,
                        t[:3, :3], TOL_FK)
    fd_jac = np.zeros((3, n))
    fdk = model.createData()
    for j in range(n):
        e = np.zeros(n)
        e[j] = FD_STEP
        pin.framesForwardKinematics(model, fdk, q + e)
        plus = fdk.oMf[fid].translation.copy()
        pin.framesForwardKinematics(model, fdk, q - e)
        fd_jac[:, j] = (plus - fdk.oMf[fid].translation) / (2 * FD_STEP)
    check_close("jacobian_tool vs central differences of fk_tool", jac, fd_jac, TOL_JAC_FD)

    state = {
        "q": q, "qd": qd, "qdd": qdd, "tau": tau,
        "M": M, "nle": nle, "G": G, "coriolis": nle - G,
        "rnea": rnea, "aba": aba,
        "daba_dq": ddq_dq, "daba_dqd": ddq_dqd, "daba_dtau": minv,
        "fk_tool": fk, "jacobian_tool": jac,
    }
    for k, v in state.items():
        assert np.all(np.isfinite(v)), k
    return state, max(err_q, err_qd)


# ---------------------------------------------------------------------------------------


def unsnapped_angles(urdf):
    """rpy values written close to, but not exactly, a multiple of pi/2 (e.g. 1.57079632679)."""
    found = set()
    for j in urdf.joints.values():
        for v in j["rpy"]:
            k = round(v / (math.pi / 2))
            if k != 0 and v != k * (math.pi / 2) and abs(v - k * (math.pi / 2)) < 1e-9:
                found.add(float(v))
    return sorted(found)


def notes_text(urdf, model, tool_frame, facts, lower, upper, q_clip):
    names = list(model.names)[1:]
    unsnapped = unsnapped_angles(urdf)
    if unsnapped:
        odd = [v for v in unsnapped if round(v / (math.pi / 2)) % 2 == 1 and v > 0]
        v = (odd or unsnapped)[0]  # an odd multiple of pi/2 shows the effect: cos(v) != 0
        snap = (f"The URDF writes {unsnapped} (not exactly multiples of pi/2); pinocchio keeps "
                f"them, e.g. cos({v!r}) = {math.cos(v):.2e} stays in the joint placements, so "
                "values differ from a snapped model by ~1e-12. ")
    else:
        snap = ""
    damping = ("The URDF has no <dynamics> elements, so no joint damping or friction (pinocchio "
               "would store URDF damping/friction in the model, but rnea, nle and aba ignore them). "
               if not facts["dynamics"] else
               f"The URDF has <dynamics> on {sorted(facts['dynamics'])}: pinocchio stores "
               "damping/friction in the model, but rnea, nle and aba ignore them, so these values "
               "do NOT include damping or friction. ")
    clip = "" if q_clip is None else f" clipped to [-{q_clip!r}, {q_clip!r}]"
    limits = (f"q uniform within the URDF joint limits{clip} (lower "
              f"{[float(x) for x in lower]}, upper {[float(x) for x in upper]})")
    outside = [n for n, lo, hi in zip(names, lower, upper) if lo > 0 or hi < 0]
    zero_note = (f"; q = 0 is outside the limits of {outside}, the dynamics are defined there all "
                 "the same" if outside else "")
    return (
        "Units: SI (rad, rad/s, rad/s^2, N m, kg m^2, m). Matrices are row-major lists of rows; "
        "row i is output i, column j is input j (e.g. daba_dq[i][j] = d qdd_i / d q_j; "
        "jacobian_tool is 3 x n). Vectors, rows and columns are in joint_names order, which is "
        "pinocchio's q/v order and was checked to equal the URDF's root-to-tool chain order. "
        f"World frame = the URDF root link {urdf.root!r} (pinocchio's universe); gravity "
        "(0, 0, -9.81) m/s^2 along its axes. "
        "Pinocchio reads the URDF numbers as written (joint placements checked to 1e-14 against "
        "the URDF text read independently); the script then snaps every placement rotation "
        f"entry within {SNAP:g} of 0/+-1, as armgen does (largest change "
        f"{facts['snapped']:.1e}). " + snap +
        "Links after fixed joints are merged into their parent body (inertia added) and appear "
        "only as frames. " + damping +
        "M = crba, full symmetric (lower triangle filled from the upper); nle = C(q,qd) qd + G; "
        "coriolis = nle - G = C(q,qd) qd; rnea = M qdd + nle; aba = inv(M) (tau - nle); "
        "daba_* from computeABADerivatives (daba_dtau = inv(M), full symmetric, filled from "
        "its upper triangle). "
        f"fk_tool: world position of frame {tool_frame!r}; jacobian_tool: linear rows of its "
        "frame jacobian in LOCAL_WORLD_ALIGNED (world axes, frame origin) = d fk_tool / d q. "
        "states[0] is all zero (q = qd = qdd = tau = 0" + zero_note + f"); then {N_RANDOM} "
        "states from numpy.random.default_rng(seed), drawn per state in the order q, qd, qdd, "
        "tau: " + limits + ", qd and qdd uniform in [-2, 2], tau uniform in [-5, 5]. qdd is the "
        "input of rnea; tau is the input of aba and its derivatives (independent draws)."
    )


SNAP = 1e-9  # rotation entries this close to 0/+-1 become exact, as armgen's model loader does


def snap_rotations(model):
    """Snaps every joint and frame placement rotation entry within SNAP of 0/+-1 (the URDF's
    1.57079632679 leaves cos = 4.9e-12): the fixtures then describe the model armgen builds
    (models/ur5.urdf through `model::ROTATION_SNAP`), and the comparison tests the dynamics,
    not the treatment of a 5e-12 rounding residue in the file. Returns the largest change."""
    worst = 0.0
    def snapped(r):
        nonlocal worst
        r = np.array(r)
        for target in (0.0, 1.0, -1.0):
            near = np.abs(r - target) < SNAP
            worst = max(worst, float(np.abs(r - target)[near].max(initial=0.0)))
            r[near] = target
        return r
    for i in range(1, model.njoints):
        pl = model.jointPlacements[i]
        model.jointPlacements[i] = pin.SE3(snapped(pl.rotation), pl.translation)
    for f in model.frames:
        f.placement = pin.SE3(snapped(f.placement.rotation), f.placement.translation)
    return worst


def build_fixture(rel_path, tool_frame, q_clip):
    path = REPO / rel_path
    model = pin.buildModelFromUrdf(str(path))
    urdf = Urdf(path)
    facts = check_model(model, urdf, tool_frame)
    facts["snapped"] = snap_rotations(model)
    urdf.snap = True
    fid = model.getFrameId(tool_frame)
    n = model.nv
    lower, upper = facts["lower"], facts["upper"]
    if q_clip is not None:
        lower, upper = np.clip(lower, -q_clip, q_clip), np.clip(upper, -q_clip, q_clip)
    assert np.all(lower < upper)

    rng = np.random.default_rng(SEED)
    inputs = [(np.zeros(n), np.zeros(n), np.zeros(n), np.zeros(n))]
    for _ in range(N_RANDOM):
        q = rng.uniform(lower, upper)
        qd = rng.uniform(-2.0, 2.0, n)
        qdd = rng.uniform(-2.0, 2.0, n)
        tau = rng.uniform(-5.0, 5.0, n)
        inputs.append((q, qd, qdd, tau))

    states = []
    worst_fd = 0.0
    for q, qd, qdd, tau in inputs:
        state, fd_err = evaluate(model, urdf, fid, tool_frame, q, qd, qdd, tau)
        states.append(state)
        worst_fd = max(worst_fd, fd_err)

    fixture = {
        "model": rel_path,
        "model_sha256": hashlib.sha256(path.read_bytes()).hexdigest(),
        "generator": GENERATOR,
        "versions": {
            "python": platform.python_version(),
            "pinocchio": pin.__version__,
            "numpy": np.__version__,
        },
        "seed": SEED,
        "gravity": GRAVITY,
        "joint_names": list(model.names)[1:],
        "tool_frame": tool_frame,
        "notes": notes_text(urdf, model, tool_frame, facts, lower, upper, q_clip),
        "states": states,
    }
    return fixture, worst_fd


# ---------------------------------------------------------------------------------------
# Deterministic JSON: one key per line, matrices one row per line, floats as repr.


def _plain(v):
    if isinstance(v, np.ndarray):
        return v.tolist()
    if isinstance(v, (np.floating,)):
        return float(v)
    return v


def _leaf(v):
    return json.dumps(_plain(v), separators=(", ", ": "), allow_nan=False)


def dumps(fixture):
    out = ["{"]
    items = list(fixture.items())
    for i, (k, v) in enumerate(items):
        comma = "," if i + 1 < len(items) else ""
        if k == "states":
            out.append('  "states": [')
            for s_i, s in enumerate(v):
                out.append("    {")
                s_items = list(s.items())
                for j, (sk, sv) in enumerate(s_items):
                    sc = "," if j + 1 < len(s_items) else ""
                    sv = _plain(sv)
                    if sv and isinstance(sv[0], list):
                        rows = ",\n".join(f"      {_leaf(r)}" for r in sv)
                        out.append(f'      "{sk}": [\n{rows}\n      ]{sc}')
                    else:
                        out.append(f'      "{sk}": {_leaf(sv)}{sc}')
                out.append("    }" + ("," if s_i + 1 < len(v) else ""))
            out.append("  ]" + comma)
        elif isinstance(v, dict):
            out.append(f'  "{k}": {json.dumps(v, separators=(", ", ": "), sort_keys=False)}{comma}')
        else:
            out.append(f'  "{k}": {_leaf(v)}{comma}')
    out.append("}")
    text = "\n".join(out) + "\n"
    assert json.loads(text) == json.loads(json.dumps(
        {k: ([{a: _plain(b) for a, b in s.items()} for s in v] if k == "states" else _plain(v))
         for k, v in fixture.items()})), "pretty printer changed the data"
    return text


def write_fixtures(texts, check):
    """Writes each {path: text} that changed (atomically), or with `check` only reports; exits 1
    when `check` finds a fixture out of date."""
    changed = []
    for target, text in texts.items():
        old = target.read_text() if target.is_file() else None
        if old != text:
            changed.append(str(target.relative_to(REPO)))
        if not check and old != text:
            target.parent.mkdir(parents=True, exist_ok=True)
            tmp = target.with_suffix(".json.tmp")
            tmp.write_text(text)
            os.replace(tmp, target)
        print(f"{target.relative_to(REPO)}: {len(text.encode())} bytes"
              + (" (changed)" if old != text else " (unchanged)"))
    if check and changed:
        sys.exit(f"fixtures out of date: {changed}")


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--check", action="store_true",
                    help="do not write; exit 1 if any fixture file would change")
    args = ap.parse_args()

    missing = [m[1] for m in MODELS if not (REPO / m[1]).is_file()]
    if missing:
        sys.exit(f"missing model file(s): {missing}")

    texts = {}
    for name, rel_path, tool_frame, q_clip in MODELS:  # every check passes before any write
        fixture, worst_fd = build_fixture(rel_path, tool_frame, q_clip)
        texts[name] = dumps(fixture)
        print(f"{name}: {len(fixture['states'])} states, n = {len(fixture['joint_names'])}, "
              f"worst relative FD error of daba {worst_fd:.2e}")

    write_fixtures({REPO / OUT_DIR / f"{name}.json": text for name, text in texts.items()},
                   args.check)

if __name__ == "__main__":
    main()
