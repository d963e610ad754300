#!/usr/bin/env python3
"""armgen's mimic joints against Pinocchio's mimic model on real URDF files (not run by CI).

For every URDF with a `<mimic>` element under DIR (e.g. example-robot-data's `robots/`), this
copies the file to a temporary directory with the `xmlns:xacro` declaration removed (files that
xacro wrote keep it; armgen refuses it until its xacro detection looks for actual use), runs
`armgen check` on the copy, and for the files armgen accepts compares `armgen eval --json`'s M
and G with `pinocchio.buildModelFromUrdf(path, mimic=True)` at seeded states (joints matched by
name; where the mimic model refuses a file, against the projection Gᵀ M_full G of the full
model). Prints one line per file: refused (armgen's first message) or the worst relative
difference ‖ΔM‖/‖M‖ and ‖ΔG‖/max(‖G‖, 1) (Frobenius / Euclidean norms).

Usage: python tools/oracle/mimic_corpus.py DIR [--armgen target/release/armgen] [--states 4]
"""

import argparse
import json
import re
import subprocess
import tempfile
from pathlib import Path

import numpy as np
import pinocchio as pin


def armgen_joints(armgen, path):
    """(ok, independent joint names in q order, or the first error line)."""
    run = subprocess.run([armgen, "check", str(path)], capture_output=True, text=True)
    if run.returncode != 0:
        lines = [l for l in run.stderr.splitlines() if l.strip()]
        return False, lines[0] if lines else f"exit {run.returncode}"
    return True, re.findall(r"^  q\d+ (\S+)", run.stdout, re.M)


def pin_configuration(model, angles):
    """Pinocchio's q for joint values by name (continuous joints take cos, sin)."""
    q = pin.neutral(model)
    for i in range(1, model.njoints):
        j = model.joints[i]
        name = model.names[i]
        if j.nq == 0 or name not in angles:
            continue
        a = angles[name]
        if j.nq == 2:
            q[j.idx_q: j.idx_q + 2] = [np.cos(a), np.sin(a)]
        else:
            q[j.idx_q] = a
    return q


def compare(armgen, path, names, states, rng):
    try:
        model = pin.buildModelFromUrdf(str(path), mimic=True)
    except ValueError as e:
        return projected(armgen, path, names, states, rng, e)

    data = model.createData()
    index = {model.names[i]: model.joints[i].idx_v for i in range(1, model.njoints)
             if model.joints[i].nv == 1}
    missing = [n for n in names if n not in index]
    if missing or len(names) != model.nv:
        return f"joint sets differ (armgen {len(names)}, pinocchio nv {model.nv}, missing {missing[:3]})"
    perm = [index[n] for n in names]
    worst_m = worst_g = 0.0
    for s in range(states):
        angles = rng.uniform(-1.0, 1.0, len(names)) * (0 if s == 0 else 1)
        q = pin_configuration(model, dict(zip(names, angles)))
        m = pin.crba(model, data, q)
        m = np.triu(m) + np.triu(m, 1).T
        g = pin.computeGeneralizedGravity(model, data, q)
        run = subprocess.run([armgen, "eval", str(path), "--json", "--q",
                              ",".join(repr(float(a)) for a in angles)],
                             capture_output=True, text=True, check=True)
        out = json.loads(run.stdout)
        ma, ga = np.array(out["mass_matrix"]), np.array(out["gravity"])
        mp, gp = m[np.ix_(perm, perm)], g[perm]
        worst_m = max(worst_m, np.linalg.norm(ma - mp) / np.linalg.norm(mp))
        worst_g = max(worst_g, np.linalg.norm(ga - gp) / max(np.linalg.norm(gp), 1.0))
    return f"M {worst_m:.1e}  G {worst_g:.1e}  ({len(names)} DOF)"


def couplings(path):
    """URDF mimic joints of moving joints: name -> (leader, multiplier, offset)."""
    import xml.etree.ElementTree as ET
    out = {}
    for j in ET.parse(path).getroot().iter("joint"):
        m = j.find("mimic")
        if m is not None and j.get("type") != "fixed":
            out[j.get("name")] = (m.get("joint"), float(m.get("multiplier", "1")),
                                  float(m.get("offset", "0")))
    return out


def projected(armgen, path, names, states, rng, why):
    """Where Pinocchio's mimic model refuses the file: Gᵀ M_full(G q + b) G of its full model
    (every joint independent), the projection its mimic model equals where it loads (checked by
    mimic_fixture.py)."""
    full = pin.buildModelFromUrdf(str(path))
    data = full.createData()
    coupled = couplings(path)
    index = {full.names[i]: full.joints[i].idx_v for i in range(1, full.njoints)}
    g = np.zeros((full.nv, len(names)))
    col = {n: k for k, n in enumerate(names)}
    for name, row in index.items():
        if name in coupled:
            g[row, col[coupled[name][0]]] = coupled[name][1]
        else:
            g[row, col[name]] = 1.0
    worst_m = worst_g = 0.0
    for s in range(states):
        angles = rng.uniform(-1.0, 1.0, len(names)) * (0 if s == 0 else 1)
        values = dict(zip(names, angles))
        for name, (leader, k, off) in coupled.items():
            values[name] = k * values[leader] + off
        q = pin_configuration(full, values)
        m = pin.crba(full, data, q)
        m = np.triu(m) + np.triu(m, 1).T
        mp = g.T @ m @ g
        gp = g.T @ pin.computeGeneralizedGravity(full, data, q)
        run = subprocess.run([armgen, "eval", str(path), "--json", "--q",
                              ",".join(repr(float(a)) for a in angles)],
                             capture_output=True, text=True, check=True)
        out = json.loads(run.stdout)
        ma, ga = np.array(out["mass_matrix"]), np.array(out["gravity"])
        worst_m = max(worst_m, np.linalg.norm(ma - mp) / np.linalg.norm(mp))
        worst_g = max(worst_g, np.linalg.norm(ga - gp) / max(np.linalg.norm(gp), 1.0))
    return (f"M {worst_m:.1e}  G {worst_g:.1e}  ({len(names)} DOF; against the G-projection of "
            f"pinocchio's full model: its mimic model refuses the file: {why})")


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("dir")
    parser.add_argument("--armgen", default="target/release/armgen")
    parser.add_argument("--states", type=int, default=4)
    args = parser.parse_args()
    rng = np.random.default_rng(7)
    tmp = Path(tempfile.mkdtemp(prefix="mimic_corpus_"))
    for path in sorted(Path(args.dir).rglob("*.urdf")):
        text = path.read_text()
        if "<mimic" not in text:
            continue
        copy = tmp / path.name
        copy.write_text(re.sub(r'\s+xmlns:xacro="[^"]*"', "", text))
        ok, info = armgen_joints(args.armgen, copy)
        rel = path.relative_to(args.dir)
        if not ok:
            print(f"{rel}: refused: {info}")
            continue
        print(f"{rel}: {compare(args.armgen, copy, info, args.states, rng)}")


if __name__ == "__main__":
    main()
