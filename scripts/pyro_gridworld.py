"""The GridWorldConfounded step at (0,2) as a vectorised Pyro model, and the two 5,000-particle
importance queries that `cargo bench --bench inference` times (`importance_5000_do_up`,
`importance_5000_see_up`): the distribution of the next cell with its standard errors, under
do(a = UP) and given a = UP.

Run by scripts/compare_pyro.sh, beside benches/query_timing.rs, which times our side in the
same batches; alone: `python pyro_gridworld.py BATCHES QUERIES_PER_BATCH`.
Prints one line per query kind: `pyro <kind> <median ms per query> <min> <max>`, after a check
that both queries agree with the exact answers (P(goal | do(UP)) = 0.73, P(goal | UP) = 0.2119).
"""

import statistics
import sys
import time

import pyro
import pyro.distributions as dist
import torch
from pyro import poutine

torch.set_num_threads(1)
pyro.set_rng_seed(7)

PARTICLES = 5000
# The paper's map (src/models/gridworld/grid.rs, PAPER_MAP): 3 wide, 4 high, goal (0,3),
# the influence cell (0,2), the magnet (1,2).
WIDTH, HEIGHT = 3, 4
GOAL = (0, 3)
INFLUENCE = (0, 2)
P_U = torch.tensor([0.10, 0.80, 0.10])  # -90°, 0°, +90°
REACTIVE = torch.tensor(
    [  # P(A | U) in the influence cell, over RIGHT, UP, LEFT, DOWN
        [0.05, 0.85, 0.05, 0.05],
        [0.45, 0.05, 0.45, 0.05],
        [0.05, 0.85, 0.05, 0.05],
    ]
)
UNIFORM = torch.full((4,), 0.25)
DRIFT = torch.tensor([0.90, 0.05, 0.05])  # straight, left, right
DRIFT_TURNS = torch.tensor([0, 1, -1])
DX = torch.tensor([1, 0, -1, 0])  # the heading in quarter turns from east
DY = torch.tensor([0, 1, 0, -1])
UP = torch.tensor(1)


def step(s):
    """One step from cell `s`: U, the reactive action, the drift and the shift, per particle."""
    influenced = s == INFLUENCE
    with pyro.plate("particles", PARTICLES):
        u = pyro.sample("u", dist.Categorical(P_U))
        probs = REACTIVE[u] if influenced else UNIFORM
        a = pyro.sample("a", dist.Categorical(probs))
        drift = pyro.sample("drift", dist.Categorical(DRIFT))
        heading = a + DRIFT_TURNS[drift]
        if influenced:
            heading = heading + (u - 1)
        delta = pyro.deterministic("delta", heading % 4)
        return s[0] + DX[delta], s[1] + DY[delta]


def query(model):
    """Likelihood weighting: the weighted distribution of the next cell, with standard errors
    (the self-normalised estimator's, as `Particles::distribution` reports them)."""
    tr = poutine.trace(model).get_trace((0, 2))
    log_w = torch.zeros(PARTICLES)
    for site in tr.nodes.values():
        if site["type"] == "sample" and site["is_observed"] and site["name"] != "delta":
            log_w = log_w + site["fn"].log_prob(site["value"])
    w = torch.softmax(log_w, 0)
    x, y = tr.nodes["_RETURN"]["value"]
    # Off-grid cells are kept apart: one column and row of margin on every side.
    cell = (y + 1) * (WIDTH + 2) + (x + 1)
    bins = (WIDTH + 2) * (HEIGHT + 2)
    p = torch.bincount(cell, weights=w, minlength=bins)
    s2 = torch.bincount(cell, weights=w * w, minlength=bins)
    se = ((1 - 2 * p) * s2 + p * p * (w * w).sum()).clamp(min=0).sqrt()
    return p, se


DOING = poutine.do(step, data={"a": UP})
SEEING = pyro.condition(step, data={"a": UP})


def goal_probability(model):
    p, se = query(model)
    return p[(GOAL[1] + 1) * (WIDTH + 2) + GOAL[0] + 1].item(), se[
        (GOAL[1] + 1) * (WIDTH + 2) + GOAL[0] + 1
    ].item()


def check():
    for name, model, exact in (("do", DOING, 0.73), ("see", SEEING, 0.2119)):
        p, se = goal_probability(model)
        if abs(p - exact) > 4 * se:
            sys.exit(f"pyro {name}: P(goal) = {p:.4f} ± {se:.4f}, exact {exact}: not the same query")
        print(f"check {name} P(goal) {p:.4f} se {se:.4f} exact {exact}")


def time_query(model, queries):
    start = time.perf_counter()
    for _ in range(queries):
        query(model)
    return (time.perf_counter() - start) / queries * 1e3


def main():
    rounds = int(sys.argv[1]) if len(sys.argv) > 1 else 5
    queries = int(sys.argv[2]) if len(sys.argv) > 2 else 200
    check()
    for name, model in (("do", DOING), ("see", SEEING)):
        time_query(model, queries // 4)  # warm-up
        ms = [time_query(model, queries) for _ in range(rounds)]
        print(f"pyro {name} {statistics.median(ms):.4f} {min(ms):.4f} {max(ms):.4f}")


if __name__ == "__main__":
    main()
