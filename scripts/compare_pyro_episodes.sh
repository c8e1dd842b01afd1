#!/usr/bin/env bash
# Learning the ward from its logs, side by side with Pyro: the same model, the same log (10,000
# episodes under the reflex, the flare seen by a survey in a share of them), the same Adam (lr
# 0.02) from the same starting point, each side on one thread.
#
#   scripts/compare_pyro_episodes.sh [STEPS] [SHARE]
#
# Ours: `cargo run --release --example ward_logs -- --fit-only` writes the log
# (target/ward_logs/compare_<percent>.jsonl) and fits it once, printing its process CPU time
# and log-likelihood every 50 steps. Pyro (scripts/pyro_ward_logs.py: `pyro.markov`, parallel
# enumeration, TraceEnum_ELBO, every episode in one plate) reads the same file. Both start from
# every probability uniform, so their first log-likelihoods must agree (the models are the
# same); the script then reports each side's CPU time to reach the lower of the two final
# log-likelihoods, their ratio, and the largest difference between the fitted parameters.
# Pyro lives in a throwaway virtualenv (scripts/pyro_venv.sh pins its versions). Pyro's 3,000
# steps take some 20 minutes of CPU.
set -euo pipefail

steps=${1:-3000}
share=${2:-0.1}
[[ $steps =~ ^[1-9][0-9]*$ ]] || { echo "STEPS must be a positive whole number, got '$steps'" >&2; exit 2; }
repo=$(cd "$(dirname "$0")/.." && pwd)

echo "machine: $(nproc) cores, load $(cut -d' ' -f1-3 /proc/loadavg); $steps steps, survey share $share" >&2
. "$repo/scripts/pyro_venv.sh"

cd "$repo"
cargo build --release --example ward_logs >&2
ours=$(target/release/examples/ward_logs --fit-only --survey "$share" --steps "$steps")
log=$(echo "$ours" | awk '/^log /{print $2}')
echo "ours done (load $(cut -d' ' -f1-3 /proc/loadavg)); pyro on $log" >&2
theirs=$("$py" scripts/pyro_ward_logs.py "$log" "$steps" 0.02)
echo "pyro done (load $(cut -d' ' -f1-3 /proc/loadavg))" >&2

python3 - "$ours" "$theirs" <<'EOF'
import sys

def parse(text, tag):
    traj, params = [], {}
    for line in text.splitlines():
        f = line.split()
        if f and f[0] == tag:
            traj.append((int(f[1]), float(f[2]), float(f[3])))
        elif f and f[0] == "param":
            params[f[1]] = [float(x) for x in f[2:]]
    return traj, params

ours, ours_p = parse(sys.argv[1], "ours")
pyro, pyro_p = parse(sys.argv[2], "pyro")
print(f"first log-likelihood: ours {ours[0][2]:.4f}, pyro {pyro[0][2]:.4f} (the same model at the same start)")
print(f"final log-likelihood after {ours[-1][0]} steps: ours {ours[-1][2]:.4f} in {ours[-1][1]:.2f} s CPU; "
      f"pyro {pyro[-1][2]:.4f} in {pyro[-1][1]:.2f} s CPU")
target = min(ours[-1][2], pyro[-1][2])
def reach(traj):
    for step, t, ll in traj:
        if ll >= target:
            return step, t
    return None
o, p = reach(ours), reach(pyro)
print(f"time to the log-likelihood {target:.4f} (the lower final one): ours step {o[0]} at {o[1]:.2f} s, "
      f"pyro step {p[0]} at {p[1]:.2f} s: pyro / ours = {p[1] / max(o[1], 1e-9):.1f}x")
print(f"CPU per Adam step: ours {1e3 * ours[-1][1] / ours[-1][0]:.2f} ms, pyro {1e3 * pyro[-1][1] / pyro[-1][0]:.1f} ms "
      f"({(pyro[-1][1] / pyro[-1][0]) / (ours[-1][1] / ours[-1][0]):.0f}x)")
# Ours are named p_next[i,a,f] with 4 values; Pyro's p_next is one (2, 2, 2, 4) tensor in the same order.
flat = {}
for name in ["p_flare", "p_treat", "p_alarm", "p_next"]:
    keys = sorted(k for k in ours_p if k.startswith(name + "["))
    flat[name] = [x for k in keys for x in ours_p[k]]
worst = max(abs(a - b) for name in flat for a, b in zip(flat[name], pyro_p[name]))
print(f"largest difference between the fitted parameters: {worst:.4f}")
EOF
