#!/usr/bin/env bash
# armgen's generated C for the paper's 3-DOF arm against the peer baselines (../shared/peers) on
# "arm3", everything in one run on one machine:
#   1. armgen emit models/sofyan3dof.ron --c $B/sofyan3dof.h --real f64 (see ARMGEN_SRC)
#   2. build $B/bench_armgen_arm3 (bench/peers/sofyan3dof_adapter.c + the header, one TU) with
#      the peers' harness/build_bench.sh (gcc -O3 -march=native, no LTO)
#   3. the peers' quick run: MODELS=arm3 SYMPY_BIG= bash ../shared/peers/run_all.sh
#      (setup -> venv via pip, generate, compile, agreement check, timing, report). Its check stage
#      already picks up bench_armgen_arm3 (it globs bench_*_arm3).
#   4. time bench_armgen_arm3 right after the peers' timing stage, then ROUNDS round-robin passes
#      (per function, every arm3 bench binary in turn: ours and the peers'), so that all tools
#      see the same load; the tables use these
#   5. check_agreement.py again (arm3 only) -> $B/agreement_arm3.txt
#   6. opcount.py on the header per function, libm calls per function from objdump; the libm
#      calls alone are timed as bench_libm_floor (bench/peers/libm_floor.c) in every pass
#   7. results.py -> $B/armgen_arm3_results.md (tables; bench/results/peers-arm3.md holds one run)
#
# Usage: bash bench/peers/run.sh
# Knobs (environment):
#   PEERS_BUILD   build/output dir, shared with run_all.sh (default /tmp/armpeers-build)
#   PEER_STAGES   STAGES for run_all.sh (default: all of "setup gen build pin check bench report";
#                 "" skips run_all.sh and reuses what is in PEERS_BUILD)
#   ROUNDS        round-robin timing passes over all arm3 binaries (default 9)
#   BENCH_PREFIX  command prefix for timing runs, e.g. "taskset -c 1" (also passed to run_all.sh)
#   BENCH_ARGS    extra harness args (also passed to run_all.sh)
#   ARMGEN_SRC    auto (default: the working tree; if that does not build, a snapshot of HEAD's
#                 codegen/ + models/ built in $B/armgen-head-target), worktree, or head
#   ARMPEERS_VENV venv of the peers (default ~/.cache/armpeers-venv, created by setup.sh)
# The first run builds pinocchio's C++ benches and the pinocchio-casadi generator (~10 min on
# the 2-core VM); later runs reuse them (run_all.sh rebuilds only when their sources change).
set -euo pipefail
HERE="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
ROOT="$(cd "$HERE/../.." && pwd)"
PEERS="${ARMPEERS_DIR:-$(cd "$ROOT/../shared/peers" && pwd)}"
export PEERS_BUILD="${PEERS_BUILD:-/tmp/armpeers-build}"
B="$PEERS_BUILD"
VENV="${ARMPEERS_VENV:-$HOME/.cache/armpeers-venv}"
PY="$VENV/bin/python"
ROUNDS="${ROUNDS:-9}"
BENCH_PREFIX="${BENCH_PREFIX:-}"
BENCH_ARGS="${BENCH_ARGS:-}"
PEER_STAGES="${PEER_STAGES-setup gen build pin check bench report}"
ARMGEN_SRC="${ARMGEN_SRC:-auto}"
mkdir -p "$B"
META="$B/armgen_meta.txt"
log() { printf '[armgen-peers %s] %s\n' "$(date +%H:%M:%S)" "$*" >&2; }

t_start=$(date +%s)
{
  echo "date_utc=$(date -u +%Y-%m-%dT%H:%M:%SZ)"
  echo "command=$(printf '%q ' "$0" "$@")(PEERS_BUILD=$B ROUNDS=$ROUNDS PEER_STAGES=\"$PEER_STAGES\" BENCH_PREFIX=\"$BENCH_PREFIX\" BENCH_ARGS=\"$BENCH_ARGS\")"
  echo "host_cpu=$(awk -F': ' '/^model name/{print $2; exit}' /proc/cpuinfo)"
  echo "host_cores=$(nproc)"
  echo "host_mem_gib=$(awk '/MemTotal/{printf "%.0f", $2/1048576}' /proc/meminfo)"
  echo "host_os=$(. /etc/os-release && echo "$PRETTY_NAME")"
  echo "host_kernel=$(uname -r)"
  echo "march_native=$(gcc -march=native -Q --help=target 2>/dev/null | awk '$1=="-march="{print $2; exit}')"
  echo "gcc=$(gcc --version | head -1)"
  echo "cflags=${CFLAGS:--O3 -march=native}"
  echo "load_start=$(cut -d' ' -f1-3 /proc/loadavg)"
  echo "armgen_commit=$(git -C "$ROOT" rev-parse --short HEAD 2>/dev/null || echo unknown)"
  echo "armgen_dirty=$(git -C "$ROOT" status --porcelain -- codegen Cargo.toml Cargo.lock models 2>/dev/null | wc -l | tr -d ' ') changed files under codegen/ Cargo.* models/"
  echo "rustc=$(rustc --version 2>/dev/null || echo unknown)"
} > "$META"

# 1. our header
emit_worktree() {
  (cd "$ROOT" && cargo run --release -q -p arm-codegen --features cli --bin armgen -- \
     emit models/sofyan3dof.ron --c "$B/sofyan3dof.h" --real f64) >&2
}
emit_head() {  # committed codegen/ + models/ in a one-member workspace, own target dir
  local S="$B/armgen-head-src"
  rm -rf "$S"; mkdir -p "$S"
  git -C "$ROOT" archive HEAD codegen models Cargo.toml Cargo.lock | tar -x -C "$S"
  sed -i 's/^members = .*/members = ["codegen"]/' "$S/Cargo.toml"
  (cd "$S" && CARGO_TARGET_DIR="$B/armgen-head-target" cargo run --release -q --offline -p arm-codegen --features cli \
     --bin armgen -- emit models/sofyan3dof.ron --c "$B/sofyan3dof.h" --real f64) >&2
}
rm -f "$B/sofyan3dof.h"
case "$ARMGEN_SRC" in
  worktree) log "armgen emit (working tree) -> $B/sofyan3dof.h"; emit_worktree; src=worktree ;;
  head) log "armgen emit (HEAD snapshot) -> $B/sofyan3dof.h"; emit_head; src="HEAD snapshot" ;;
  auto)
    log "armgen emit (working tree) -> $B/sofyan3dof.h"
    if emit_worktree; then src=worktree
    else
      log "working tree does not build (others are editing it); using a snapshot of HEAD"
      emit_head; src="HEAD snapshot (working tree did not build)"
    fi ;;
  *) echo "ARMGEN_SRC must be auto, worktree or head" >&2; exit 2 ;;
esac
echo "armgen_source=$src" >> "$META"
echo "header_sha256=$(sha256sum "$B/sofyan3dof.h" | cut -c1-16)" >> "$META"

# 2. our bench binary (adapter copied next to the header so the .o lands in the build dir)
cp "$HERE/sofyan3dof_adapter.c" "$B/armgen_arm3_adapter.c"
log "build bench_armgen_arm3"
bash "$PEERS/harness/build_bench.sh" "$B/bench_armgen_arm3" "$B/armgen_arm3_adapter.c" 2> "$B/log_build_armgen_arm3.txt"
cat "$B/log_build_armgen_arm3.txt" >&2
cp "$HERE/libm_floor.c" "$B/libm_floor.c"
bash "$PEERS/harness/build_bench.sh" "$B/bench_libm_floor" "$B/libm_floor.c" 2> /dev/null
printf 'check: ' >&2
echo "0.3 -0.7 1.1 0.5 -1.2 0.8 1 -2 3" | "$B/bench_armgen_arm3" --check --only ID >&2

# 3. the peers' quick run, same build dir (its check stage includes bench_armgen_arm3)
if [ -n "$PEER_STAGES" ]; then
  log "peers: MODELS=arm3 SYMPY_BIG= STAGES=\"$PEER_STAGES\" run_all.sh (log: $B/log_run_all_arm3.txt)"
  MODELS=arm3 SYMPY_BIG= STAGES="$PEER_STAGES" BENCH_PREFIX="$BENCH_PREFIX" BENCH_ARGS="$BENCH_ARGS" \
    bash "$PEERS/run_all.sh" > "$B/log_run_all_arm3.txt" 2>&1 || {
      log "run_all.sh failed (tail of log follows)"; tail -30 "$B/log_run_all_arm3.txt" >&2; exit 1; }
  sed '/^steps (wall s):/,$d' "$B/log_run_all_arm3.txt" | grep -P '^\S.*\t[0-9.]+$' | sed 's/^/  step /' >&2 || true
fi

# 4a. our timing, right after the peers' timing stage (report.py picks up timing_*.tsv)
log "time bench_armgen_arm3"
$BENCH_PREFIX "$B/bench_armgen_arm3" $BENCH_ARGS > "$B/timing_bench_armgen_arm3.tsv"
cat "$B/timing_bench_armgen_arm3.tsv" >&2
[ -x "$PY" ] && "$PY" "$PEERS/report.py" --build "$B" > /dev/null || true

# 4b. round-robin passes: per pass, per function, every arm3 bench binary in turn (--only FN), so
#     the figures compared for one function are taken within a few seconds of each other
bins=()
for b in "$B/bench_armgen_arm3" "$B"/bench_sympy_arm3_* "$B/bench_casadi_arm3" "$B/bench_pincasadi_arm3" \
         "$B/bench_pinocchio" "$B/bench_pinocchio_lib"; do
  [ -x "$b" ] && [[ "$b" != *.o ]] && bins+=("$b")
done
rm -rf "$B/rounds"; mkdir -p "$B/rounds"
for r in $(seq 1 "$ROUNDS"); do
  log "round $r/$ROUNDS over ${#bins[@]} binaries (load $(cut -d' ' -f1 /proc/loadavg))"
  for fn in M G Cqd nle ID FD FD_jac linearize_AB; do
    for b in "${bins[@]}"; do
      name="$(basename "$b")"
      [ "$fn" = linearize_AB ] && [ "$name" != bench_armgen_arm3 ] && continue
      PEER_MODEL_FILE="$B/pin_arm3.txt" PEER_MODEL_NAME=arm3 \
        $BENCH_PREFIX "$b" --only "$fn" $BENCH_ARGS > "$B/rounds/r${r}_${fn}__$name.tsv"
    done
  done
  $BENCH_PREFIX "$B/bench_libm_floor" $BENCH_ARGS > "$B/rounds/r${r}_all__bench_libm_floor.tsv"
done

# 5. agreement of every arm3 binary (ours included) with pinocchio (Python)
if [ -x "$PY" ]; then
  log "check_agreement.py --models arm3"
  "$PY" "$PEERS/check_agreement.py" --build "$B" --models arm3 > "$B/agreement_arm3.txt" \
    && echo "agreement_rc=0" >> "$META" || echo "agreement_rc=$?" >> "$META"
  grep -E '^(tool|armgen)' "$B/agreement_arm3.txt" >&2 || true
  "$PY" - >> "$META" <<'EOF'
import importlib.metadata as md, sys
print("python=" + sys.version.split()[0])
for p in ("sympy", "mpmath", "casadi", "numpy", "pin", "cmeel-eigen", "example-robot-data"):
    try: print("ver_%s=%s" % (p, md.version(p)))
    except Exception: print("ver_%s=?" % p)
EOF
fi

# 6. op counts of our header
python3 "$PEERS/opcount.py" "$B/sofyan3dof.h" --json > "$B/opcount_armgen_arm3.json"
python3 "$PEERS/opcount.py" "$B/sofyan3dof.h" >&2

echo "load_end=$(cut -d' ' -f1-3 /proc/loadavg)" >> "$META"
echo "wall_s=$(( $(date +%s) - t_start ))" >> "$META"

# 7. tables
PYR="$PY"; [ -x "$PYR" ] || PYR=python3
"$PYR" "$HERE/results.py" --build "$B" --peers "$PEERS" --out "$B/armgen_arm3_results.md"
log "tables: $B/armgen_arm3_results.md"
