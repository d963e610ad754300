#!/usr/bin/env python3
"""Independent-engine oracle: Pinocchio's joint-torque regressor as JSON fixtures.

For models/ur5.urdf and models/panda.urdf (fixed base, loaded and snapped exactly as
pinocchio_fixtures.py does) this records, at a zero state and seven seeded states (q, qd, qdd),
`pinocchio.computeJointTorqueRegressor` Y (n x 10n), each body's standard parameters
`model.inertias[i].toDynamicParameters()` (pi, 10 per joint), `rnea` (= Y pi) and, for chosen
friction and armature values, `tau_friction` (rnea with `model.armature` set, plus
fv qd + fc tanh(qd / 1e-3)) into tests/fixtures/pinocchio/regressor_<name>.json.

Nothing is written unless every self-check passes (see check_parameters and evaluate).
CI never runs this script; the Rust tests (tests/tests/it/regressor.rs) only read the JSON.
See README.md beside it.

Usage (from the repository root, in the venv described in README.md):
    python tools/oracle/regressor_fixtures.py           # (re)write the fixtures
    python tools/oracle/regressor_fixtures.py --check   # exit 1 if the files would change
"""

import argparse
import hashlib
import math
import platform
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pinocchio as pin

sys.path.insert(0, str(Path(__file__).resolve().parent))
from pinocchio_fixtures import (  # noqa: E402  (the same loading, checks, snapping and JSON)
    GRAVITY, Urdf, _floats, _hom, _rpy_matrix, check_close, check_model, dumps, snap_rotations,
    write_fixtures)

REPO = Path(__file__).resolve().parents[2]
GENERATOR = "tools/oracle/regressor_fixtures.py"
OUT_DIR = "tests/fixtures/pinocchio"
SEED = 24
N_RANDOM = 7
COULOMB_WIDTH = 1e-3  # armgen's smooth sign: fc tanh(qd / eps) (mechanics::COULOMB_WIDTH)
SLOW = 3e-3  # states[1]'s |qd| bound: tanh(qd / eps) far from saturation there

MODELS = [
    # (fixture name, URDF path, tool frame, q sampling clip), as in pinocchio_fixtures.py.
    ("ur5", "models/ur5.urdf", "tool0", math.pi),
    ("panda", "models/panda.urdf", "panda_hand_tcp", None),
]

TOL_PARAMS = 1e-12  # pi from our own URDF reading vs pinocchio's, relative to the largest
TOL_REGRESSOR = 1e-10  # Y pi vs rnea, relative to max(1, |rnea|)
PARAMETER_NAMES = ["m", "mx", "my", "mz", "ixx", "ixy", "iyy", "ixz", "iyz", "izz"]


# ---------------------------------------------------------------------------------------
# Our own standard parameters from the URDF text: the joint's child link plus every link
# behind fixed joints, in the child link's frame (the joint frame).


def inertials(path):
    """link name -> (mass, com (3), inertia about the com (3 x 3)), all in the link frame."""
    out = {}
    for link in ET.parse(path).getroot().findall("link"):
        el = link.find("inertial")
        if el is None:
            continue
        origin = el.find("origin")
        xyz = _floats(None if origin is None else origin.get("xyz"), [0, 0, 0])
        rot = _rpy_matrix(_floats(None if origin is None else origin.get("rpy"), [0, 0, 0]))
        i = {k: float(v) for k, v in el.find("inertia").attrib.items()}
        inertia = np.array([[i["ixx"], i["ixy"], i["ixz"]],
                            [i["ixy"], i["iyy"], i["iyz"]],
                            [i["ixz"], i["iyz"], i["izz"]]])
        out[link.get("name")] = (float(el.find("mass").get("value")), xyz,
                                 rot @ inertia @ rot.T)
    return out


def rigid_group(urdf, link):
    """(link, pose in `link`'s frame) for `link` and every link fixed to it from below."""
    group = [(link, np.eye(4))]
    for name, t in group:  # grows while iterating: a breadth-first walk over fixed joints
        for j in urdf.joints.values():
            if j["parent"] == name and j["type"] == "fixed":
                group.append((j["child"], t @ _hom(_rpy_matrix(j["rpy"]), j["xyz"])))
    return group


def standard_parameters(urdf, masses, joint):
    """The ten parameters of the body moved by `joint`, in Pinocchio's order."""
    m, first, about_origin = 0.0, np.zeros(3), np.zeros((3, 3))
    for name, t in rigid_group(urdf, urdf.joints[joint]["child"]):
        if name not in masses:
            continue
        mk, ck, ik = masses[name]
        c = t[:3, :3] @ ck + t[:3, 3]
        m += mk
        first += mk * c
        about_origin += t[:3, :3] @ ik @ t[:3, :3].T + mk * (c @ c * np.eye(3) - np.outer(c, c))
    i = about_origin
    return np.array([m, *first, i[0, 0], i[0, 1], i[1, 1], i[0, 2], i[1, 2], i[2, 2]])


def check_parameters(model, urdf, path):
    """Pinocchio's merged bodies against our own merge; returns pi (10 n) and the link names."""
    masses = inertials(path)
    pi, links = [], []
    for i, name in enumerate(list(model.names)[1:], start=1):
        ours = standard_parameters(urdf, masses, name)
        theirs = model.inertias[i].toDynamicParameters()
        check_close(f"{name}: standard parameters vs our merge of the URDF inertials", theirs,
                    ours, TOL_PARAMS * max(1.0, np.abs(ours).max()))
        pi.append(theirs)
        links.append(urdf.joints[name]["child"])
    return np.concatenate(pi), links


# ---------------------------------------------------------------------------------------
# One state.


def perturbed(model, rng):
    """A copy of `model` with every body's parameters scaled by factors in [0.7, 1.3]."""
    other = model.copy()
    for i in range(1, model.njoints):
        p = model.inertias[i].toDynamicParameters() * rng.uniform(0.7, 1.3, 10)
        other.inertias[i] = pin.Inertia.FromDynamicParameters(p)
    return other


def evaluate(model, pi, friction, q, qd, qdd, other):
    n = model.nv
    d = model.createData()
    y = np.array(pin.computeJointTorqueRegressor(model, d, q, qd, qdd), dtype=float)
    assert y.shape == (n, 10 * n)
    rnea = pin.rnea(model, model.createData(), q, qd, qdd).copy()
    check_close("Y pi == rnea", y @ pi, rnea, TOL_REGRESSOR, relative=True)
    # Y does not depend on the parameters: the same Y gives the rnea of another model.
    pi_other = np.concatenate([other.inertias[i].toDynamicParameters()
                               for i in range(1, model.njoints)])
    check_close("Y pi' == rnea of the perturbed model", y @ pi_other,
                pin.rnea(other, other.createData(), q, qd, qdd), TOL_REGRESSOR, relative=True)
    check_close("Y(q, 0, 0) pi == G", np.array(pin.computeJointTorqueRegressor(
        model, d, q, np.zeros(n), np.zeros(n))) @ pi,
        pin.computeGeneralizedGravity(model, model.createData(), q), TOL_REGRESSOR, relative=True)
    # Armature through Pinocchio's own rnea (it adds armature * qdd), friction as armgen has it.
    geared = model.copy()
    geared.armature = np.array(friction["ia"])
    tau_friction = pin.rnea(geared, geared.createData(), q, qd, qdd) \
        + np.array(friction["fv"]) * qd + np.array(friction["fc"]) * np.tanh(qd / COULOMB_WIDTH)
    check_close("armature: rnea(geared) - rnea == ia qdd", tau_friction - rnea
                - np.array(friction["fv"]) * qd
                - np.array(friction["fc"]) * np.tanh(qd / COULOMB_WIDTH),
                np.array(friction["ia"]) * qdd, TOL_REGRESSOR, relative=True)
    state = {"q": q, "qd": qd, "qdd": qdd, "regressor": y, "rnea": rnea,
             "tau_friction": tau_friction}
    for k, v in state.items():
        assert np.all(np.isfinite(v)), k
    return state


# ---------------------------------------------------------------------------------------


def friction_values(n):
    """Distinct, deterministic friction and armature values per joint (not the model's: the
    URDFs have none), so every column of the 13-per-joint regressor carries weight."""
    return {
        "fv": [round(0.1 + 0.05 * j, 4) for j in range(n)],
        "fc": [round(0.3 + 0.1 * j, 4) for j in range(n)],
        "ia": [round(0.01 * (j + 1), 4) for j in range(n)],
        "coulomb_width": COULOMB_WIDTH,
    }


def notes_text(model, urdf, links, q_clip):
    clip = "" if q_clip is None else f" clipped to [-{q_clip!r}, {q_clip!r}]"
    return (
        "Units: SI (rad, rad/s, rad/s^2, N m, kg, kg m, kg m^2). regressor: "
        "pinocchio.computeJointTorqueRegressor(q, qd, qdd), n x 10n, row-major (row i = joint i's "
        "torque, columns 10 j .. 10 j + 9 = body j's parameters); rows, bodies and vectors in "
        "joint_names order (pinocchio's, checked equal to the URDF's root-to-tool chain order). "
        "parameters: pi = model.inertias[j].toDynamicParameters() per body, concatenated: m, "
        "m c_x, m c_y, m c_z, I_xx, I_xy, I_yy, I_xz, I_yz, I_zz, with c the centre of mass and I "
        "the inertia about the joint frame's origin, in the joint frame, which in URDF is the "
        "frame of the joint's child link (links[j]); links behind fixed joints are merged into "
        "that body (checked to 1e-12 against the script's own merge of the URDF <inertial>s). "
        f"Fixed base; gravity (0, 0, -9.81) m/s^2 in the root link {urdf.root!r}; joint "
        "placement rotations snapped as in pinocchio_fixtures.py (entries within 1e-9 of 0/+-1; "
        "the inertias are Pinocchio's as parsed). rnea = pinocchio.rnea(q, qd, qdd) = Y pi "
        "(checked to 1e-10, and Y pi' = rnea for a model with perturbed parameters pi'). "
        "tau_friction = rnea of the model with armature = friction.ia, plus friction.fv * qd + "
        "friction.fc * tanh(qd / friction.coulomb_width): armgen's friction and armature. "
        "Pinocchio's regressor has no columns for them: with armgen's 13 parameters per joint "
        "(the ten, then fv, fc, ia), the extra columns of joint j are zero except in row j: qd_j, "
        "tanh(qd_j / coulomb_width), qdd_j. states[0]: q = qd = qdd = 0; states[1..]: "
        f"numpy.random.default_rng(seed), per state q uniform within the URDF joint limits{clip}, "
        f"then qd, then qdd; qd and qdd uniform in [-2, 2], except states[1]'s qd, uniform in "
        f"[-{SLOW!r}, {SLOW!r}] (tanh(qd / eps) not saturated)."
    )


def build_fixture(rel_path, tool_frame, q_clip):
    path = REPO / rel_path
    model = pin.buildModelFromUrdf(str(path))
    urdf = Urdf(path)
    facts = check_model(model, urdf, tool_frame)
    pi, links = check_parameters(model, urdf, path)
    snap_rotations(model)
    n = model.nv
    lower, upper = facts["lower"], facts["upper"]
    if q_clip is not None:
        lower, upper = np.clip(lower, -q_clip, q_clip), np.clip(upper, -q_clip, q_clip)
    friction = friction_values(n)
    rng = np.random.default_rng(SEED)
    inputs = [(np.zeros(n), np.zeros(n), np.zeros(n))]
    for k in range(N_RANDOM):
        q = rng.uniform(lower, upper)
        qd = rng.uniform(-SLOW, SLOW, n) if k == 0 else rng.uniform(-2.0, 2.0, n)
        inputs.append((q, qd, rng.uniform(-2.0, 2.0, n)))
    other = perturbed(model, np.random.default_rng(SEED + 1))
    states = [evaluate(model, pi, friction, q, qd, qdd, other) for q, qd, qdd in inputs]
    return {
        "model": rel_path,
        "model_sha256": hashlib.sha256(path.read_bytes()).hexdigest(),
        "generator": GENERATOR,
        "versions": {"python": platform.python_version(), "pinocchio": pin.__version__,
                     "numpy": np.__version__},
        "seed": SEED,
        "gravity": GRAVITY,
        "joint_names": list(model.names)[1:],
        "links": links,
        "parameter_names": PARAMETER_NAMES,
        "parameters": pi,
        "friction": friction,
        "notes": notes_text(model, urdf, links, q_clip),
        "states": states,
    }


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--check", action="store_true",
                    help="do not write; exit 1 if any fixture file would change")
    args = ap.parse_args()
    texts = {}
    for name, rel_path, tool_frame, q_clip in MODELS:  # every check passes before any write
        fixture = build_fixture(rel_path, tool_frame, q_clip)
        texts[name] = dumps(fixture)
        print(f"{name}: {len(fixture['states'])} states, n = {len(fixture['joint_names'])}")
    write_fixtures({REPO / OUT_DIR / f"regressor_{name}.json": text
                    for name, text in texts.items()}, args.check)

if __name__ == "__main__":
    main()
