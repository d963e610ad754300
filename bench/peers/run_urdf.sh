#!/usr/bin/env bash
# armgen's generated C for the UR5 and the Franka Panda against CasADi and Pinocchio-CasADi in
# the peers' harness (../shared/peers), everything in one run on one machine:
#   1. the peers' generators and bench binaries for ur5 and panda_arm:
#      MODELS="ur5 panda_arm" SYMPY_BIG= STAGES="$PEER_STAGES" ../shared/peers/run_all.sh
#      (setup -> venv, casadi and pinocchio-casadi generation, gcc -O3 -march=native builds)
#   2. armgen emit models/{ur5,panda}.urdf --c, bench/peers/urdf_adapter.c -> bench_armgen_<m>
#   3. check_agreement.py on ur5 and panda_arm (ours included: it globs bench_*_<model>)
#   4. ROUNDS round-robin passes: per function, armgen, casadi and pinocchio-casadi in turn
#      (--only FN), so the figures compared were taken within seconds of each other
#   5. opcount.py on every generated file (armgen's kernel sines and cosines as calls); bench/peers/urdf_results.py prints the tables
# Usage: bash bench/peers/run_urdf.sh          (benchmarks may use ../shared; tests may not)
# Knobs: PEERS_BUILD (default /tmp/armpeers-build), ROUNDS (default 5), PEER_STAGES (default
#   "setup gen build"; "" reuses what is built), BENCH_PREFIX (e.g. "taskset -c 1").
set -euo pipefail
HERE="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
ROOT="$(cd "$HERE/../.." && pwd)"
PEERS="${ARMPEERS_DIR:-$(cd "$ROOT/../shared/peers" && pwd)}"
export PEERS_BUILD="${PEERS_BUILD:-/tmp/armpeers-build}"
B="$PEERS_BUILD"
VENV="${ARMPEERS_VENV:-$HOME/.cache/armpeers-venv}"
PY="$VENV/bin/python"
ROUNDS="${ROUNDS:-5}"
PEER_STAGES="${PEER_STAGES-setup gen build}"
BENCH_PREFIX="${BENCH_PREFIX:-}"
mkdir -p "$B"
log() { printf '[armgen-urdf %s] %s\n' "$(date +%H:%M:%S)" "$*" >&2; }

if [ -n "$PEER_STAGES" ]; then
  log "peers: run_all.sh MODELS=\"ur5 panda_arm\" STAGES=\"$PEER_STAGES\" (log: $B/log_run_all_urdf.txt)"
  MODELS="ur5 panda_arm" SYMPY_BIG= STAGES="$PEER_STAGES" bash "$PEERS/run_all.sh" \
    > "$B/log_run_all_urdf.txt" 2>&1 || { tail -30 "$B/log_run_all_urdf.txt" >&2; exit 1; }
fi

(cd "$ROOT" && cargo build --release -q -p arm-codegen --features cli --bin armgen)
ARMGEN="${CARGO_TARGET_DIR:-$ROOT/target}/release/armgen"
for pair in ur5:ur5 panda_arm:panda; do
  m="${pair%%:*}"; file="${pair##*:}"
  upper="$(echo "$file" | tr a-z A-Z)"
  /usr/bin/time -f "armgen emit $file.urdf: %e s, %M kB" "$ARMGEN" emit "$ROOT/models/$file.urdf" --c "$B/$file.h" > /dev/null
  cp "$HERE/urdf_adapter.c" "$B/armgen_${m}_adapter.c"
  CFLAGS="-O3 -march=native -I$B -DARM_HEADER=\"$file.h\" -DARM_PREFIX=$file -DARM_DOF=${upper}_DOF -DARM_PEER_MODEL=\"$m\"" \
    bash "$PEERS/harness/build_bench.sh" "$B/bench_armgen_$m" "$B/armgen_${m}_adapter.c"
  # Ops: a sine or cosine read from the header's sincos kernel counts as the call it replaces
  # (and its call's pointer offset, `q + 1`, is no operation).
  sed -E -e 's/= (sin|cos)_([a-z]+)\[[0-9]+\];/= \1(\2[0]);/' \
    -e 's/_sincos\(([a-z]+) \+ [0-9]+,/_sincos(\1,/' "$B/$file.h" > "$B/${file}_ops.h"
  python3 "$PEERS/opcount.py" "$B/${file}_ops.h" --json > "$B/opcount_armgen_$m.json"
done

log "check_agreement.py --models ur5,panda_arm"
"$PY" "$PEERS/check_agreement.py" --build "$B" --models ur5,panda_arm > "$B/agreement_urdf.txt" || {
  cat "$B/agreement_urdf.txt" >&2; log "agreement check failed"; exit 1; }
grep -iE "armgen|fail" "$B/agreement_urdf.txt" >&2 || true

rm -rf "$B/rounds_urdf"; mkdir -p "$B/rounds_urdf"
for r in $(seq 1 "$ROUNDS"); do
  log "round $r/$ROUNDS (load $(cut -d' ' -f1 /proc/loadavg))"
  for m in ur5 panda_arm; do
    for fn in M G Cqd nle ID FD FD_jac; do
      for tool in armgen casadi pincasadi; do
        b="$B/bench_${tool}_$m"
        [ -x "$b" ] || continue
        $BENCH_PREFIX "$b" --only "$fn" > "$B/rounds_urdf/r${r}_${m}_${fn}_${tool}.tsv"
      done
    done
  done
done
python3 "$HERE/urdf_results.py" "$B" "$PEERS"
