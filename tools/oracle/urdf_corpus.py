#!/usr/bin/env python3
"""Every URDF of example-robot-data through armgen, against Pinocchio: a results table.

For each URDF file of the example-robot-data package (PyPI, pinned in requirements.txt) and
for each selection case in CASES, this runs the release `armgen` binary

    armgen import FILE --out X.ron [options]     (timed)
    armgen check X.ron                           (timed; gives armgen's joint names, q order)
    armgen eval X.ron --q .. --qd .. --qdd .. --tau .. --json     (per state)

and loads the same file in Pinocchio with the same options (pin_reference.Reference: fixed
base; mimic joints as Pinocchio's mimic model; sub-chains and locked joints by
buildReducedModel), then compares at seeded states, joint by joint name:

    M     mass_matrix                 vs crba
    nle   coriolis + gravity          vs nonLinearEffects (C qd + G)
    G     gravity                     vs computeGeneralizedGravity
    ID    inverse_dynamics            vs rnea + b qd          (b: the URDF's damping)
    FD    forward_dynamics            vs aba(q, qd, tau - b qd)

The error of each is max |armgen - pinocchio| / max(1, max |pinocchio|) over the entries of one
function at one state; a file matches when the worst of them over every function and state is
at most 1e-9. Forward dynamics that misses by that measure is judged by its backward error
instead, |M (qdd - qdd_pin)| / max(1, |M| |qdd|) with Pinocchio's M: where M is ill-conditioned
(iCub's cond(M) 1e7) rounding in either engine's solve is amplified by up to cond(M), and the
backward error is what a solver can be held to (the note says both). The table (markdown) says per file: imported and matching, mismatch (the worst
error, its function and state), refused by armgen (its first error line), eval refused (armgen
refuses a state; where only the forward dynamics is refused, M being singular there, the rest is
compared and the refusal noted with cond(M)), or not compared
(Pinocchio refuses the file or fails a self-check); the time of import + check; armgen's warning count.

CI does not run this script (it needs Python, Pinocchio and the downloaded package). From the
repository root, in the venv of README.md:

    cargo build --release --features cli --bin armgen
    python tools/oracle/urdf_corpus.py                 # writes tools/oracle/corpus-results.md
    python tools/oracle/urdf_corpus.py --only talos    # a subset, printed only
"""

import argparse
import datetime
import importlib.metadata
import json
import os
import platform
import re
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import pinocchio as pin

sys.path.insert(0, str(Path(__file__).resolve().parent))
from pin_reference import Reference, options_text, relative_error  # noqa: E402

REPO = Path(__file__).resolve().parents[2]
TOL = 1e-9
SEED = 7
N_RANDOM = 4
BUDGET_S = 2.0  # the issue's limit for import + check of one file

# Selection cases beyond the whole-file imports: (file relative to robots/, options).
CASES = [
    ("talos_data/robots/talos_full_v2.urdf",
     {"root": "base_link", "tip": "arm_left_7_link", "lock": [("torso_1_joint", 0.3)]}),
    ("talos_data/robots/talos_full_v2.urdf", {"root": "torso_2_link", "tip": "arm_right_7_link"}),
    ("tiago_description/robots/tiago.urdf", {"root": "torso_lift_link", "tip": "arm_7_link"}),
    ("panda_description/urdf/panda.urdf", {"mimic": "lock"}),
    ("panda_description/urdf/panda.urdf", {"root": "panda_link0", "tip": "panda_leftfinger"}),
    ("baxter_description/urdf/baxter.urdf",
     {"root": "base", "tip": "left_hand_link", "lock": [("left_e0", 0.4)]}),
]


def robots_dir():
    """The robots directory of the installed example-robot-data (a cmeel package: it installs
    under site-packages/cmeel.prefix/share/example-robot-data/robots)."""
    dist = importlib.metadata.distribution("example-robot-data")
    path = Path(dist.locate_file("cmeel.prefix/share/example-robot-data/robots"))
    if not path.is_dir():
        sys.exit(f"example-robot-data is installed but {path} is missing")
    return path, dist.version


def armgen_flags(options):
    flags = []
    for key in ("tool", "root", "tip"):
        if options.get(key):
            flags += [f"--{key}", options[key]]
    if options.get("lock"):
        flags += ["--lock", ",".join(f"{n}={v!r}" for n, v in options["lock"])]
    if options.get("mimic", "couple") != "couple":
        flags += ["--mimic", options["mimic"]]
    return flags


def run(cmd):
    t = time.perf_counter()
    p = subprocess.run(cmd, capture_output=True, text=True)
    return p, time.perf_counter() - t


def first_error(stderr, robots):
    lines = [l for l in stderr.splitlines() if l.strip()]
    errs = [l for l in lines if l.startswith("error")] or lines or ["(no message)"]
    more = len([l for l in lines if l.startswith("error")]) - 1
    text = errs[0].replace(str(robots) + "/", "").strip()
    text = text if len(text) <= 170 else text[:167] + "..."
    return text + (f" (+{more} more)" if more > 0 else "")


def armgen_joints(check_stdout):
    """armgen's degrees of freedom in q order, from `check`'s `  q1 name Kind parent -> child`."""
    return [m.group(1) for m in re.finditer(r"^\s+q\d+\s+(\S+)\s", check_stdout, re.M)]


def fmt_vec(v):
    return ",".join(repr(float(x)) for x in v)


def compare(armgen, ron, ref, names):
    """Worst relative error over functions and states: (error, function, state, notes); or
    (None, why, state). Where armgen refuses the forward dynamics at a state (a guard: M
    singular there), the other functions are compared and the refusal noted."""
    try:
        perm = [ref.names.index(n) for n in names]  # armgen index -> pinocchio index
    except ValueError:
        return None, f"joints differ: armgen {names} vs pinocchio {ref.names}", None
    worst = (0.0, "", 0)
    notes = []
    for s, (q, qd, qdd, tau) in enumerate(ref.states(SEED, N_RANDOM)):
        want = ref.evaluate(q, qd, qdd, tau)
        cmd = [armgen, "eval", ron, "--q", fmt_vec(q[perm]), "--qd", fmt_vec(qd[perm]),
               "--qdd", fmt_vec(qdd[perm]), "--json"]
        p, _ = run(cmd + ["--tau", fmt_vec(tau[perm])])
        if p.returncode != 0:
            why = first_error(p.stderr, Path(ron).parent)
            p, _ = run(cmd)
            if p.returncode != 0 or "forward_dynamics" not in why:
                return None, f"eval refused state {s}{cond_note(want['M'])}: {why}", s
            notes.append(f"forward dynamics refused at state {s}{cond_note(want['M'])}")
        got = json.loads(p.stdout)
        ix = np.ix_(perm, perm)
        pairs = [
            ("M", got["mass_matrix"], want["M"][ix]),
            ("nle", np.array(got["coriolis"]) + np.array(got["gravity"]), want["nle"][perm]),
            ("G", got["gravity"], want["G"][perm]),
            ("ID", got["inverse_dynamics"], want["rnea"][perm]),
            ("FD", got.get("forward_dynamics"), want["aba"][perm]),
        ]
        for what, a, b in pairs:
            if a is None:
                continue
            e = relative_error(np.array(a), b)
            if what == "FD" and e > TOL:
                # An ill-conditioned M amplifies rounding in either engine's solve by up to
                # cond(M): judge the solve by its backward error in Pinocchio's own dynamics.
                back = backward_error(np.array(a), want["M"][ix], want["aba"][perm])
                notes.append(f"FD at state {s}: forward error {e:.1e}{cond_note(want['M'])}, "
                             f"backward error {back:.1e}")
                e = back
            if e > worst[0] or not np.isfinite(e):
                worst = (e, what, f"{s}" + cond_note(want["M"]))
    return worst + ("; ".join(notes),)


def backward_error(qdd, m, qdd_pin):
    """How far armgen's accelerations are from solving Pinocchio's equations of motion:
    |M (qdd - qdd_pin)| / max(1, |M| |qdd|) (max norms), since M qdd_pin + nle = tau - friction."""
    r = m @ (qdd - qdd_pin)
    scale = max(1.0, np.abs(m).sum(axis=1).max() * np.abs(qdd).max())
    return float(np.abs(r).max() / scale)


def cond_note(m):
    """cond(M) when it is large enough to explain a forward-dynamics error (M nearly singular)."""
    cond = float(np.linalg.cond(m))
    return f", cond(M) {cond:.0e}" if cond > 1e6 else ""


def one(armgen, robots, rel, options, tmp):
    path = robots / rel
    row = {"file": rel, "options": options_text(options), "dof": "", "error": "", "time": ""}
    ron = str(Path(tmp) / (re.sub(r"\W", "_", rel + row["options"]) + ".ron"))
    p, t_import = run([armgen, "import", str(path), "--out", ron] + armgen_flags(options))
    row["warnings"] = len([l for l in p.stderr.splitlines() if l.startswith("warning")])
    try:
        ref = Reference(path, options)
        ref_error = None
    except Exception as e:  # noqa: BLE001 - any refusal is a table row
        ref, ref_error = None, str(e).replace(str(robots) + "/", "").splitlines()[0][:150]
    if p.returncode != 0:
        row["time"] = f"{t_import:.2f}"
        row["result"] = "refused"
        row["reason"] = first_error(p.stderr, robots)
        if ref_error:
            row["reason"] += f"; Pinocchio refuses too: {ref_error}"
        return row
    c, t_check = run([armgen, "check", ron])
    row["time"] = f"{t_import + t_check:.2f}"
    if c.returncode != 0:
        row["result"] = "refused"
        row["reason"] = "check: " + first_error(c.stderr, robots)
        return row
    names = armgen_joints(c.stdout)
    row["dof"] = str(len(names))
    if ref is None:
        row["result"] = "not compared"
        row["reason"] = f"Pinocchio: {ref_error}"
        return row
    try:
        worst = compare(armgen, ron, ref, names)
    except AssertionError as e:  # a self-check of pin_reference: Pinocchio's numbers not trusted
        row["result"] = "not compared"
        row["reason"] = f"Pinocchio: {e}"
        return row
    if worst[0] is None:
        row["result"] = "eval refused" if worst[1].startswith("eval") else "mismatch"
        row["reason"] = worst[1]
        return row
    e, what, s, notes = worst
    row["error"] = f"{e:.1e} ({what}, state {s})" if what else "0"
    row["result"] = "match" if e <= TOL else "mismatch"
    row["reason"] = notes
    return row


def stamp(erd_version):
    commit = subprocess.run(["git", "-C", str(REPO), "rev-parse", "--short", "HEAD"],
                            capture_output=True, text=True).stdout.strip()
    dirty = subprocess.run(["git", "-C", str(REPO), "status", "--porcelain", "--", "codegen"],
                           capture_output=True, text=True).stdout.strip()
    return (f"{datetime.datetime.now(datetime.timezone.utc):%Y-%m-%d %H:%M} UTC, armgen at "
            f"{commit}{' (codegen/ modified)' if dirty else ''}, example-robot-data "
            f"{erd_version}, pin {pin.__version__}, numpy {np.__version__}, Python "
            f"{platform.python_version()}")


def table(rows, header):
    n = len(rows)
    match = sum(r["result"] == "match" for r in rows)
    files = [r for r in rows if not r["options"]]
    fmatch = sum(r["result"] == "match" for r in files)
    slow = [r["file"] for r in rows if r["time"] and float(r["time"]) > BUDGET_S]
    out = [
        "# example-robot-data through armgen, against Pinocchio",
        "",
        f"Written by `tools/oracle/urdf_corpus.py`: {header}.",
        "",
        f"**{fmatch} of {len(files)} files imported and match Pinocchio** to {TOL:g} relative "
        f"on every function at every state; {match} of {n} rows with the selection cases. "
        f"Import + check over {BUDGET_S:g} s: {', '.join(slow) if slow else 'none'}.",
        "",
        f"States: q = qd = qdd = tau = 0, then {N_RANDOM} from numpy default_rng({SEED}) (q "
        "uniform within the joint limits, [-pi, pi] where a revolute joint has none or wider "
        "ones; qd, qdd in [-2, 2]; tau in [-5, 5]). Error: max |armgen - Pinocchio| / max(1, max "
        "|Pinocchio|) per function (M, nle = C qd + G, G, ID = inverse dynamics, FD = forward "
        "dynamics) and state, the URDF's damping b and friction f on both sides (armgen: friction "
        "b and coulomb f, tau = M qdd + C qd + G + b qd + f tanh(qd / 1e-3); Pinocchio: rnea + "
        "the same friction, aba(tau - friction)). Time: wall-clock "
        "seconds of `armgen import` + `armgen check` of the result.",
        "",
        "| file | options | result | DOF | worst error | import + check (s) | warnings | reason |",
        "| --- | --- | --- | --- | --- | --- | --- | --- |",
    ]
    for r in rows:
        reason = r.get("reason", "").replace("|", "\\|")
        out.append(f"| `{r['file']}` | {r['options']} | {r['result']} | {r['dof']} | "
                   f"{r['error']} | {r['time']} | {r.get('warnings', 0)} | {reason} |")
    return "\n".join(out) + "\n"


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--armgen", default=str(REPO / "target/release/armgen"))
    ap.add_argument("--out", default=str(REPO / "tools/oracle/corpus-results.md"))
    ap.add_argument("--only", help="only files whose path contains this; print, do not write")
    args = ap.parse_args()
    if not os.access(args.armgen, os.X_OK):
        sys.exit(f"{args.armgen}: build it with "
                 "`cargo build --release --features cli --bin armgen`")
    robots, version = robots_dir()
    jobs = [(str(p.relative_to(robots)), {}) for p in sorted(robots.rglob("*.urdf"))]
    jobs += CASES
    if args.only:
        jobs = [j for j in jobs if args.only in j[0]]
    header = stamp(version)  # before the run: the commit the binary was built from, presumably
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for rel, options in jobs:
            row = one(args.armgen, robots, rel, options, tmp)
            rows.append(row)
            print(f"{row['result']:12} {rel} {row['options']} {row['error']} {row['time']}s "
                  f"{row.get('reason', '')}", flush=True)
    text = table(rows, header)
    if args.only:
        print(text)
    else:
        Path(args.out).write_text(text)
        print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
