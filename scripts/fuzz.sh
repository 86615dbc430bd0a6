#!/usr/bin/env bash
# Coverage-guided fuzzing of every mcplan reader (issue 23): libFuzzer through cargo-fuzz on
# the stable toolchain, `--sanitizer none` (AddressSanitizer needs nightly's -Zsanitizer; safe
# Rust needs it least, and a panic, an abort, a hang or an allocation past the limit is still
# caught). Usage: scripts/fuzz.sh SECONDS [READER...]   (each reader runs SECONDS)
#
# Readers: urdf profile c3d bvh trc motive csv deepmimic mapping scene sequence ik_problem
# plan_settings sim_settings plan_folder (crates/mcplan-cli/tests/hostile_input/mod.rs).
# Every input must end in success or a one-line error; the listed mutations (truncation inside
# a structure, counts larger than the file, non-finite physical values, unknown units, short
# rows) must be refused. Limits per input: 10 s (-timeout), 2 GiB resident (-rss_limit_mb),
# and 4 GiB of address space for the whole process (RLIMIT_AS, `ulimit -v`): an allocation
# beyond it aborts, which libFuzzer reports as a crash with the input that caused it.
# Findings land in fuzz/artifacts/readers/; make each a regression test in tests/hostile.rs.
# Prints one line per reader: runs, coverage, corpus size, and the verdict.
set -euo pipefail
cd "$(dirname "$0")/.."

seconds=${1:?usage: scripts/fuzz.sh SECONDS [READER...]}
shift
readers=("$@")
if [ ${#readers[@]} -eq 0 ]; then
  readers=(urdf profile c3d bvh trc motive csv deepmimic mapping scene sequence ik_problem plan_settings sim_settings plan_folder)
fi

if ! command -v cargo-fuzz > /dev/null; then
  cargo install cargo-fuzz --locked --version 0.13.2
fi
cargo fuzz build --sanitizer none --release readers
binary=fuzz/target/x86_64-unknown-linux-gnu/release/readers

status=0
for reader in "${readers[@]}"; do
  corpus=fuzz/corpus/$reader
  mkdir -p "$corpus" fuzz/artifacts/readers
  # Seeds: each mutation class once on each seed file (byte 0 odd: mutate a shipped seed).
  for class in 0 1 2 3 4 5 6 7; do
    for seed in 0 1; do
      printf "\\x01\\x$(printf %02x $seed)\\x$(printf %02x $class)\\x2a\\x00\\x00\\x00\\x03\\x00" > "$corpus/seed-$class-$seed"
    done
  done
  # And a shipped file as it is (byte 0 even: the rest is the file), cut to -max_len.
  case $reader in
    urdf) raw=assets/models/coman/coman_no_forearms_capsules.urdf ;;
    profile) raw=assets/models/coman/coman.toml ;;
    c3d) raw=assets/mocap/cmu_85_12_breakdance_long.c3d ;;
    bvh) raw=assets/mocap/cmu_05_11_dance_dazfriendly.bvh ;;
    trc) raw=assets/mocap/opensim_gait2392_subject01_walk1.trc ;;
    motive) raw=assets/mocap/optitrack_motive_v121_sample_take.csv ;;
    deepmimic) raw=assets/mocap/deepmimic/humanoid3d_crawl.txt ;;
    mapping) raw=assets/mappings/cmu41_c3d.toml ;;
    scene) raw=assets/scenes/thesis_simulation.toml ;;
    sequence) raw=demos/climb_box.toml ;;
    ik_problem) raw=examples/ik/standing.json ;;
    *) raw= ;;
  esac
  if [ -n "$raw" ]; then
    { printf '\x00'; head -c 65535 "$raw"; } > "$corpus/raw"
  fi
  log=fuzz/artifacts/readers/$reader.log
  set +e
  (
    ulimit -v $((4 << 20))
    MCPLAN_FUZZ_READER=$reader "$binary" "$corpus" \
      -max_total_time="$seconds" -timeout=10 -rss_limit_mb=2048 -max_len=65536 \
      -artifact_prefix=fuzz/artifacts/readers/$reader- -print_final_stats=1
  ) > "$log" 2>&1
  code=$?
  set -e
  runs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$log" | tail -1)
  cov=$(grep -o 'cov: [0-9]*' "$log" | tail -1 | cut -d' ' -f2)
  files=$(ls "$corpus" | wc -l)
  if [ $code -eq 0 ]; then
    verdict=ok
  else
    verdict="FOUND (exit $code, see $log)"
    status=1
  fi
  echo "$reader: ${runs:-?} inputs in ${seconds} s, coverage ${cov:-?}, corpus $files: $verdict"
done
exit $status
