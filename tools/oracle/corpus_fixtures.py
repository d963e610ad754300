#!/usr/bin/env python3
"""Checked-in URDF fixtures from example-robot-data and Pinocchio's numbers for them.

For each entry of FIXTURES this copies a URDF from the installed example-robot-data package
(pinned in requirements.txt) to tests/fixtures/urdf/<file>, stripped of the elements armgen
does not read (<visual>, <collision>, <transmission>, <gazebo>; every other byte verbatim, a
comment at the top saying so), and writes tests/fixtures/urdf/<name>.json: Pinocchio's M, nle,
G, inverse and forward dynamics at seeded states, with the import options the test passes to
`urdf::ImportOptions` (pin_reference.Reference says how each option is modelled on Pinocchio's
side). tests/tests/it/urdf_corpus.rs compares armgen with them.

Nothing is written unless every self-check passes: Pinocchio loads the stripped file exactly
as the original (every value equal to 1e-15 relative), and Reference.evaluate's identities.

Usage (from the repository root, in the venv of README.md):
    python tools/oracle/corpus_fixtures.py           # (re)write the fixtures
    python tools/oracle/corpus_fixtures.py --check   # exit 1 if any file would change
"""

import argparse
import hashlib
import importlib.metadata
import json
import os
import platform
import re
import sys
from pathlib import Path

import numpy as np
import pinocchio as pin

sys.path.insert(0, str(Path(__file__).resolve().parent))
from pin_reference import GRAVITY, Reference, relative_error  # noqa: E402
from pinocchio_fixtures import dumps  # noqa: E402  (the same deterministic JSON layout)
from urdf_corpus import robots_dir  # noqa: E402

REPO = Path(__file__).resolve().parents[2]
GENERATOR = "tools/oracle/corpus_fixtures.py"
OUT_DIR = "tests/fixtures/urdf"
SEED = 11
N_RANDOM = 4
STRIPPED = ("visual", "collision", "transmission", "gazebo")

# (fixture name, checked-in URDF file, upstream path under robots/, licence, import options,
#  links each of which some import warning must name, why the file is here)
FIXTURES = [
    ("xarm7", "xarm7.urdf", "xarm_description/urdf/xarm7.urdf", "BSD-3-Clause", {}, [],
     "a 7-joint arm with damping that armgen imports as it stands (the comparison's control)"),
    ("ur10", "ur10.urdf", "ur_description/urdf/ur10_robot.urdf", "BSD", {}, [],
     "written by xacro: declares xmlns:xacro on <robot> but has no xacro element or ${...}"),
    ("panda_hand_mimic", "panda_hand.urdf", "panda_description/urdf/panda.urdf", "Apache-2.0",
     {"mimic": "couple"}, [],
     "an arm with a parallel gripper: panda_finger_joint2 mimics panda_finger_joint1"),
    ("panda_hand_mimic_lock", "panda_hand.urdf", "panda_description/urdf/panda.urdf",
     "Apache-2.0", {"mimic": "lock"}, [],
     "the same file with --mimic lock: the mimic finger fixed at its offset"),
    ("baxter_left_arm", "baxter.urdf", "baxter_description/urdf/baxter.urdf", "BSD",
     {"root": "base", "tip": "left_hand_link", "lock": [("left_e0", 0.4)]}, [],
     "a two-armed robot (19 joints, a mimic finger in each gripper): the left arm from the base "
     "with left_e0 locked at 0.4 rad; the head, the right arm and both grippers locked at 0"),
    ("baxter_mimic", "baxter.urdf", "baxter_description/urdf/baxter.urdf", "BSD",
     {"mimic": "couple"}, [],
     "the whole tree with both grippers' mimic fingers coupled (multiplier -1)"),
    ("anymal_c", "anymal_c.urdf", "anymal_c_simple_description/urdf/anymal.urdf", "BSD-3-Clause",
     {}, ["depth_camera_front_camera", "depth_camera_rear_camera", "depth_camera_left_camera",
          "depth_camera_right_camera"],
     "sensor links whose inertia tensors break the triangle inequality (the four depth "
     "cameras), fixed to the base of a 12-joint quadruped"),
    ("allegro_hand", "allegro_right_hand.urdf",
     "allegro_hand_description/urdf/allegro_right_hand.urdf", "BSD",
     {}, ["link_3.0", "link_7.0", "link_11.0", "link_15.0"],
     "a 16-joint hand whose four moving fingertip links break the triangle inequality: used "
     "as written (and declares xmlns:xacro)"),
]


def strip(text, upstream, licence):
    """The URDF without STRIPPED elements (and the blank lines they leave), a header comment
    after the XML declaration; every other byte as in the upstream file."""
    for tag in STRIPPED:
        text = re.sub(rf"<{tag}\b[^>]*/>", "", text)
        text = re.sub(rf"<{tag}\b[^>]*>.*?</{tag}>", "", text, flags=re.S)
    lines = [l for l in text.split("\n") if l.strip()]
    header = (f"<!--\nFixture of tools/oracle/corpus_fixtures.py, from example-robot-data 6.0.0 "
              f"{upstream}\n(licence {licence}: tests/fixtures/urdf/LICENSES.md). Stripped to "
              f"what armgen reads: the\n{', '.join('<' + t + '>' for t in STRIPPED)} elements "
              "removed with the blank lines they left; every other\nline verbatim.\n-->")
    at = 1 if lines and lines[0].startswith("<?xml") else 0
    return "\n".join(lines[:at] + [header] + lines[at:]) + "\n"


def options_json(options):
    return {
        "tool": options.get("tool"),
        "strict": False,
        "mimic": options.get("mimic", "couple"),
        "root": options.get("root"),
        "tip": options.get("tip"),
        "lock": [[n, float(v)] for n, v in options.get("lock", [])],
    }


def notes(ref, options):
    coupled = (f"Coupled mimic joints (not degrees of freedom): {ref.coupled}; Pinocchio's "
               "model with every joint free, evaluated at q_full = J q + offset and projected "
               "(M = J^T M J, forces J^T), checked equal to Pinocchio's mimic model where that "
               "loads; their damping carried to the leader as b + r^2 b_m, their Coulomb friction as "
               "J^T (f tanh(J qd / eps)). "
               if ref.coupled else "")
    locked = (f"Locked joints (buildReducedModel at these values): {ref.locked}. "
              if ref.locked else "")
    return (
        "Units: SI. Matrices are row-major lists of rows; vectors, rows and columns are in "
        "joint_names order (Pinocchio's v order; compare by name). Gravity (0, 0, -9.81) in the "
        "root link's frame; fixed base. " + coupled + locked +
        "damping: the URDF's <dynamics damping> per degree of freedom (armgen's joint friction); "
        "coulomb: the URDF's <dynamics friction> per degree of freedom (armgen's joint coulomb), "
        "a torque f tanh(qd / eps), eps = 1e-3 rad/s (armgen's smooth sign). friction = damping "
        "* qd + coulomb * tanh(qd / eps). M = crba (symmetrised); nle = nonLinearEffects = C qd "
        "+ G (no friction); G = computeGeneralizedGravity; h = nle + friction (armgen's "
        "nonlinear_effects); rnea = M qdd + h (pin.rnea + friction); aba = inv(M) (tau - h) "
        "(pin.aba at tau - friction; a solve with M where mimic joints are coupled); daba_dq, "
        "daba_dqd, daba_dtau (without coupled joints) = computeABADerivatives at tau - damping "
        "* qd (no Coulomb friction, as armgen's aba_derivatives): ddq_dq, ddq_dv - Minv "
        "diag(damping), Minv. The URDF "
        "numbers as Pinocchio "
        f"reads them (no rotation snapping). states[0] is all zero; then {N_RANDOM} states from "
        "numpy.random.default_rng(seed), per state q, qd, qdd, tau: q uniform within the joint "
        "limits ([-pi, pi] where there are none or wider ones), qd, qdd in [-2, 2], tau in "
        "[-5, 5]. import: the urdf::ImportOptions the test passes. expect_warnings: links each "
        "of which at least one import warning names.")


def build(name, file, upstream, licence, options, warn, why, robots):
    src = robots / upstream
    text = strip(src.read_text(), upstream, licence)
    rel = f"{OUT_DIR}/{file}"
    tmp = REPO / (rel + ".tmp")
    tmp.parent.mkdir(parents=True, exist_ok=True)
    tmp.write_text(text)
    try:
        ref = Reference(tmp, options)
        orig = Reference(src, options)
    finally:
        tmp.unlink()
    assert ref.names == orig.names and np.array_equal(ref.damping, orig.damping)
    states = []
    for q, qd, qdd, tau in ref.states(SEED, N_RANDOM):
        v = ref.evaluate(q, qd, qdd, tau)
        w = orig.evaluate(q, qd, qdd, tau)
        for k in v:
            assert relative_error(v[k], w[k]) <= 1e-15, f"{name}: stripped file differs in {k}"
        states.append({"q": q, "qd": qd, "qdd": qdd, "tau": tau, **v})
    fixture = {
        "model": rel,
        "model_sha256": hashlib.sha256(text.encode()).hexdigest(),
        "upstream": f"example-robot-data 6.0.0 robots/{upstream}",
        "upstream_sha256": hashlib.sha256(src.read_bytes()).hexdigest(),
        "licence": licence,
        "why": why,
        "generator": GENERATOR,
        "versions": {
            "python": platform.python_version(),
            "pinocchio": pin.__version__,
            "numpy": np.__version__,
            "example-robot-data": importlib.metadata.version("example-robot-data"),
        },
        "import": options_json(options),
        "expect_warnings": warn,
        "seed": SEED,
        "gravity": GRAVITY,
        "joint_names": ref.names,
        "damping": ref.damping,
        "coulomb": ref.full_coulomb if not ref.coupled else None,
        "coupled": ref.coupled,
        "locked": ref.locked,
        "notes": notes(ref, options),
        "states": states,
    }
    return rel, text, dumps(fixture)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--check", action="store_true", help="exit 1 if any file would change")
    args = ap.parse_args()
    robots, _ = robots_dir()
    outputs = {}
    for name, file, upstream, licence, options, warn, why in FIXTURES:
        rel, urdf, js = build(name, file, upstream, licence, options, warn, why, robots)
        assert outputs.get(rel, urdf) == urdf
        outputs[rel] = urdf
        outputs[f"{OUT_DIR}/{name}.json"] = js
        print(f"{name}: {len(json.loads(js)['joint_names'])} DOF from {upstream}")
    changed = []
    for rel, text in outputs.items():
        target = REPO / rel
        old = target.read_text() if target.is_file() else None
        if old != text:
            changed.append(rel)
            if not args.check:
                target.parent.mkdir(parents=True, exist_ok=True)
                tmp = target.with_suffix(target.suffix + ".tmp")
                tmp.write_text(text)
                os.replace(tmp, target)
        state = " (changed)" if old != text else " (unchanged)"
        print(f"{rel}: {len(text.encode())} bytes{state}")
    if args.check and changed:
        sys.exit(f"fixtures out of date: {changed}")


if __name__ == "__main__":
    main()
