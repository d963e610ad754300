#!/usr/bin/env python3
"""Tables for armgen vs the peer baselines on arm3, from one run of bench/peers/run.sh.

  python results.py --build BUILD_DIR --peers ../shared/peers [--out FILE.md]

Reads, all from BUILD_DIR:
  rounds/r<k>_bench_*.tsv       round-robin timing passes (harness TSV); per (tool, fn):
                                median over rounds of the harness median, min over rounds of the min
  timing_*.tsv, pinpy_*.tsv     run_all.sh's single timing pass (+ ours right after it)
  opcount_armgen_arm3.json      opcount.py on the generated header
  sympy_*/casadi_*/pincasadi_*  peers' generation JSONs + C (op counts via the peers' report.py)
  agreement_arm3.txt            check_agreement.py output
  armgen_meta.txt               machine / versions / command written by run.sh
  *.o                           objdump: libm calls per function after gcc (sin/cos -> sincos?)
"""
import argparse, glob, json, os, re, statistics, subprocess, sys
from collections import Counter

FNS = ["M", "G", "Cqd", "nle", "ID", "FD", "FD_jac"]
OURS = "armgen"
PEER_ORDER = ["sympy-mechanics", "sympy-direct", "sympy-mechanics-trigsimp", "casadi",
              "pinocchio-casadi", "pinocchio-cpp", "pinocchio-lib", "pinocchio-py"]
HEADER_FN = {"M": "sofyan3dof_mass_matrix", "G": "sofyan3dof_gravity", "Cqd": "sofyan3dof_coriolis",
             "nle": "sofyan3dof_nonlinear_effects", "ID": "sofyan3dof_inverse_dynamics",
             "FD": "sofyan3dof_forward_dynamics", "FD_jac": "sofyan3dof_linearize"}
LIBM = {"sin", "cos", "sincos", "tan", "atan2", "sqrt", "pow", "exp", "log"}


def read_tsv(path):
    rows = []
    for line in open(path):
        f = line.rstrip("\n").split("\t")
        if len(f) >= 9:
            rows.append((f[0], f[1], f[2], float(f[5]), float(f[6])))
    return rows


def tool_of_bin(name):
    if name == "bench_pinocchio":
        return "pinocchio-cpp"
    if name == "bench_pinocchio_lib":
        return "pinocchio-lib"
    return None


def load_rounds(build):
    """rounds/r<k>_<fn>__<bin>.tsv -> ((tool, fn) -> (median of medians, min of mins, n),
    number of rounds, per-round medians {(round, tool, fn): med})."""
    acc, per_round = {}, {}
    nrounds = set()
    for p in sorted(glob.glob(os.path.join(build, "rounds", "r*__bench_*.tsv"))):
        m = re.match(r"r(\d+)_(.+?)__(bench_.*)\.tsv$", os.path.basename(p))
        if not m:
            continue
        r = int(m.group(1))
        nrounds.add(r)
        override = tool_of_bin(m.group(3))
        for tool, model, fn, med, mn in read_tsv(p):
            if model != "arm3":
                continue
            t = override or tool
            acc.setdefault((t, fn), []).append((med, mn))
            per_round[(r, t, fn)] = med
    out = {k: (statistics.median(x[0] for x in v), min(x[1] for x in v), len(v)) for k, v in acc.items()}
    return out, len(nrounds), per_round


def load_single(build):
    out = {}
    for p in glob.glob(os.path.join(build, "timing_*.tsv")):
        override = None
        b = os.path.basename(p)[len("timing_"):-4]
        if b.startswith("bench_pinocchio_lib"):
            override = "pinocchio-lib"
        elif b.startswith("bench_pinocchio"):
            override = "pinocchio-cpp"
        for tool, model, fn, med, mn in read_tsv(p):
            if model == "arm3":
                out[(override or tool, fn)] = (med, mn)
    for p in glob.glob(os.path.join(build, "pinpy_*.tsv")):
        for line in open(p):
            f = line.rstrip("\n").split("\t")
            if len(f) >= 5 and f[1] == "arm3":
                out[(f[0], f[2])] = (float(f[3]), float(f[4]))
    return out


def objdump_calls(obj):
    """symbol -> (Counter of external call targets, set of in-object callees)."""
    try:
        txt = subprocess.run(["objdump", "-dr", "--no-show-raw-insn", obj], capture_output=True,
                             text=True, check=True).stdout
    except Exception:   # noqa: BLE001
        return {}
    syms, cur = {}, None
    for line in txt.splitlines():
        m = re.match(r"^[0-9a-f]+ <([^>]+)>:$", line)
        if m:
            cur = m.group(1)
            syms[cur] = (Counter(), set())
            continue
        if cur is None:
            continue
        m = re.search(r"R_X86_64_(?:PLT32|PC32)\s+(\w+)", line)
        if m and m.group(1) in LIBM:
            syms[cur][0][m.group(1)] += 1
        m = re.search(r"\bcall\s+[0-9a-f]+ <([\w.]+)>", line)
        if m and m.group(1) != cur:
            syms[cur][1].add(m.group(1))
        m = re.search(r"\bjmp\s+[0-9a-f]+ <([\w.]+)>", line)   # tail calls
        if m and m.group(1) in syms and m.group(1) != cur:
            syms[cur][1].add(m.group(1))
    return syms


def libm_of(syms, root, seen=None):
    seen = seen or set()
    if root not in syms or root in seen:
        return Counter()
    seen.add(root)
    c = Counter(syms[root][0])
    for callee in syms[root][1]:
        c += libm_of(syms, callee, seen)
    return c


def libm_calls(build):
    """(tool, fn) -> Counter of libm calls in the compiled object (after gcc -O3)."""
    out = {}
    syms = objdump_calls(os.path.join(build, "armgen_arm3_adapter.o"))
    for fn in FNS:
        out[(OURS, fn)] = libm_of(syms, "armgen_arm3_" + fn)
    for meth, tool in (("mechanics", "sympy-mechanics"), ("direct", "sympy-direct"),
                       ("mechanics_trigsimp", "sympy-mechanics-trigsimp")):
        o = os.path.join(build, "sympy_arm3_%s.o" % meth)
        if os.path.exists(o):
            syms = objdump_calls(o)
            for fn in FNS:
                out[(tool, fn)] = libm_of(syms, "sympy_arm3_%s_%s" % (meth, fn))
    for pre, tool in (("casadi", "casadi"), ("pincasadi", "pinocchio-casadi")):
        for fn in FNS:
            o = os.path.join(build, "%s_arm3_%s.o" % (pre, fn))
            if os.path.exists(o):
                c = Counter()
                for s in objdump_calls(o).values():
                    c += s[0]
                out[(tool, fn)] = c
    return out


def fmt_libm(c):
    if c is None:
        return "-"
    if not c:
        return "0"
    return " ".join("%s %d" % (k, c[k]) for k in ("sincos", "sin", "cos", "sqrt", "pow") if c.get(k))


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--build", default=os.environ.get("PEERS_BUILD", "/tmp/armpeers-build"))
    ap.add_argument("--peers", required=True)
    ap.add_argument("--out", default=None)
    a = ap.parse_args()
    B = a.build
    sys.path.insert(0, a.peers)
    import report   # the peers' report.py: op counts of their generated C (opcount.py)

    meta = {}
    mp = os.path.join(B, "armgen_meta.txt")
    if os.path.exists(mp):
        for line in open(mp):
            if "=" in line:
                k, v = line.rstrip("\n").split("=", 1)
                meta[k] = v

    rounds, nrounds, per_round = load_rounds(B)
    single = load_single(B)
    gens, _ = report.gen_info(B)
    ops = {}
    for (tool, model), g in gens.items():
        if model == "arm3":
            for fn, fi in g.items():
                if fi.get("ops"):
                    ops[(tool, fn)] = fi["ops"]
    ours_ops = json.load(open(os.path.join(B, "opcount_armgen_arm3.json")))["functions"]
    for fn in FNS:
        ops[(OURS, fn)] = ours_ops[HEADER_FN[fn]]
    libm = libm_calls(B)

    timing = rounds if rounds else {k: (v[0], v[1], 1) for k, v in single.items()}
    # pinocchio-py is timed from Python (single pass of run_all.sh), reference only
    for k, v in single.items():
        if k[0] == "pinocchio-py":
            timing[k] = (v[0], v[1], 1)
    tools = [t for t in [OURS] + PEER_ORDER if any((t, fn) in timing or (t, fn) in ops for fn in FNS)]
    harness_peers = [t for t in tools if t not in (OURS, "pinocchio-py")]

    L = []
    L.append("## arm3: armgen vs peers (one run)\n")
    L.append("Run: %s, `%s`, wall %s s." % (meta.get("date_utc", "?"), meta.get("command", "?"),
                                              meta.get("wall_s", "?")))
    L.append("Machine: %s, %s cores, %s GiB, %s (kernel %s); gcc -march=native = %s; %s; CFLAGS `%s`;"
             " load average %s at start, %s at end." % (
                 meta.get("host_cpu", "?"), meta.get("host_cores", "?"), meta.get("host_mem_gib", "?"),
                 meta.get("host_os", "?"), meta.get("host_kernel", "?"), meta.get("march_native", "?"),
                 meta.get("gcc", "?"), meta.get("cflags", "?"), meta.get("load_start", "?"),
                 meta.get("load_end", "?")))
    L.append("armgen: commit %s (%s), %s, header sha256 %s…. Peers: python %s, %s." % (
        meta.get("armgen_commit", "?"), meta.get("armgen_dirty", "?"), meta.get("rustc", "?"),
        meta.get("header_sha256", "?"), meta.get("python", "?"),
        ", ".join("%s %s" % (k[4:], v) for k, v in meta.items() if k.startswith("ver_"))))
    L.append("")
    L.append("Timing: ns/call = median over %d round-robin passes (per pass and function, every arm3 binary "
             "in turn with --only FN) of the harness median of 5 repeats; (min) = smallest repeat over all "
             "passes. Ratios: armgen / best peer from those medians, from the mins, and the median over "
             "passes of the per-pass ratio (armgen vs the best peer in the same pass). Ops: "
             "opcount.py on the generated C (pinocchio C++/py: library code, not counted). "
             "best peer = fastest (or fewest ops) among the C/C++-harness peers (pinocchio-py excluded)."
             % nrounds)
    L.append("")

    def best(fn, getter):
        vals = [(getter(t, fn), t) for t in harness_peers if getter(t, fn) is not None]
        return min(vals) if vals else (None, None)

    ns = lambda t, fn: timing[(t, fn)][0] if (t, fn) in timing else None
    nops = lambda t, fn: ops[(t, fn)]["total"] if (t, fn) in ops else None

    # main table: one row per function
    hdr = ["fn"] + tools + ["best peer (ns median)", "armgen / best: median", "min", "per-pass",
                            "best peer (ops)", "armgen / best ops"]
    L.append("### ns/call median (min) · total ops\n")
    L.append("| " + " | ".join(hdr) + " |")
    L.append("|---|" + "---:|" * (len(hdr) - 1))
    for fn in FNS:
        cells = [fn]
        for t in tools:
            s = ""
            if (t, fn) in timing:
                med, mn, _ = timing[(t, fn)]
                s = "%.1f (%.1f)" % (med, mn)
            else:
                s = "-"
            if (t, fn) in ops:
                s += " · %d" % ops[(t, fn)]["total"]
            if t == OURS:
                s = "**" + s + "**"
            cells.append(s)
        bn, bt = best(fn, ns)
        bo, bot = best(fn, nops)
        our_ns, our_ops = ns(OURS, fn), nops(OURS, fn)
        cells.append("%s %.1f" % (bt, bn) if bn else "-")
        cells.append("%.2f" % (our_ns / bn) if bn and our_ns else "-")
        bm, _ = best(fn, lambda t, f: timing[(t, f)][1] if (t, f) in timing else None)
        cells.append("%.2f" % (timing[(OURS, fn)][1] / bm) if bm and (OURS, fn) in timing else "-")
        pr = []
        for r in range(1, nrounds + 1):
            peers_r = [per_round[(r, t, fn)] for t in harness_peers if (r, t, fn) in per_round]
            if (r, OURS, fn) in per_round and peers_r:
                pr.append(per_round[(r, OURS, fn)] / min(peers_r))
        cells.append("%.2f [%.2f-%.2f]" % (statistics.median(pr), min(pr), max(pr)) if pr else "-")
        cells.append("%s %d" % (bot, bo) if bo else "-")
        cells.append("%.2f" % (our_ops / bo) if bo and our_ops else "-")
        L.append("| " + " | ".join(cells) + " |")
    L.append("")

    # op breakdown for armgen and the op-counted peers
    L.append("### Op breakdown (add mul div neg trig; trig = sin/cos calls in the C source)\n")
    otools = [t for t in tools if any((t, fn) in ops for fn in FNS)]
    L.append("| fn | " + " | ".join(otools) + " |")
    L.append("|---|" + "---:|" * len(otools))
    for fn in FNS:
        cells = [fn]
        for t in otools:
            o = ops.get((t, fn))
            cells.append("%d: %d %d %d %d %d%s" % (o["total"], o["add"], o["mul"], o["div"], o["neg"], o["trig"],
                                                 (" pow %d" % o["pow"]) if o.get("pow") else "") if o else "-")
        L.append("| " + " | ".join(cells) + " |")
    L.append("")

    # libm calls after gcc
    L.append("### libm calls in the compiled object (objdump; gcc merges sin(x)/cos(x) pairs into sincos)\n")
    ltools = [t for t in tools if any((t, fn) in libm for fn in FNS)]
    L.append("| fn | " + " | ".join(ltools) + " |")
    L.append("|---|" + "---|" * len(ltools))
    for fn in FNS:
        L.append("| %s | " % fn + " | ".join(fmt_libm(libm.get((t, fn))) for t in ltools) + " |")
    L.append("")

    # FD_jac copy overhead
    if (OURS, "linearize_AB") in timing:
        a_ns, a_mn, _ = timing[(OURS, "linearize_AB")]
        f_ns, f_mn, _ = timing[(OURS, "FD_jac")]
        L.append("FD_jac copy overhead: FD_jac (linearize into local A, B, then copy 27 doubles) %.1f (%.1f) ns vs "
                 "linearize_AB (linearize straight into the output buffer, A and B incl. their 27 constant "
                 "entries, no copy) %.1f (%.1f) ns: difference %+.1f ns median, %+.1f ns min.\n" % (
                     f_ns, f_mn, a_ns, a_mn, f_ns - a_ns, f_mn - a_mn))

    # where the time goes: libm calls alone (bench_libm_floor) vs the whole armgen function
    FLOOR = {"M": "cos3", "G": "cos2", "Cqd": "sincos2", "nle": "sincos2", "ID": "sincos2",
             "FD": "sincos2", "FD_jac": "sincos2"}
    if ("libm-floor", "call") in timing:
        c_med, c_min, _ = timing[("libm-floor", "call")]
        L.append("### Where armgen's time goes (libm calls alone, same harness, same passes)\n")
        L.append("`call` = harness loop + indirect call + store: %.1f (%.1f) ns. libm floor = a function making "
                 "only the libm calls the compiled armgen function makes.\n" % (c_med, c_min))
        L.append("| fn | armgen ns median (min) | libm calls | libm floor median (min) | rest = armgen - floor (min) "
                 "| armgen ops (excl. trig) |")
        L.append("|---|---:|---|---:|---:|---:|")
        for fn in FNS:
            fl = timing.get(("libm-floor", FLOOR[fn]))
            us = timing.get((OURS, fn))
            if not fl or not us:
                continue
            o = ops[(OURS, fn)]
            L.append("| %s | %.1f (%.1f) | %s | %.1f (%.1f) | %.1f (%.1f) | %d |" % (
                fn, us[0], us[1], fmt_libm(libm.get((OURS, fn))), fl[0], fl[1], us[0] - fl[0], us[1] - fl[1],
                o["total"] - o["trig"]))
        L.append("")

    # single pass (run_all.sh's timing stage + ours right after it)
    L.append("### Single pass (run_all.sh timing stage; armgen timed right after it), ns/call median\n")
    L.append("| fn | " + " | ".join(tools) + " |")
    L.append("|---|" + "---:|" * len(tools))
    for fn in FNS:
        L.append("| %s | " % fn + " | ".join("%.1f" % single[(t, fn)][0] if (t, fn) in single else "-"
                                             for t in tools) + " |")
    L.append("")

    # agreement
    ap_ = os.path.join(B, "agreement_arm3.txt")
    if os.path.exists(ap_):
        lines = open(ap_).read().splitlines()
        ours = [l for l in lines if l.startswith(OURS + "_arm3") or l.startswith(OURS + " ")]
        body = [l for l in lines if not l.startswith("tool ")]
        nfail = sum(1 for l in body if l.rstrip().endswith("FAIL"))
        nok = sum(1 for l in body if l.rstrip().endswith(" ok"))
        L.append("### Agreement with pinocchio (check_agreement.py, 5 random states, tol 1e-10 relative)\n")
        L.append("All arm3 binaries: %d ok, %d FAIL (rc %s). armgen rows:\n" % (nok, nfail, meta.get("agreement_rc", "?")))
        L.append("```")
        L.append(lines[0] if lines else "")
        L.extend(ours)
        L.append("```")
    out = "\n".join(L) + "\n"
    print(out)
    if a.out:
        open(a.out, "w").write(out)


if __name__ == "__main__":
    main()
