#!/usr/bin/env bash
# Side-by-side AR-DESPOT: this crate's planner against the C++ AdaCompNUS/despot, at equal trial
# budgets, one thread each, in interleaved pairs (C++, then ours), on Tag, RockSample(7,8),
# RockSample(11,11) and LaserTag (on the same floor: ours writes its map as the C++ parameter
# file) with the C++ examples' default bounds and settings (K = 500, D = 90, γ = 0.95,
# ξ = 0.95; Tag and LaserTag λ = 0.01, RockSample λ = 0).
#
#   scripts/compare_cpp.sh DESPOT_SOURCE [TRIALS] [RUNS] [PAIRS]
#
# DESPOT_SOURCE is a checkout of https://github.com/AdaCompNUS/despot. The script copies it to
# $WORK (default /tmp/cardespot-cpp; delete it, or set WORK, to rebuild from another source),
# applies scripts/despot-trial-cap.patch (the search loop in src/solver/despot.cpp also stops
# after $DESPOT_MAX_TRIALS trials, and prints each search's trial count and model steps to
# stderr, the steps counted at the `Step` calls of a search: expansion and the default policy's
# rollouts (and `DESPOT::Evaluate`, which these runs do not call); nothing else changes), builds it with -DCMAKE_BUILD_TYPE=Release (its CMake sets no build type), builds our
# `benchmarks` example in release mode, and prints, per problem and pair: mean discounted
# return ± SE, total trials, process CPU seconds, trials per CPU-second, model steps of the
# searches and their millions per CPU-second, and peak RSS, then the ratios ours / C++ (min /
# median / max over the pairs). PROBLEMS (default "tag rs78 rs1111
# lasertag") chooses the problems; SECOND_RUNS=N (N ≥ 2) adds, per problem, N episodes per side at 1 s
# per step and their trials per step. Needs cmake, g++, make, patch and GNU time
# (/usr/bin/time).
set -euo pipefail

src=${1:?usage: scripts/compare_cpp.sh DESPOT_SOURCE [TRIALS] [RUNS] [PAIRS]}
trials=${2:-200}
runs=${3:-10}
pairs=${4:-3}
work=${WORK:-/tmp/cardespot-cpp}
# Our evaluations report a mean ± SE, which needs two episodes.
if [ "$runs" -lt 2 ] || { [ "${SECOND_RUNS:-0}" -ne 0 ] && [ "${SECOND_RUNS:-0}" -lt 2 ]; }; then
  echo "RUNS and SECOND_RUNS must be at least 2 (a standard error needs two episodes)" >&2
  exit 2
fi
repo=$(cd "$(dirname "$0")/.." && pwd)

echo "machine: $(nproc) cores, load $(cut -d' ' -f1-3 /proc/loadavg); trials/step $trials, runs $runs, pairs $pairs" >&2

# 1. The C++ planner, with a trial cap.
if [ ! -f "$work/.built" ]; then
  rm -rf "$work" && mkdir -p "$work"
  cp -r "$src"/. "$work"/
  rm -rf "$work/build"
  patch -s -p1 -d "$work" <"$repo/scripts/despot-trial-cap.patch" \
    || { echo "could not apply scripts/despot-trial-cap.patch to $work" >&2; exit 1; }
  mkdir -p "$work/build"
  (cd "$work/build" && cmake -DCMAKE_BUILD_TYPE=Release -DCMAKE_POLICY_VERSION_MINIMUM=3.5 .. >build.log 2>&1 \
    && make -j"$(nproc)" despot_tag despot_rock_sample despot_laser_tag >>build.log 2>&1) \
    || { echo "the C++ build failed: see $work/build/build.log" >&2; exit 1; }
  touch "$work/.built"
fi
cpp_tag="$work/build/examples/cpp_models/tag/despot_tag"
cpp_rs="$work/build/examples/cpp_models/rock_sample/despot_rock_sample"
cpp_lt="$work/build/examples/cpp_models/tag/despot_laser_tag"
problems=${PROBLEMS:-tag rs78 rs1111 lasertag}

# 2. Ours.
(cd "$repo" && cargo build --release --example benchmarks >"$work/ours-build.log" 2>&1) \
  || { echo "cargo build failed: see $work/ours-build.log" >&2; exit 1; }
ours="$repo/target/release/examples/benchmarks"
"$ours" --write-cpp-map "$work/lasertag.map"

# Runs a command under GNU time: its output in $1.stdout and $1.stderr, and "user system
# peak-kB" in $1.time.
timed() {
  local out=$1; shift
  /usr/bin/time -f "%U %S %M" -o "$out.time" "$@" >"$out.stdout" 2>"$out.stderr"
}

row() { # problem side pair return se trials cpu rss steps
  printf '| %s | %s | %s | %s ± %s | %s | %.2f | %.1f | %s | %.1f | %.0f |\n' "$1" "$2" "$3" "$4" "$5" \
    "$6" "$7" "$(echo "$6 / $7" | bc -l)" "$9" "$(echo "$9 / $7 / 1000000" | bc -l)" \
    "$(echo "$8 / 1024" | bc -l)"
}

# The C++ command for problem $1, $2 episodes, $3 seconds per step, seed $4, in the array `cmd`.
cpp_cmd() {
  case $1 in
    tag) cmd=("$cpp_tag" --runs "$2" -t "$3" -p 0.01 -r "$4" --silence) ;;
    rs78) cmd=("$cpp_rs" --size 7 --number 8 --runs "$2" -t "$3" -r "$4" --silence) ;;
    rs1111) cmd=("$cpp_rs" --size 11 --number 11 --runs "$2" -t "$3" -r "$4" --silence) ;;
    lasertag) cmd=("$cpp_lt" -m "$work/lasertag.map" --runs "$2" -t "$3" -p 0.01 -r "$4" --silence) ;;
    *) echo "unknown problem $1 (use tag, rs78, rs1111, lasertag)" >&2; exit 1 ;;
  esac
}

# The mean ± SE, trials per step, steps per episode and model steps per step of our example's
# result row in $1.
ours_row() {
  local line
  line=$(grep -E '^\| (Tag|LaserTag|RockSample\(7,8\)|RockSample\(11,11\)) \| AR-DESPOT' "$1" | head -1) \
    || { echo "no result row in our output $1" >&2; exit 1; }
  echo "$line" | awk -F'|' '{ split($4, a, "±"); gsub(/ /, "", a[1]); gsub(/ /, "", a[2]);
    gsub(/ /, "", $6); gsub(/ /, "", $9); gsub(/ /, "", $12); print a[1], a[2], $6, $9, $12 }'
}

tmp=$(mktemp -d)
echo "| problem | side | pair | return ± SE | trials | CPU s | trials per CPU-s | model steps | M model steps per CPU-s | peak RSS (MB) |"
echo "|---|---|---|---|---|---|---|---|---|---|"
declare -A ratio_speed ratio_steps ratio_rss
for problem in $problems; do
  for pair in $(seq 1 "$pairs"); do
    seed=$((41 + pair))
    # C++: a time budget far above what the cap needs, the cap in the environment.
    cpp_cmd "$problem" "$runs" 1000 "$seed"
    DESPOT_MAX_TRIALS=$trials timed "$tmp/cpp" "${cmd[@]}"
    read -r cu cs crss <"$tmp/cpp.time"
    ccpu=$(echo "$cu + $cs" | bc -l)
    ctrials=$(awk '$1 == "trials" { s += $2 } END { print s + 0 }' "$tmp/cpp.stderr")
    csteps=$(awk '$1 == "steps" { s += $2 } END { printf "%.0f", s }' "$tmp/cpp.stderr")
    read -r cret cse < <(sed -n 's/^Average total discounted reward (stderr) = \([-0-9.e]*\) (\([-0-9.e]*\)).*/\1 \2/p' "$tmp/cpp.stdout") \
      || { echo "no return line in the C++ output:" >&2; tail -5 "$tmp/cpp.stdout" >&2; exit 1; }
    row "$problem" "C++" "$pair" "$cret" "$cse" "$ctrials" "$ccpu" "$crss" "$csteps"
    # Ours: one thread, the same trial budget.
    timed "$tmp/ours" "$ours" --problems "$problem" --trials "$trials" --runs "$runs" --threads 1 --seed "$seed"
    read -r ou os orss <"$tmp/ours.time"
    ocpu=$(echo "$ou + $os" | bc -l)
    # The example's table row: | name | planner | mean ± se | published | trials/step | time | max | steps/episode | ...
    read -r oret ose tps spe msps < <(ours_row "$tmp/ours.stdout")
    otrials=$(echo "$tps * $spe * $runs" | bc -l | xargs printf '%.0f')
    osteps=$(echo "$msps * $spe * $runs" | bc -l | xargs printf '%.0f')
    row "$problem" "ours" "$pair" "$oret" "$ose" "$otrials" "$ocpu" "$orss" "$osteps"
    ratio_speed[$problem]+="$(echo "($otrials / $ocpu) / ($ctrials / $ccpu)" | bc -l) "
    ratio_steps[$problem]+="$(echo "($osteps / $ocpu) / ($csteps / $ccpu)" | bc -l) "
    ratio_rss[$problem]+="$(echo "$orss / $crss" | bc -l) "
  done
done
echo
echo "| problem | trials per CPU-second, ours / C++ (min / median / max) | model steps per CPU-second, ours / C++ | peak RSS, ours / C++ |"
echo "|---|---|---|---|"
for problem in $problems; do
  s=$(echo "${ratio_speed[$problem]}" | tr ' ' '\n' | grep . | sort -g | awk '{ a[NR] = $1 } END { printf "%.2f / %.2f / %.2f", a[1], a[int((NR + 1) / 2)], a[NR] }')
  st=$(echo "${ratio_steps[$problem]}" | tr ' ' '\n' | grep . | sort -g | awk '{ a[NR] = $1 } END { printf "%.2f / %.2f / %.2f", a[1], a[int((NR + 1) / 2)], a[NR] }')
  m=$(echo "${ratio_rss[$problem]}" | tr ' ' '\n' | grep . | sort -g | awk '{ a[NR] = $1 } END { printf "%.2f–%.2f", a[1], a[NR] }')
  echo "| $problem | $s | $st | $m |"
done
# Optionally, trials per step at a 1 s time budget (SECOND_RUNS episodes per side, the C++ cap
# set far above what a second allows).
if [ "${SECOND_RUNS:-0}" -gt 0 ]; then
  echo
  echo "| problem | trials per step at 1 s, C++ | ours | return ± SE, C++ | ours |"
  echo "|---|---|---|---|---|"
  for problem in $problems; do
    cpp_cmd "$problem" "$SECOND_RUNS" 1 40
    DESPOT_MAX_TRIALS=1000000000 timed "$tmp/cpp1" "${cmd[@]}"
    ctps=$(awk '$1 == "trials" { s += $2; n++ } END { if (n) printf "%.0f", s / n }' "$tmp/cpp1.stderr")
    read -r cret cse < <(sed -n 's/^Average total discounted reward (stderr) = \([-0-9.e]*\) (\([-0-9.e]*\)).*/\1 \2/p' "$tmp/cpp1.stdout") \
      || { echo "no return line in the C++ output" >&2; exit 1; }
    timed "$tmp/ours1" "$ours" --problems "$problem" --time 1 --runs "$SECOND_RUNS" --threads 1 --seed 40
    read -r oret ose tps _ _ < <(ours_row "$tmp/ours1.stdout")
    echo "| $problem | $ctps | $tps | $cret ± $cse | $oret ± $ose |"
  done
fi
rm -rf "$tmp"
