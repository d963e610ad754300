#!/usr/bin/env bash
# Operation counts of the joint-torque regressor Y(q, qd, qdd): Pinocchio's
# computeJointTorqueRegressor on casadi::SX (cse on, CodeGenerator -> C) for the UR5, the Panda
# and the paper's arm (../shared/peers/models/arm3.urdf), counted with the peers' opcount.py, and
# armgen's regressor functions in `armgen emit MODEL --c --identification` counted the same way when this build
# of armgen emits any (a function whose name contains `regressor`). Prints a Markdown table.
#   1. g++ builds bench/peers/regressor_casadi.cpp against the peers' venv (casadi's headers and
#      libcasadi.so, pinocchio's headers) once: ~1.5 min, ~2.7 GB, kept in $B keyed by the
#      source's hash;
#   2. per model, bench/peers/regressor_model.py exports Pinocchio's model (joint placements
#      snapped as armgen snaps them, and once more as read), the generator writes the C, and
#      regressor_model.py checks the generated function's values against Pinocchio in double;
#   3. opcount.py on the generated function body (casadi_f0) and on armgen's header.
# Usage: bash bench/peers/regressor_ops.sh     (benchmarks may use ../shared; tests may not)
# Knobs: ARMPEERS_DIR (default ../shared/peers), ARMPEERS_VENV (default ~/.cache/armpeers-venv,
#   made by the peers' setup.sh), REGRESSOR_BUILD (default /tmp/armgen-regressor-peers),
#   ARMGEN (default target/release/armgen; built when missing), CXX.
set -euo pipefail
HERE="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
ROOT="$(cd "$HERE/../.." && pwd)"
PEERS="${ARMPEERS_DIR:-$ROOT/../shared/peers}"
VENV="${ARMPEERS_VENV:-$HOME/.cache/armpeers-venv}"
B="${REGRESSOR_BUILD:-/tmp/armgen-regressor-peers}"
ARMGEN="${ARMGEN:-${CARGO_TARGET_DIR:-$ROOT/target}/release/armgen}"
PY="$VENV/bin/python"
mkdir -p "$B"
log() { printf '[regressor-ops %s] %s\n' "$(date -u +%H:%M:%S)" "$*" >&2; }
[ -x "$PY" ] || { echo "no venv at $VENV (run $PEERS/setup.sh)" >&2; exit 1; }
[ -f "$PEERS/opcount.py" ] || { echo "no opcount.py in $PEERS (set ARMPEERS_DIR)" >&2; exit 1; }

build_generator() {
  local sp cas prefix key
  sp="$("$PY" -c 'import site; print(site.getsitepackages()[0])')"
  cas="$sp/casadi"; prefix="$sp/cmeel.prefix"
  key="$(cat "$HERE/regressor_casadi.cpp" | sha256sum | cut -c1-12)"
  GEN="$B/regressor_casadi.$key"
  [ -x "$GEN" ] && return
  log "g++ regressor_casadi.cpp (about 1.5 min, 2.7 GB)"
  # Not timed at run time: -O1. The Boost limits are the ones pinocchio needs (7-argument
  # visitors, its joint variant's 26 types).
  ${CXX:-g++} -std=c++17 -O1 -DNDEBUG -DBOOST_MPL_LIMIT_LIST_SIZE=30 \
    -DBOOST_MPL_LIMIT_VECTOR_SIZE=30 -DBOOST_MPL_CFG_NO_PREPROCESSED_HEADERS \
    -DBOOST_FUSION_INVOKE_MAX_ARITY=12 -isystem "$cas/include" -isystem "$prefix/include" \
    -isystem "$prefix/include/eigen3" "$HERE/regressor_casadi.cpp" -L"$cas" -Wl,-rpath,"$cas" \
    -lcasadi -o "$GEN.tmp"
  mv "$GEN.tmp" "$GEN"
}

# ops FILE FUNC: "add mul div neg trig sqrt pow other total" of FILE's functions matching FUNC.
ops() {
  python3 "$PEERS/opcount.py" "$1" --func "$2" --json | python3 -c '
import json, sys
t = json.load(sys.stdin)["total"]
print(" ".join(str(t[k]) for k in ["add", "mul", "div", "neg", "trig", "sqrt", "pow", "other", "total"]))'
}

# pinocchio NAME URDF [--as-read]: generate, check, count; prints the table row's numbers.
pinocchio() {
  local name="$1" urdf="$2" flag="${3:-}"
  "$PY" "$HERE/regressor_model.py" export "$urdf" "$B/$name.txt" "$B/${name}_state.txt" $flag
  "$GEN" "$B/$name.txt" "$name" "$B" "$B/${name}_state.txt" > "$B/${name}_gen.json"
  "$PY" "$HERE/regressor_model.py" check "$urdf" "$B/regressor_${name}_at_state.txt" \
    "$B/${name}_state.txt" $flag >&2
  ops "$B/regressor_$name.c" '^casadi_f0$'
}

# armgen_rows MODEL LABEL: one row per regressor function armgen emits for MODEL (none: one
# row saying so). The sines and cosines read from the header's sincos kernel count as calls.
armgen_rows() {
  local model="$1" label="$2" h="$B/armgen_$2.h" fns f
  if ! "$ARMGEN" emit "$model" --c "$h" --identification > /dev/null 2> "$B/armgen_$label.err"; then
    echo "| $label | armgen | (\`armgen emit\` failed: $(head -1 "$B/armgen_$label.err")) | | | | | | | | |"
    return
  fi
  sed -E -i -e 's/= (sin|cos)_([a-z]+)\[[0-9]+\];/= \1(\2[0]);/' \
    -e 's/_sincos\(([a-z]+) \+ [0-9]+,/_sincos(\1,/' "$h"
  fns="$(grep -oE "^static inline [a-z]+ [a-z0-9_]*regressor[a-z0-9_]*\(" "$h" \
    | sed -E 's/.* ([a-z0-9_]+)\($/\1/' | awk '!seen[$0]++' || true)"
  if [ -z "$fns" ]; then
    echo "| $label | armgen | (no regressor in this build: \`armgen emit\` has none) | | | | | | | | |"
    return
  fi
  for f in $fns; do
    read -r a m d n t s p o tot < <(ops "$h" "^$f\$")
    echo "| $label | armgen \`$f\` | $a | $m | $d | $n | $t | $s | $p | $o | $tot |"
  done
  # armgen's own counter (`armgen stats --json`), for the same functions.
  "$ARMGEN" stats "$model" --json | python3 -c '
import json, sys
label = sys.argv[1]
for name, c in json.load(sys.stdin)["functions"].items():
    if "regressor" in name:
        row = [c.get(k, 0) for k in ("adds", "muls", "divs", "negs", "trig", "sqrt")]
        other, total = c.get("other_calls", 0), c["total"]
        print(f"| {label} | armgen stats `{name}` | " + " | ".join(map(str, row))
              + f" | | {other} | {total} |")' "$label"
}

build_generator
[ -x "$ARMGEN" ] || (cd "$ROOT" && cargo build --release -q -p arm-codegen --features cli --bin armgen)
echo "| model | tool | add | mul | div | neg | trig | sqrt | pow | other | total |"
echo "|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|"
for entry in "ur5:$ROOT/models/ur5.urdf" "panda:$ROOT/models/panda.urdf" \
             "arm3:$PEERS/models/arm3.urdf"; do
  name="${entry%%:*}"; urdf="${entry#*:}"
  log "$name: pinocchio-casadi (snapped, then as read)"
  read -r a m d n t s p o tot < <(pinocchio "$name" "$urdf")
  echo "| $name | Pinocchio-CasADi Y (n × 10n) | $a | $m | $d | $n | $t | $s | $p | $o | $tot |"
  read -r a m d n t s p o tot < <(pinocchio "${name}_as_read" "$urdf" --as-read)
  echo "| $name | Pinocchio-CasADi Y, placements as read | $a | $m | $d | $n | $t | $s | $p | $o | $tot |"
  armgen_rows "$urdf" "$name"
done
echo
echo "Pinocchio $(grep -o '"pinocchio": "[^"]*"' "$B/ur5_gen.json" | cut -d'"' -f4),"\
  "CasADi $(grep -o '"casadi": "[^"]*"' "$B/ur5_gen.json" | cut -d'"' -f4),"\
  "generator built by \`${CXX:-g++} -O1\` ($(${CXX:-g++} --version | head -1))."
