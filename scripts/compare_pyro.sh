#!/usr/bin/env bash
# Side-by-side inference: the 5,000-particle GridWorld queries of `cargo bench --bench inference`
# (importance_5000_do_up, importance_5000_see_up: the distribution of the next cell from (0,2)
# under do(a = UP) and given a = UP, with standard errors) against the same queries in vectorised
# Pyro (scripts/pyro_gridworld.py: one `pyro.plate` of 5,000 particles, `poutine.do` and
# `pyro.condition`, one torch thread), in interleaved rounds (Pyro, then ours).
#
#   scripts/compare_pyro.sh [ROUNDS]
#
# Pyro lives in a throwaway virtualenv (scripts/pyro_venv.sh pins its versions). Both sides
# are timed the same way: 5 batches of 200 queries after a warm-up of 50, ms per query in each batch (ours by
# `benches/query_timing.rs`, built with --release before anything is timed; both first check
# P(goal) against the exact answers). Prints, per round and query, each side's median batch,
# then the ratios Pyro / ours (min / median / max over the rounds), and the fastest batch of
# each side against the other's: on a shared machine a slow batch is someone else's load, and it
# can fall on either side of a pair.
set -euo pipefail

rounds=${1:-3}
[[ $rounds =~ ^[1-9][0-9]*$ ]] || { echo "ROUNDS must be a positive whole number, got '$rounds'" >&2; exit 2; }
repo=$(cd "$(dirname "$0")/.." && pwd)

echo "machine: $(nproc) cores, load $(cut -d' ' -f1-3 /proc/loadavg); rounds $rounds" >&2

# 1. Pyro, in its own virtualenv.
. "$repo/scripts/pyro_venv.sh"

# 2. Ours: the timing bench, built before anything is timed; cargo names its binary.
ours_bin=$(cd "$repo" && cargo bench --bench query_timing --no-run --message-format=json \
  2>"$work/ours-build.log" | "$py" -c '
import json, sys
for line in sys.stdin:
    m = json.loads(line)
    if m.get("reason") == "compiler-artifact" and m["target"]["name"] == "query_timing" and m.get("executable"):
        print(m["executable"])' | tail -n 1) \
  || { echo "cargo bench --bench query_timing --no-run failed: see $work/ours-build.log" >&2; exit 1; }
[ -x "$ours_bin" ] || { echo "no query_timing binary after the build: see $work/ours-build.log" >&2; exit 1; }

printf '%-6s %-4s %12s %12s %8s\n' round kind "pyro ms" "ours ms" ratio
ratios_do=()
ratios_see=()
pyro_do=() pyro_see=() ours_do=() ours_see=()
for r in $(seq 1 "$rounds"); do
  pyro_out=$(cd "$repo/scripts" && "$py" pyro_gridworld.py 5 200) \
    || { echo "the Pyro script failed (its output above)" >&2; exit 1; }
  ours_out=$("$ours_bin" 5 200) || { echo "query_timing failed (its output above)" >&2; exit 1; }
  if [ "$r" = 1 ]; then grep '^check' <<<"$pyro_out"$'\n'"$ours_out" >&2 || true; fi
  for kind in do see; do
    p=$(awk -v k="$kind" '$1 == "pyro" && $2 == k { print $3 }' <<<"$pyro_out")
    o=$(awk -v k="$kind" '$1 == "ours" && $2 == k { print $3 }' <<<"$ours_out")
    pmin=$(awk -v k="$kind" '$1 == "pyro" && $2 == k { print $4 }' <<<"$pyro_out")
    omin=$(awk -v k="$kind" '$1 == "ours" && $2 == k { print $4 }' <<<"$ours_out")
    [ -n "$p" ] && [ -n "$o" ] && [ -n "$pmin" ] && [ -n "$omin" ] && [ "$o" != 0.0000 ] \
      && [ "$omin" != 0.0000 ] \
      || { echo "no figure for $kind (pyro '$p' '$pmin', ours '$o' '$omin')" >&2; exit 1; }
    ratio=$(awk -v p="$p" -v o="$o" 'BEGIN { printf "%.1f", p / o }')
    printf '%-6s %-4s %12s %12s %8s\n' "$r" "$kind" "$p" "$o" "$ratio"
    if [ "$kind" = do ]; then
      ratios_do+=("$ratio") pyro_do+=("$pmin") ours_do+=("$omin")
    else
      ratios_see+=("$ratio") pyro_see+=("$pmin") ours_see+=("$omin")
    fi
  done
done

summary() {
  printf '%s\n' "${@:2}" | sort -g | awk -v k="$1" '{ v[NR] = $1 }
    END { printf "%s: Pyro / ours min %s, median %s, max %s\n", k, v[1], v[int((NR + 1) / 2)], v[NR] }'
}
summary do "${ratios_do[@]}"
summary see "${ratios_see[@]}"
# The fastest batch of each side, against each other.
fastest() {
  local kind=$1 p o
  p=$(printf '%s\n' "${@:2:$(( ($# - 1) / 2 ))}" | sort -g | head -1)
  o=$(printf '%s\n' "${@:$(( 2 + ($# - 1) / 2 ))}" | sort -g | head -1)
  awk -v k="$kind" -v p="$p" -v o="$o" \
    'BEGIN { printf "%s: fastest batches, Pyro %s ms / ours %s ms = %.1f\n", k, p, o, p / o }'
}
fastest do "${pyro_do[@]}" "${ours_do[@]}"
fastest see "${pyro_see[@]}" "${ours_see[@]}"
