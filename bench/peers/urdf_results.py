#!/usr/bin/env python3
"""Tables of bench/peers/run_urdf.sh: ns/call (median over rounds of the harness median, and
the spread over rounds) and total ops per function, armgen vs casadi and pinocchio-casadi,
with armgen / the faster peer, two ways: the ratio of those medians, and the paired ratio
(in each round, armgen's fastest repeat over the faster peer's fastest repeat, taken seconds
apart; the median over rounds), which cancels the machine's drift between rounds.
Usage: urdf_results.py BUILD_DIR PEERS_DIR"""
import glob, json, os, statistics, subprocess, sys

build, peers = sys.argv[1], sys.argv[2]
times = {}  # (model, fn, tool) -> [ns_median per round]
fastest = {}  # (model, fn, tool) -> {round: ns_min}
for path in glob.glob(os.path.join(build, "rounds_urdf", "*.tsv")):
    rnd = os.path.basename(path).split("_")[0]
    for line in open(path):
        f = line.split("\t")
        if len(f) < 9 or f[0] == "tool":
            continue
        tool = {"armgen": "armgen", "casadi": "casadi", "pinocchio-casadi": "pincasadi"}.get(f[0], f[0])
        times.setdefault((f[1], f[2], tool), []).append(float(f[5]))
        fastest.setdefault((f[1], f[2], tool), {})[rnd] = float(f[6])

def paired(model, fn):
    a = fastest.get((model, fn, "armgen"), {})
    ratios = []
    for rnd, t in a.items():
        peers = [fastest[(model, fn, p)][rnd] for p in ("casadi", "pincasadi")
                 if rnd in fastest.get((model, fn, p), {})]
        if peers:
            ratios.append(t / min(peers))
    return (statistics.median(ratios), min(ratios), max(ratios)) if ratios else None

def ops(model, tool, fn):
    if tool == "armgen":
        j = json.load(open(os.path.join(build, f"opcount_armgen_{model}.json")))
        name = {"M": "mass_matrix", "G": "gravity", "Cqd": "coriolis", "nle": "nonlinear_effects",
                "ID": "inverse_dynamics", "FD": "forward_dynamics", "FD_jac": "linearize"}[fn]
        for k, v in j["functions"].items():
            if k.endswith("_" + name):
                return v["total"]
        return None
    files = glob.glob(os.path.join(build, f"{tool}_{model}_{fn}.c"))
    if not files:
        return None
    out = subprocess.run(["python3", os.path.join(peers, "opcount.py"), files[0], "--json"],
                         capture_output=True, text=True).stdout
    try:
        return json.loads(out)["total"]["total"]  # the whole generated file
    except Exception:
        return None

fns = ["M", "G", "Cqd", "nle", "ID", "FD", "FD_jac"]
print("| model | fn | armgen ns (range) | casadi ns | pinocchio-casadi ns | armgen / faster peer | paired (range) | armgen ops | casadi ops | pinocchio-casadi ops | armgen / fewer peer ops |")
print("|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|")
for model in ["ur5", "panda_arm"]:
    for fn in fns:
        med = {t: statistics.median(times[(model, fn, t)]) for t in ("armgen", "casadi", "pincasadi") if (model, fn, t) in times}
        a = times.get((model, fn, "armgen"), [])
        rng = f"{min(a):.0f}-{max(a):.0f}" if a else "-"
        peer = min((med[t] for t in ("casadi", "pincasadi") if t in med), default=None)
        o = {t: ops(model, t, fn) for t in ("armgen", "casadi", "pincasadi")}
        fewer = min((o[t] for t in ("casadi", "pincasadi") if o[t]), default=None)
        cell = lambda t: f"{med[t]:.0f}" if t in med else "-"
        pr = paired(model, fn)
        pcell = f"{pr[0]:.2f} ({pr[1]:.2f}-{pr[2]:.2f})" if pr else "-"
        print(f"| {model} | {fn} | {cell('armgen')} ({rng}) | {cell('casadi')} | {cell('pincasadi')} | "
              f"{med['armgen'] / peer:.2f} | {pcell} | {o['armgen']} | {o['casadi']} | {o['pincasadi']} | "
              f"{(o['armgen'] / fewer) if fewer and o['armgen'] else float('nan'):.2f} |"
              if peer and "armgen" in med else f"| {model} | {fn} | - | | | | | | | | |")
