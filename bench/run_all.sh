#!/usr/bin/env bash
# Regenerates the measured figures of this repository: every file in bench/results/ is written
# by this script, stamped with the commit (plus -dirty when the tree has uncommitted changes
# outside bench/results/), the date (UTC) and the machine (kernel, CPU, cores, memory).
# README.md links these files and states no measured figure of its own.
#
# Usage: bash bench/run_all.sh [--ci-time] [PART ...]
#   PART is one or more of the parts below; without one, all of them except ci-time:
#     scaling     generation cost per joint count, UR5, Panda  (bench/scaling/run.sh)  -> scaling.md
#     c-compile   gcc -O2 time of the UR5 and Panda headers                            -> c-compile.md
#     sincos      ns per call of the double header's sincos kernel against libm
#                 (bench/sincos/sincos.c; gcc, and clang when present)                 -> sincos.md
#     rust-vs-c   ns per call of the UR5's and the Panda's emitted Rust against their emitted C,
#                 per function, in one process (bench/rust-vs-c/; gcc)             -> rust-vs-c.md
#     avr         cycles per call on the ATmega328P (bench/avr/sofyan3dof_cycles.c) and the
#                 example sketch's flash and RAM (needs avr-gcc, avr-libc, simavr, the
#                 Arduino core)                                                        -> avr.md
#     hil         armgen-hil's waypoint test, nominal and disturbed (needs the same)   -> hil.md
#     report      wall time and size of `armgen report`                                -> report.md
#     workflow    import, both experiments and report on the Panda and the UR5, and the
#                 Panda's tune (issue 23)                                              -> workflow.md
#     peers-arm3  bench/peers/run.sh (needs the peers' harness)                        -> peers-arm3.md
#     peers-urdf  bench/peers/run_urdf.sh + callgrind_urdf.sh (the harness, valgrind)  -> peers-urdf.md
#     regressor   ops of the joint-torque regressor: Pinocchio-CasADi on the UR5, the Panda and
#                 the paper's arm, and armgen's when it emits one (bench/peers/regressor_ops.sh;
#                 needs the peers' venv and opcount.py)                              -> regressor.md
#     identify    excite, the simulated excitation experiment and identify on the paper's
#                 arm and the Panda (60 s logs; the Panda's at 1 kHz)                   -> identify.md
#   --ci-time (or the part ci-time): `/usr/bin/time bash .ci/run` in a fresh clone of HEAD,
#     then the same test command again warm; slow (about ten minutes on 2 cores) and it
#     installs packages with apt-get like CI does                                      -> test-time.md
#
# A part whose tools are missing is skipped with a message, and its result file keeps the
# figures of its last run (with that run's stamp). Each file is written to a temporary file in
# bench/results/ and renamed into place, so an interrupted run leaves the previous file whole.
# No test calls this script. The peers' harness lives outside this repository:
# $ARMPEERS_DIR, by default ../shared/peers beside the checkout (see bench/peers/run.sh).
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$ROOT"
RESULTS="$ROOT/bench/results"
TARGET="${CARGO_TARGET_DIR:-$ROOT/target}"
ARMGEN="$TARGET/release/armgen"
PEERS="${ARMPEERS_DIR:-$ROOT/../shared/peers}"
mkdir -p "$RESULTS"
T="$(mktemp -d)"
trap 'rm -rf "$T"' EXIT
log() { printf '[run_all %s] %s\n' "$(date -u +%H:%M:%S)" "$*" >&2; }

# --- the stamp -------------------------------------------------------------------------------

commit() {
  local c
  c="$(git -C "$ROOT" rev-parse --short HEAD)"
  if [ -n "$(git -C "$ROOT" status --porcelain -- . ':(exclude)bench/results')" ]; then
    c="$c-dirty"
  fi
  echo "$c"
}

machine() {
  local cpu mem
  cpu="$(awk -F': ' '/^model name/{print $2; exit}' /proc/cpuinfo)"
  mem="$(awk '/MemTotal/{printf "%.0f GiB", $2 / 1048576}' /proc/meminfo)"
  echo "$(uname -srm); ${cpu:-unknown CPU}; $(nproc) cores; $mem"
}

# write_result FILE TITLE COMMAND BODY: the stamp, then BODY (a Markdown file), to
# bench/results/FILE through a temporary file and a rename.
write_result() {
  local file="$1" title="$2" command="$3" body="$4" tmp
  tmp="$(mktemp "$RESULTS/.$file.XXXXXX")"
  {
    echo "# $title"
    echo
    echo "<!-- written by bench/run_all.sh: rerun it rather than editing this file -->"
    echo "| stamp | |"
    echo "|---|---|"
    echo "| commit | $(commit) |"
    echo "| date (UTC) | $(date -u +%Y-%m-%dT%H:%M:%SZ) |"
    echo "| machine | $(machine) |"
    echo "| load average at the end (1, 5, 15 min) | $(cut -d' ' -f1-3 /proc/loadavg) |"
    echo "| command | \`$command\` |"
    echo
    cat "$body"
  } > "$tmp"
  chmod 644 "$tmp"
  mv "$tmp" "$RESULTS/$file"
  log "wrote bench/results/$file"
}

# skip PART REASON: say why a part did not run (its result file is left as it is).
skip() {
  log "$1: skipped: $2; bench/results/ keeps the figures of its last run"
  SKIPPED+=("$1")
}

# have TOOL...: every tool is on PATH.
have() {
  local t
  for t in "$@"; do command -v "$t" > /dev/null || return 1; done
}

build_armgen() {
  [ -n "${ARMGEN_BUILT:-}" ] && return
  log "cargo build --release armgen and the chain example"
  cargo build --release -q -p arm-codegen --features cli --bin armgen --example chain
  ARMGEN_BUILT=1
}

have_avr() {
  have avr-gcc avr-size pkg-config make && pkg-config --exists simavr libelf \
    && [ -f /usr/share/arduino/hardware/arduino/avr/cores/arduino/Arduino.h ]
}

# --- the parts -------------------------------------------------------------------------------

part_scaling() {
  local sizes=(3 4 5 6 7 8 9 10 12 15 20 25 30 48)
  build_armgen
  log "scaling: bench/scaling/run.sh ${sizes[*]}"
  {
    echo "Wall time (best of three), its CPU time (user + sys) and peak RSS of"
    echo "\`armgen emit MODEL --c\` (release build), the header's size, and the operations of each"
    echo "function (\`armgen stats --json\`). Wall times grow with the machine's load (in the"
    echo "stamp); CPU times much less."
    echo "\"chain N\" is \`codegen/examples/chain.rs N\`: a spatial chain of N joints with axes"
    echo "z, y, x in turn and full inertias. 48 joints is the model limit (\`MAX_JOINTS\`)."
    echo
    bash bench/scaling/run.sh "${sizes[@]}"
  } > "$T/scaling.md"
  write_result scaling.md "Generation cost: joint count, UR5, Panda" \
    "bash bench/scaling/run.sh ${sizes[*]}" "$T/scaling.md"
}

part_c_compile() {
  have gcc || { skip c-compile "gcc is missing"; return; }
  build_armgen
  local model name
  {
    echo "Wall time of \`gcc -std=c99 -O2 -c\` (best of three) and its CPU time (user + sys) on"
    echo "one file that includes the double header and takes the address of every function it"
    echo "declares, so that each is compiled; and the header's size. Wall times grow with the"
    echo "machine's load (in the stamp); CPU times much less."
    echo
    echo "| model | gcc -O2 wall (s) | CPU (s) | header (kB) | functions |"
    echo "|---|---:|---:|---:|---:|"
    for model in ur5 panda; do
      "$ARMGEN" emit "models/$model.urdf" --c "$T/$model.h" > /dev/null 2>&1
      {
        echo "#include \"$model.h\""
        echo "void (*volatile armgen_every_function[])(void) = {"
        grep -oE "^static inline [a-z]+ ${model}_[a-z0-9_]+\(" "$T/$model.h" \
          | sed -E 's/.* ([a-z0-9_]+)\($/    (void (*)(void))\1,/' | awk '!seen[$0]++'
        echo "};"
      } > "$T/${model}_all.c"
      local best="" cpu="" s u y
      for _ in 1 2 3; do
        /usr/bin/time -f "%e %U %S" -o "$T/time" gcc -std=c99 -O2 -I"$T" -c "$T/${model}_all.c" -o "$T/$model.o"
        read -r s u y < "$T/time"
        if [ -z "$best" ] || awk -v a="$s" -v b="$best" 'BEGIN{exit !(a<b)}'; then
          best="$s"; cpu="$(awk -v u="$u" -v y="$y" 'BEGIN{print u + y}')"
        fi
      done
      name="$(grep -cE "^    \(void" "$T/${model}_all.c")"
      echo "| $model | $best | $cpu | $(( $(stat -c %s "$T/$model.h") / 1000 )) | $name |"
    done
    echo
    echo "gcc: \`$(gcc --version | head -1)\`"
  } > "$T/c-compile.md"
  write_result c-compile.md "Compile time of the UR5 and Panda headers" \
    "bash bench/run_all.sh c-compile" "$T/c-compile.md"
}

part_sincos() {
  have gcc || { skip sincos "gcc is missing"; return; }
  build_armgen
  mkdir -p "$T/sincos"
  "$ARMGEN" emit models/sofyan3dof.ron --c "$T/sincos/sofyan3dof.h" > /dev/null 2>&1
  local compilers=("gcc -O3" "gcc -O3 -mavx2" "gcc -O3 -march=native") cc kernel libm
  have clang && compilers+=("clang -O3" "clang -O3 -march=native")
  log "sincos: bench/sincos/sincos.c with ${#compilers[@]} compilers/flags"
  {
    echo "ns per call of the paper's arm's \`sofyan3dof_sincos\` (the double header's kernel) on six"
    echo "angles, against libm's \`sin\` and \`cos\` (the same header with \`-DARMGEN_LIBM_TRIG\`):"
    echo "\`bench/sincos/sincos.c\`, best of seven runs of 2 000 000 calls, one process at a time."
    echo "Figures in ns depend on the machine's load (in the stamp)."
    echo
    echo "| compiler and flags | kernel (ns) | libm (ns) |"
    echo "|---|---:|---:|"
    for cc in "${compilers[@]}"; do
      $cc -std=c99 -I"$T/sincos" -DHEADER='"sofyan3dof.h"' -DPREFIX=sofyan3dof \
        bench/sincos/sincos.c -o "$T/sincos/kernel" -lm
      $cc -std=c99 -I"$T/sincos" -DHEADER='"sofyan3dof.h"' -DPREFIX=sofyan3dof -DARMGEN_LIBM_TRIG \
        bench/sincos/sincos.c -o "$T/sincos/libm" -lm
      kernel="$("$T/sincos/kernel")"
      libm="$("$T/sincos/libm")"
      echo "| \`$cc\` | $kernel | $libm |"
    done
    echo
    echo "gcc: \`$(gcc --version | head -1)\`"
    have clang && echo "clang: \`$(clang --version | head -1)\`"
    echo "\`-march=native\` here: $(gcc -march=native -Q --help=target 2>/dev/null | awk '$1 == "-march=" {print $2; exit}')"
  } > "$T/sincos.md"
  write_result sincos.md "The C headers' sincos kernel against libm" \
    "bash bench/run_all.sh sincos" "$T/sincos.md"
}

part_avr() {
  have_avr || { skip avr "needs gcc-avr, avr-libc, binutils-avr, libsimavr-dev, libelf-dev, pkg-config and arduino-core-avr"; return; }
  build_armgen
  mkdir -p "$T/avr"
  "$ARMGEN" emit models/sofyan3dof.ron --c "$T/avr/sofyan3dof.h" --real f32 > /dev/null 2>&1
  log "avr: tools/avr-cycles on bench/avr/sofyan3dof_cycles.c"
  AVR_CYCLES_CACHE="$T/avr-cycles-cache" bash tools/avr-cycles/avr-cycles -O Os \
    bench/avr/sofyan3dof_cycles.c -- -I"$T/avr" > "$T/cycles.txt" 2>&1 \
    || { cat "$T/cycles.txt" >&2; log "avr: avr-cycles failed"; FAILED+=(avr); return; }
  log "avr: the example sketch (tools/arduino-build/Makefile)"
  make -s -f tools/arduino-build/Makefile SKETCH=generated/c/sofyan3dof/sofyan3dof.ino \
    OUT="$T/sketch" > "$T/sketch.txt" 2>&1 \
    || { cat "$T/sketch.txt" >&2; log "avr: the sketch does not build"; FAILED+=(avr); return; }
  local text data bss
  read -r text data bss _ < <(avr-size "$T/sketch/sofyan3dof.elf" | sed -n 2p)
  {
    echo "CPU cycles per call of the paper's arm's float header on the ATmega328P (avr-gcc -Os,"
    echo "simavr), min..max and mean over the waypoint and step-test states of"
    echo "\`bench/avr/sofyan3dof_cycles.c\`; \"budget\" is the label's limit, which"
    echo "\`cycle_budgets_on_the_atmega328p\` (tests/tests/it/avr_cycles.rs) asserts. 16 MHz: 16"
    echo "cycles per µs."
    echo
    echo "| function | cycles (min..max) | mean | budget |"
    echo "|---|---:|---:|---:|"
    # "  label   min..max cycles  t us  n=N  mean=M  [budget B: met]" (or "N cycles" for one)
    grep -E '^  .* cycles  ' "$T/cycles.txt" | sed -E 's/^  //' | awk '
      {
        i = 1; label = ""
        while ($i !~ /^[0-9]+(\.\.[0-9]+)?$/ || $(i + 1) != "cycles") { label = label (label == "" ? "" : " ") $i; i++ }
        range = $i; mean = ""; budget = ""
        for (j = i; j <= NF; j++) {
          if ($j ~ /^mean=/) { mean = substr($j, 6) }
          if ($j == "budget") { budget = $(j + 1); sub(":", "", budget) }
        }
        printf "| %s | %s | %s | %s |\n", label, range, mean, budget
      }'
    echo
    echo "The example sketch \`generated/c/sofyan3dof/sofyan3dof.ino\` built with"
    echo "\`tools/arduino-build/Makefile\` (avr-size of the ELF): $((text + data)) B of flash,"
    echo "$((data + bss)) B of static RAM (the Uno: 32 256 B and 2 048 B)."
    echo
    echo "avr-gcc: \`$(avr-gcc --version | head -1)\`"
  } > "$T/avr.md"
  write_result avr.md "The paper's arm on the ATmega328P: cycles, flash, RAM" \
    "bash bench/run_all.sh avr" "$T/avr.md"
}

part_hil() {
  have_avr || { skip hil "needs gcc-avr, avr-libc, binutils-avr, libsimavr-dev, libelf-dev, pkg-config and arduino-core-avr"; return; }
  log "hil: cargo build --release -p armgen-hil"
  cargo build --release -q -p armgen-hil
  local hil="$TARGET/release/armgen-hil" rc
  {
    echo "\`armgen-hil models/sofyan3dof.ron --experiment waypoints [--disturbed]\` (release"
    echo "build): the example sketch on the simulated ATmega328P against the simulated arm. What"
    echo "the runner checks (1 cm, no deadline miss, 1 mm from the host run) is asserted by"
    echo "\`tools/hil/tests/hil.rs\`; the figures below are one run's."
    for flags in "" "--disturbed"; do
      echo
      echo "## waypoints${flags:+ $flags}"
      echo
      echo '```text'
      rc=0
      /usr/bin/time -f "wall time %e s" -o "$T/hil.time" \
        "$hil" models/sofyan3dof.ron --experiment waypoints $flags > "$T/hil.txt" 2>&1 || rc=$?
      cat "$T/hil.txt"
      cat "$T/hil.time"
      echo "exit $rc"
      echo '```'
    done
  } > "$T/hil.md"
  write_result hil.md "Firmware in the loop: the waypoint test" \
    "bash bench/run_all.sh hil" "$T/hil.md"
}

part_report() {
  build_armgen
  log "report: armgen report (the paper's arm)"
  /usr/bin/time -f "%e %M" -o "$T/report.time" "$ARMGEN" report --out "$T/report" --quiet > /dev/null
  local s kb hil
  read -r s kb < "$T/report.time"
  if grep -q '^## [0-9]*\. Firmware in the loop (`armgen-hil`)' "$T/report/report.md"; then
    hil="with its firmware-in-the-loop section (armgen-hil found)"
  else
    hil="without its firmware-in-the-loop section (armgen-hil not found)"
  fi
  {
    echo "\`armgen report --out DIR --quiet\` on the paper's arm (release build), $hil:"
    echo "$s s of wall time, $((kb / 1024)) MB peak RSS."
    echo
    echo "| file | bytes |"
    echo "|---|---:|"
    (cd "$T/report" && for f in *; do echo "| $f | $(stat -c %s "$f") |"; done)
    echo "| total | $(cat "$T/report"/* | wc -c) |"
  } > "$T/report.md"
  write_result report.md "The report: time and size" "bash bench/run_all.sh report" "$T/report.md"
}

# time_row LABEL COMMAND...: one table row, the command's wall and user time (s) and peak RSS.
time_row() {
  local label="$1"; shift
  /usr/bin/time -f "%e %U %M" -o "$T/row.time" "$@" > /dev/null 2> "$T/row.err" \
    || { tail -5 "$T/row.err" >&2; log "${PART:-workflow}: $label failed"; FAILED+=("${PART:-workflow}"); return; }
  local s u kb
  read -r s u kb < "$T/row.time"
  echo "| $label | $s | $u | $((kb / 1024)) |"
}

part_workflow() {
  build_armgen
  log "workflow: the Panda and the UR5 from their URDFs through import, experiments, tune, report"
  local d="$T/workflow"
  mkdir -p "$d"
  {
    echo "The controller workflow on imported arms (release build; armgen-hil not used:"
    echo "\`ARMGEN_HIL=/nonexistent\`). Each command once; wall and user (CPU) seconds."
    echo
    echo "| command | wall (s) | user (s) | peak RSS (MB) |"
    echo "|---|---:|---:|---:|"
    for arm in panda ur5; do
      time_row "\`armgen import models/$arm.urdf --out $arm.ron\` (scaffolds the controller)" \
        "$ARMGEN" import "models/$arm.urdf" --out "$d/$arm.ron"
      time_row "\`armgen simulate $arm.ron --experiment step\`" \
        "$ARMGEN" simulate "$d/$arm.ron" --experiment step
      time_row "\`armgen simulate $arm.ron --experiment waypoints\`" \
        "$ARMGEN" simulate "$d/$arm.ron" --experiment waypoints
      time_row "\`armgen report $arm.ron --out DIR --quiet\`" \
        env ARMGEN_HIL=/nonexistent "$ARMGEN" report "$d/$arm.ron" --out "$d/report-$arm" --quiet
    done
    time_row "\`armgen tune models/specs/panda.ron --spec models/specs/panda_step.ron\`" \
      "$ARMGEN" tune models/specs/panda.ron --spec models/specs/panda_step.ron
  } > "$T/workflow.md"
  write_result workflow.md "The controller workflow on the Panda and the UR5" \
    "bash bench/run_all.sh workflow" "$T/workflow.md"
}

part_identify() {
  build_armgen
  log "identify: excite, simulate --experiment excitation, identify (paper arm, Panda)"
  local d="$T/identify" PART=identify
  mkdir -p "$d"
  local paper="--payload 0.05 --mass-scale 1.2,0.8,1.2 --armature 2e-4,2e-4,2e-4 --encoder-bits 12 --torque-noise 0.005"
  local panda="--payload 0.5 --encoder-bits 16 --torque-noise 0.05"
  {
    echo "Identification on the paper's arm (log at its 100 Hz controller rate) and the Panda"
    echo "(no controller section: 1 kHz), each log 60 s, the true arm as the flags say (release"
    echo "build). Each command once; wall and user (CPU) seconds."
    echo
    echo "| command | wall (s) | user (s) | peak RSS (MB) |"
    echo "|---|---:|---:|---:|"
    for arm in sofyan3dof panda; do
      local m="models/$arm.ron" flags="$paper"
      [ "$arm" = panda ] && { m="models/panda.urdf"; flags="$panda"; }
      time_row "\`armgen excite $m --out traj.csv\`" "$ARMGEN" excite "$m" --out "$d/$arm-traj.csv"
      # shellcheck disable=SC2086
      time_row "\`armgen simulate $m --experiment excitation … --duration 60 $flags\`" \
        "$ARMGEN" simulate "$m" --experiment excitation --trajectory "$d/$arm-traj.csv" \
        --log "$d/$arm-log.csv" --duration 60 $flags
      time_row "\`armgen identify $m --data log.csv --out identified.ron\` ($(($(wc -l < "$d/$arm-log.csv") - 2)) samples)" \
        "$ARMGEN" identify "$m" --data "$d/$arm-log.csv" --out "$d/$arm-identified.ron"
    done
  } > "$T/identify.md"
  write_result identify.md "Identification: excite, a simulated excitation, identify" \
    "bash bench/run_all.sh identify" "$T/identify.md"
}

have_peers() {
  [ -f "$PEERS/harness/build_bench.sh" ] && [ -f "$PEERS/run_all.sh" ]
}

part_peers_arm3() {
  have_peers || { skip peers-arm3 "the peers' harness is not at $PEERS (set ARMPEERS_DIR)"; return; }
  local b="${PEERS_BUILD:-/tmp/armpeers-build}"
  log "peers-arm3: bench/peers/run.sh (log: $T/peers-arm3.log)"
  ARMPEERS_DIR="$PEERS" bash bench/peers/run.sh > "$T/peers-arm3.log" 2>&1 \
    || { tail -30 "$T/peers-arm3.log" >&2; log "peers-arm3: run.sh failed"; FAILED+=(peers-arm3); return; }
  {
    echo "armgen's C for the paper's arm against the peer baselines (ns/call, ops), from"
    echo "\`bench/peers/run.sh\` (its \`results.py\` tables, verbatim)."
    echo
    cat "$b/armgen_arm3_results.md"
  } > "$T/peers-arm3.md"
  write_result peers-arm3.md "armgen against the peers on the paper's arm" \
    "bash bench/peers/run.sh" "$T/peers-arm3.md"
}

part_peers_urdf() {
  have_peers || { skip peers-urdf "the peers' harness is not at $PEERS (set ARMPEERS_DIR)"; return; }
  have valgrind || { skip peers-urdf "valgrind is missing"; return; }
  log "peers-urdf: bench/peers/run_urdf.sh (log: $T/peers-urdf.log)"
  ARMPEERS_DIR="$PEERS" BENCH_PREFIX="${BENCH_PREFIX:-taskset -c 1}" ROUNDS="${ROUNDS:-9}" \
    bash bench/peers/run_urdf.sh > "$T/urdf.md" 2> "$T/peers-urdf.log" \
    || { tail -30 "$T/peers-urdf.log" >&2; log "peers-urdf: run_urdf.sh failed"; FAILED+=(peers-urdf); return; }
  log "peers-urdf: bench/peers/callgrind_urdf.sh"
  ARMPEERS_DIR="$PEERS" bash bench/peers/callgrind_urdf.sh > "$T/callgrind.md" 2>> "$T/peers-urdf.log" \
    || { tail -30 "$T/peers-urdf.log" >&2; log "peers-urdf: callgrind_urdf.sh failed"; FAILED+=(peers-urdf); return; }
  {
    echo "armgen's C for the UR5 and the Panda against CasADi and Pinocchio-CasADi: ns/call and"
    echo "ops (\`bench/peers/run_urdf.sh\`), then instructions per call"
    echo "(\`bench/peers/callgrind_urdf.sh\`), verbatim."
    echo
    cat "$T/urdf.md"
    echo
    echo "## Instructions per call (callgrind)"
    echo
    cat "$T/callgrind.md"
  } > "$T/peers-urdf.md"
  write_result peers-urdf.md "armgen against CasADi and Pinocchio-CasADi on the UR5 and the Panda" \
    "BENCH_PREFIX=\"taskset -c 1\" ROUNDS=9 bash bench/peers/run_urdf.sh; bash bench/peers/callgrind_urdf.sh" \
    "$T/peers-urdf.md"
}

part_regressor() {
  [ -f "$PEERS/opcount.py" ] || { skip regressor "the peers' opcount.py is not at $PEERS (set ARMPEERS_DIR)"; return; }
  [ -x "${ARMPEERS_VENV:-$HOME/.cache/armpeers-venv}/bin/python" ] \
    || { skip regressor "the peers' venv is missing (run $PEERS/setup.sh)"; return; }
  have g++ || { skip regressor "g++ is missing"; return; }
  build_armgen
  log "regressor: bench/peers/regressor_ops.sh (log: $T/regressor.log)"
  ARMPEERS_DIR="$PEERS" ARMGEN="$ARMGEN" bash bench/peers/regressor_ops.sh > "$T/ops.md" 2> "$T/regressor.log" \
    || { tail -30 "$T/regressor.log" >&2; log "regressor: regressor_ops.sh failed"; FAILED+=(regressor); return; }
  {
    echo "Operations of the joint-torque regressor Y(q, q̇, q̈) (τ = Y π), counted by the peers'"
    echo "\`opcount.py\` on generated C: Pinocchio's \`computeJointTorqueRegressor\` instantiated on"
    echo "\`casadi::SX\` (\`bench/peers/regressor_casadi.cpp\`, cse on, CodeGenerator; the function"
    echo "body \`casadi_f0\`), its values checked against Pinocchio in double at a seeded state; and"
    echo "armgen's regressor functions from \`armgen emit MODEL --c --identification\` (the sines and cosines of its"
    echo "sincos kernel counted as calls), plus armgen's own counts (\`armgen stats --json\`)."
    echo
    echo "Pinocchio's Y has 10 columns per joint (m, m·c, inertia about the joint frame's origin);"
    echo "armgen's Y has 13 (the ten, then viscous and Coulomb friction and armature, whose columns"
    echo "are q̇_j, tanh(q̇_j/ε), q̈_j on row j: n tanh calls and no other operation) and its base"
    echo "regressor Y_b fewer. \"Placements as read\": the URDF's joint rotations unsnapped (the UR5's"
    echo "1.57079632679, the Panda's cos(π/2) = 6e-17 stay as live terms); the first row of each model"
    echo "snaps them as armgen does. Models: \`models/ur5.urdf\`, \`models/panda.urdf\`, the peers'"
    echo "\`models/arm3.urdf\` (the paper's arm as a URDF). A row saying \"no regressor in this"
    echo "build\" marks where armgen's Y and Y_b go once \`armgen emit\` has them."
    echo
    cat "$T/ops.md"
  } > "$T/regressor.md"
  write_result regressor.md "Operations of the joint-torque regressor: armgen and Pinocchio-CasADi" \
    "bash bench/run_all.sh regressor" "$T/regressor.md"
}

part_rust_vs_c() {
  have gcc || { skip rust-vs-c "gcc is missing"; return; }
  log "rust-vs-c: cargo build --release in bench/rust-vs-c (the UR5's and the Panda's Rust and C)"
  (cd bench/rust-vs-c && env -u CARGO_TARGET_DIR cargo build --release -q) >&2
  local run=(bench/rust-vs-c/target/release/armgen-bench-rust-vs-c)
  have taskset && run=(taskset -c 1 "${run[@]}")
  {
    echo "ns per call of each function of the UR5 and the Panda, the emitted Rust (\`armgen emit"
    echo "--rust\`, release, opt-level 3) against the emitted C (\`armgen emit --c\`, \`cc -O2\`) in one"
    echo "process behind the same black-boxed inputs: 31 rounds of about 2 ms per side, alternating"
    echo "which goes first, the median ns of each and the median of the rounds' ratios. The C side"
    echo "is called through an \`extern \"C\"\` wrapper that also fills an output array (a few ns)."
    echo "Pinned to one CPU with taskset where it exists (\`bench/rust-vs-c/\`)."
    echo
    "${run[@]}"
    echo
    echo "C compiler: \`$(cc --version | head -1)\`; rustc: \`$(rustc --version)\`"
  } > "$T/rust-vs-c.md"
  write_result rust-vs-c.md "Emitted Rust against emitted C, per function" \
    "bash bench/run_all.sh rust-vs-c" "$T/rust-vs-c.md"
}

part_ci_time() {
  local clone="$T/clone" s tests warm
  log "ci-time: a fresh clone of HEAD, then /usr/bin/time bash .ci/run (slow)"
  git clone -q "$ROOT" "$clone"
  (cd "$clone" && env -u CARGO_TARGET_DIR /usr/bin/time -f "%e" -o "$T/ci.time" bash .ci/run) \
    > "$T/ci.log" 2>&1 || { tail -30 "$T/ci.log" >&2; log "ci-time: .ci/run failed"; FAILED+=(ci-time); return; }
  s="$(cat "$T/ci.time")"
  tests="$(grep -oE 'test result: [a-z]+\. [0-9]+ passed' "$T/ci.log" | awk '{n += $4} END {print n + 0}')"
  log "ci-time: the same test command again, warm"
  (cd "$clone" && env -u CARGO_TARGET_DIR ARMGEN_REQUIRE_AVR=1 ARMGEN_REQUIRE_CLANG=1 \
    /usr/bin/time -f "%e" -o "$T/warm.time" cargo test --workspace --no-fail-fast) > "$T/warm.log" 2>&1 \
    || { tail -30 "$T/warm.log" >&2; log "ci-time: the warm run failed"; FAILED+=(ci-time); return; }
  warm="$(cat "$T/warm.time")"
  {
    echo "| measurement | wall time (s) |"
    echo "|---|---:|"
    echo "| \`bash .ci/run\` in a fresh clone (cold: compiles everything, runs $tests tests) | $s |"
    echo "| \`cargo test --workspace --no-fail-fast\` again, nothing changed (warm) | $warm |"
    echo
    echo "The crates were already in cargo's download cache and the apt packages installed (a"
    echo "fresh machine also downloads them). The warm run sets the \`ARMGEN_REQUIRE_*\` variables"
    echo "as \`.ci/run\` does."
  } > "$T/test-time.md"
  write_result test-time.md "Test time" "bash bench/run_all.sh --ci-time" "$T/test-time.md"
}

# --- main ------------------------------------------------------------------------------------

ALL=(scaling c-compile sincos rust-vs-c avr hil report workflow identify peers-arm3 peers-urdf regressor)
parts=()
for a in "$@"; do
  case "$a" in
    --ci-time) parts+=(ci-time) ;;
    -h|--help) sed -n '2,/^set -euo/p' "$0" | sed '$d; s/^# \{0,1\}//'; exit 0 ;;
    scaling|c-compile|sincos|rust-vs-c|avr|hil|report|workflow|identify|peers-arm3|peers-urdf|regressor|ci-time) parts+=("$a") ;;
    *) echo "run_all.sh: unknown part \`$a\` (parts: ${ALL[*]} ci-time; see --help)" >&2; exit 2 ;;
  esac
done
# --ci-time alone adds it to the default parts; named parts run alone.
if [ ${#parts[@]} -eq 0 ] || { [ ${#parts[@]} -eq 1 ] && [ "${parts[0]}" = ci-time ] && [ $# -eq 1 ]; }; then
  parts=("${ALL[@]}" "${parts[@]}")
fi
SKIPPED=()
FAILED=()
for p in "${parts[@]}"; do
  "part_${p//-/_}"
done
[ ${#SKIPPED[@]} -eq 0 ] || log "skipped: ${SKIPPED[*]}"
[ ${#FAILED[@]} -eq 0 ] || { log "failed: ${FAILED[*]}"; exit 1; }
log "done: bench/results/"
