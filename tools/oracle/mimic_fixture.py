#!/usr/bin/env python3
"""Pinocchio's mimic model of a small gripper, as a JSON fixture for armgen's mimic joints.

Loads tests/fixtures/pinocchio/mimic_gripper.urdf with
`pinocchio.buildModelFromUrdf(path, mimic=True)` (mimic joints are coupled coordinates
q_m = multiplier * q_leader + offset, not degrees of freedom), draws seeded states and records
M, nle, G, rnea and the forward dynamics inv(M) (tau - nle) into
tests/fixtures/pinocchio/mimic_gripper.json.

Self-checks before anything is written: the mimic joints are JointModelMimic and the model
has one velocity per independent joint; M is symmetric positive definite;
rnea == M qdd + nle; and the mimic model equals the projection of the full model
(buildModelFromUrdf without mimic, every joint independent) by the constant coupling
Jacobian G: M == G^T M_full(G q + b) G, nle == G^T nle_full(G q + b, G qd).

CI never runs this script (see README.md beside it).

Usage (from the repository root, in the venv described in README.md):
    python tools/oracle/mimic_fixture.py           # (re)write the fixture
    python tools/oracle/mimic_fixture.py --check   # exit 1 if the file would change
"""

import argparse
import hashlib
import json
import platform
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pinocchio as pin

REPO = Path(__file__).resolve().parents[2]
GENERATOR = "tools/oracle/mimic_fixture.py"
URDF = "tests/fixtures/pinocchio/mimic_gripper.urdf"
OUT = "tests/fixtures/pinocchio/mimic_gripper.json"
SEED = 42
N_RANDOM = 6
TOL = 1e-12


def couplings(path):
    """URDF mimic joints: name -> (leader, multiplier, offset), read from the text."""
    out = {}
    for j in ET.parse(path).getroot().findall("joint"):
        m = j.find("mimic")
        if m is not None:
            out[j.get("name")] = (
                m.get("joint"),
                float(m.get("multiplier", "1")),
                float(m.get("offset", "0")),
            )
    return out


def projection(full, mimic_model, coupled):
    """G (full nv x nv) and b with q_full = G q + b; both models use 1-dof joints."""
    g = np.zeros((full.nv, mimic_model.nv))
    b = np.zeros(full.nq)
    for i in range(1, full.njoints):
        name = full.names[i]
        row = full.joints[i].idx_v
        if name in coupled:
            leader, k, off = coupled[name]
            g[row, mimic_model.joints[mimic_model.getJointId(leader)].idx_v] = k
            b[full.joints[i].idx_q] = off
        else:
            g[row, mimic_model.joints[mimic_model.getJointId(name)].idx_v] = 1.0
    return g, b


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--check", action="store_true")
    args = parser.parse_args()
    path = REPO / URDF
    coupled = couplings(path)
    model = pin.buildModelFromUrdf(str(path), mimic=True)
    full = pin.buildModelFromUrdf(str(path))
    data, full_data = model.createData(), full.createData()
    independent = [n for n in list(model.names)[1:] if n not in coupled]
    for n in coupled:
        assert model.joints[model.getJointId(n)].shortname() == "JointModelMimic", n
    assert model.nv == len(independent) and model.nq == len(independent)
    order = [model.joints[model.getJointId(n)].idx_v for n in independent]
    assert order == list(range(len(independent))), "q order is the independent joints' order"
    g, b = projection(full, model, coupled)
    rng = np.random.default_rng(SEED)
    lower, upper = model.lowerPositionLimit, model.upperPositionLimit
    states = []
    for s in range(N_RANDOM + 1):
        if s == 0:
            q = qd = qdd = tau = np.zeros(model.nv)
        else:
            q = rng.uniform(lower, upper)
            qd = rng.uniform(-2, 2, model.nv)
            qdd = rng.uniform(-2, 2, model.nv)
            tau = rng.uniform(-5, 5, model.nv)
        m = pin.crba(model, data, q)
        m = np.triu(m) + np.triu(m, 1).T
        nle = pin.nonLinearEffects(model, data, q, qd).copy()
        grav = pin.computeGeneralizedGravity(model, data, q).copy()
        rnea = pin.rnea(model, data, q, qd, qdd).copy()
        fd = np.linalg.solve(m, tau - nle)
        np.linalg.cholesky(m)
        assert np.abs(rnea - (m @ qdd + nle)).max() < TOL
        qf, vf = g @ q + b, g @ qd
        mf = pin.crba(full, full_data, qf)
        mf = np.triu(mf) + np.triu(mf, 1).T
        assert np.abs(g.T @ mf @ g - m).max() < TOL, "M is not the projection"
        nle_f = pin.nonLinearEffects(full, full_data, qf, vf)
        assert np.abs(g.T @ nle_f - nle).max() < TOL, "nle is not the projection"
        states.append({"q": q, "qd": qd, "qdd": qdd, "tau": tau, "M": m, "nle": nle,
                       "G": grav, "rnea": rnea, "fd": fd})
    fixture = {
        "model": URDF,
        "model_sha256": hashlib.sha256(path.read_bytes()).hexdigest(),
        "generator": GENERATOR,
        "versions": {"python": platform.python_version(), "pinocchio": pin.__version__,
                     "numpy": np.__version__},
        "seed": SEED,
        "joint_names": independent,
        "mimic": {n: {"joint": l, "multiplier": k, "offset": o} for n, (l, k, o) in coupled.items()},
        "notes": "buildModelFromUrdf(path, mimic=True); q, qd, qdd, tau of the independent joints "
                 "in joint_names order; M = crba (symmetrised from its upper triangle), nle = "
                 "nonLinearEffects, G = computeGeneralizedGravity, rnea, fd = solve(M, tau - nle). "
                 "States[0] is zero; then q uniform within the limits, qd and qdd in [-2, 2], tau "
                 "in [-5, 5]. Checked: M and nle equal G^T (full model) G.",
        "states": [{k: np.asarray(v).tolist() for k, v in s.items()} for s in states],
    }
    text = json.dumps(fixture, indent=1) + "\n"
    out = REPO / OUT
    if args.check:
        same = out.exists() and out.read_text() == text
        print("unchanged" if same else "would change")
        sys.exit(0 if same else 1)
    out.write_text(text)
    print(f"wrote {OUT}")


if __name__ == "__main__":
    main()
