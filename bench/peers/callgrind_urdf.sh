#!/usr/bin/env bash
# Instructions per call (valgrind --tool=callgrind; repeatable, unlike ns on a shared VM) of
# armgen, CasADi and Pinocchio-CasADi on the UR5 and the Panda, in the peers' harness.
# Needs what bench/peers/run_urdf.sh built in PEERS_BUILD. The binaries are rebuilt with
# gcc -O3 without -march=native (valgrind does not decode AVX-512). Per call =
# (Ir of 11 000 calls - Ir of 1 000 calls) / 10 000, so the harness's fixed cost cancels;
# sin/cos inside libm count as instructions of the call. The harness sizes its warm-up by
# wall time, which valgrind stretches by a load-dependent factor, so the two runs could make
# different numbers of warm-up calls; a preloaded clock_gettime that advances 10 ms per call
# (fastclock.so, built here) ends every warm-up after its first 1 000 calls.
# Usage: bash bench/peers/callgrind_urdf.sh   (prints a Markdown table)
set -euo pipefail
PEERS="${ARMPEERS_DIR:-$(cd "$(dirname "${BASH_SOURCE[0]}")/../../../shared/peers" && pwd)}"
B="${PEERS_BUILD:-/tmp/armpeers-build}"
T="$(mktemp -d)"
trap 'rm -rf "$T"' EXIT
cat > "$T/fastclock.c" <<'C'
#include <time.h>
static long long fake_ns;
int clock_gettime(clockid_t id, struct timespec *ts) {
  (void)id;
  fake_ns += 10000000;
  ts->tv_sec = (time_t)(fake_ns / 1000000000);
  ts->tv_nsec = (long)(fake_ns % 1000000000);
  return 0;
}
C
gcc -O2 -shared -fPIC "$T/fastclock.c" -o "$T/fastclock.so"
cd "$B"
for pair in ur5:ur5 panda_arm:panda; do
  m="${pair%%:*}"; file="${pair##*:}"; upper="$(echo "$file" | tr a-z A-Z)"
  CFLAGS="-O3 -I$B -DARM_HEADER=\"$file.h\" -DARM_PREFIX=$file -DARM_DOF=${upper}_DOF -DARM_PEER_MODEL=\"$m\"" \
    bash "$PEERS/harness/build_bench.sh" "$T/armgen_$m" "armgen_${m}_adapter.c" 2> /dev/null
  for tool in casadi pincasadi; do
    CFLAGS=-O3 bash "$PEERS/harness/build_bench.sh" "$T/${tool}_$m" "$B"/${tool}_"$m"_*.c 2> /dev/null
  done
done
ir() {  # ir BINARY FN CALLS
  LD_PRELOAD="$T/fastclock.so" valgrind --tool=callgrind --callgrind-out-file="$T/cg.out" \
    "$1" --only "$2" --repeats 1 \
    --min-calls "$3" --min-ms 0 2>&1 >/dev/null | awk '/refs:/{gsub(",", "", $4); print $4}'
}
echo "| model | fn | armgen | casadi | pinocchio-casadi | armgen / fewer of the peers |"
echo "|---|---|---:|---:|---:|---:|"
for m in ur5 panda_arm; do
  for fn in M G Cqd nle ID FD FD_jac; do
    row="| $m | $fn"; vals=()
    for tool in armgen casadi pincasadi; do
      a=$(ir "$T/${tool}_$m" "$fn" 1000); b=$(ir "$T/${tool}_$m" "$fn" 11000)
      v=$(( (b - a) / 10000 )); vals+=("$v"); row="$row | $v"
    done
    best=$(( vals[1] < vals[2] ? vals[1] : vals[2] ))
    echo "$row | $(awk -v a="${vals[0]}" -v b="$best" 'BEGIN{printf "%.2f", a/b}') |"
  done
done
