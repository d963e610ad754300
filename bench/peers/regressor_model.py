#!/usr/bin/env python3
"""Pinocchio's side of bench/peers/regressor_ops.sh (run in the peers' venv, which has pin).

  regressor_model.py export URDF MODEL.txt STATE.txt [--as-read]
      Loads URDF with pinocchio.buildModelFromUrdf (fixed base) and writes the model file read
      by regressor_casadi.cpp (see its read_model: a gravity line, then per joint its name,
      type, parent joint, placement in the parent joint's frame, axis and the body's ten
      dynamic parameters) and a seeded state (q, qd, qdd: 3n numbers). Unless --as-read, every
      joint placement rotation entry within 1e-9 of 0/+-1 is snapped first, as armgen's model
      loader does (model::ROTATION_SNAP): the UR5 writes pi/2 as 1.57079632679, and without
      snapping the 5e-12 residues (6e-17 for the Panda's cos(pi/2)) stay in the symbolic
      expressions as live terms.
  regressor_model.py check URDF AT_STATE.txt STATE.txt [--as-read]
      Compares the generated function's values at the state (written by regressor_casadi)
      with pinocchio.computeJointTorqueRegressor in double: exit 1 unless they agree to 1e-12
      relative to the largest entry.
"""
import sys

import numpy as np
import pinocchio as pin

SNAP = 1e-9
TYPES = {"JointModelRX": "RX", "JointModelRY": "RY", "JointModelRZ": "RZ",
         "JointModelRevoluteUnaligned": "RU", "JointModelPX": "PX", "JointModelPY": "PY",
         "JointModelPZ": "PZ", "JointModelPrismaticUnaligned": "PU"}


def load(urdf, as_read):
    model = pin.buildModelFromUrdf(urdf)
    if not as_read:
        for i in range(1, model.njoints):
            r = np.array(model.jointPlacements[i].rotation)
            for target in (0.0, 1.0, -1.0):
                r[np.abs(r - target) < SNAP] = target
            model.jointPlacements[i] = pin.SE3(r, model.jointPlacements[i].translation)
    if model.nq != model.nv:
        sys.exit(f"{urdf}: nq != nv (a joint type the generator does not read)")
    return model


def axis_of(joint, kind):
    fixed = {"X": (1.0, 0.0, 0.0), "Y": (0.0, 1.0, 0.0), "Z": (0.0, 0.0, 1.0)}
    return fixed[kind[1]] if kind[1] in fixed else tuple(float(a) for a in joint.extract().axis)


def export(model, out):
    g = model.gravity.linear
    lines = ["gravity " + " ".join(repr(float(v)) for v in g)]
    for i in range(1, model.njoints):
        joint = model.joints[i]
        kind = TYPES.get(joint.shortname())
        if kind is None:
            sys.exit(f"joint {model.names[i]}: type {joint.shortname()} not handled")
        pl = model.jointPlacements[i]
        numbers = [*pl.translation, *pl.rotation.reshape(-1), *axis_of(joint, kind),
                   *model.inertias[i].toDynamicParameters()]
        lines.append(f"joint {model.names[i]} {kind} {model.parents[i]} "
                     + " ".join(repr(float(v)) for v in numbers))
    with open(out, "w") as f:
        f.write("\n".join(lines) + "\n")


def state(model):
    rng = np.random.default_rng(24)
    return [rng.uniform(-1.5, 1.5, model.nv), rng.uniform(-2, 2, model.nv),
            rng.uniform(-2, 2, model.nv)]


def main():
    if len(sys.argv) not in (5, 6) or sys.argv[1] not in ("export", "check"):
        sys.exit(__doc__)
    command, urdf, path, state_path = sys.argv[1:5]
    model = load(urdf, "--as-read" in sys.argv[5:])
    q, qd, qdd = state(model)
    if command == "export":
        export(model, path)
        np.savetxt(state_path, np.concatenate([q, qd, qdd])[None], fmt="%.17g")
        return
    got = np.loadtxt(path, ndmin=2)
    want = pin.computeJointTorqueRegressor(model, model.createData(), q, qd, qdd)
    err = np.abs(got - want).max() / max(1.0, np.abs(want).max())
    print(f"{urdf}: generated regressor vs pinocchio (double) at a seeded state: {err:.1e}")
    if got.shape != want.shape or not err <= 1e-12:
        sys.exit(1)


if __name__ == "__main__":
    main()
