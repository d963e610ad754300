#!/usr/bin/env bash
# Generation cost per joint: for spatial chains of 3 ... 30 joints (codegen/examples/chain.rs:
# axes z, y, x in turn, 0.3 rad twists, full inertias, so no joint is parallel to the next),
# the wall time, CPU time (user + sys: less sensitive to a loaded machine) and peak RSS of
# `armgen emit --c` end to end (release build, /usr/bin/time),
# the header size, and the ops of M, C·q̇, ID, FD and linearize (`armgen stats --json`), plus
# the same for the UR5 and the Panda. Prints a Markdown table.
# Usage: bash bench/scaling/run.sh [N ...]     (default: 3 4 5 6 7 8 9 10 12 15 20 25 30)
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
cd "$ROOT"
cargo build --release -q -p arm-codegen --features cli --bin armgen --example chain
TARGET="${CARGO_TARGET_DIR:-target}"
ARMGEN="$TARGET/release/armgen"
CHAIN="$TARGET/release/examples/chain"
T="$(mktemp -d)"
trap 'rm -rf "$T"' EXIT
sizes=("$@")
[ ${#sizes[@]} -gt 0 ] || sizes=(3 4 5 6 7 8 9 10 12 15 20 25 30)
row() {  # row LABEL MODEL
  local label="$1" model="$2" best="" rss="" cpu=""
  for _ in 1 2 3; do  # best of three wall times; RSS and CPU time (user + sys) of that run
    /usr/bin/time -f "%e %M %U %S" -o "$T/time" "$ARMGEN" emit "$model" --c "$T/out.h" > /dev/null 2>&1
    read -r s k u y < "$T/time"
    if [ -z "$best" ] || awk -v a="$s" -v b="$best" 'BEGIN{exit !(a<b)}'; then
      best="$s"; rss="$k"; cpu="$(awk -v u="$u" -v y="$y" 'BEGIN{print u + y}')"
    fi
  done
  local bytes; bytes=$(stat -c %s "$T/out.h")
  "$ARMGEN" stats "$model" --json > "$T/stats.json"
  python3 - "$label" "$best" "$cpu" "$rss" "$bytes" "$T/stats.json" <<'PY'
import json, sys
label, s, cpu, kb, size, path = sys.argv[1:]
f = json.load(open(path))["functions"]
ops = [str(f[n]["total"]) for n in ("mass_matrix", "coriolis", "inverse_dynamics", "forward_dynamics", "linearize")]
print(f"| {label} | {float(s) * 1e3:.0f} | {float(cpu) * 1e3:.0f} | {int(kb) / 1024:.0f} | {int(size) / 1e6:.2f} | " + " | ".join(ops) + " |")
PY
}
echo "| model | emit --c (ms) | CPU (ms) | peak RSS (MB) | header (MB) | M | C·q̇ | ID | FD | linearize |"
echo "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|"
for n in "${sizes[@]}"; do
  "$CHAIN" "$n" > "$T/chain$n.ron"
  row "chain $n" "$T/chain$n.ron"
done
row "UR5" models/ur5.urdf
row "Panda" models/panda.urdf
