"""The ward's step SCM learned from its logged episodes in Pyro, as `examples/ward_logs` learns it:
the same model (P(flare | last hour's flare), the reflex P(treat | flare), P(condition' |
condition, care, flare), P(alarm | condition' is stable, flare)), the same JSON-lines log, the
hidden condition and flare summed out step by step (`pyro.markov`, parallel enumeration,
`TraceEnum_ELBO`: with every parameter a `pyro.param` and no continuous latent, the ELBO is the
exact log-likelihood), Adam from the same starting point (every probability uniform).

Run by scripts/compare_pyro_episodes.sh beside our learner on the same log; alone:
`python pyro_ward_logs.py LOG.jsonl STEPS LR`. Every logged episode is in one vectorised plate
(our learner scores each distinct episode once, weighted by its count; Pyro's enumeration
accepts only a scalar `poutine.scale`, so it cannot weigh grouped episodes). Prints, every 50 steps and at the end,
`pyro <step> <seconds> <log-likelihood>` (seconds of process CPU time since the first step),
then the fitted parameters as `param <name> <values>`.
"""

import json
import sys
import time

import pyro
import pyro.distributions as dist
import torch
from pyro import poutine
from pyro.infer import TraceEnum_ELBO
from pyro.ops.indexing import Vindex

torch.set_num_threads(1)
torch.set_default_dtype(torch.float64)
pyro.set_rng_seed(0)

WATCH = 6
COST = {"Wait": -1.0, "Treat": -2.0}
# The outcome an hour's reward shows: the condition goes on (0), recovers (1) or crises (2).
BONUS = {0.0: 0, 20.0: 1, -30.0: 2}
# Conditions: 0 stable, 1 unstable, 2 recovered, 3 crisis; the outcome class of each.
CLASS_OF = torch.tensor([0, 0, 1, 2])
NEG = -1e30  # log 0, kept finite so that no gradient meets inf - inf


def read_log(path):
    """The episodes as (actions, readings, outcomes, flare seen or -1) tuples."""
    episodes = []
    with open(path) as f:
        for line in f:
            if not line.strip():
                continue
            ep = json.loads(line)
            steps = ep["steps"]
            a = tuple(int(s["a"] == "Treat") for s in steps)
            z = tuple(int(s["z"] == "Alarm") for s in steps)
            c = tuple(BONUS[round(s["reward"] - COST[s["a"]], 6)] for s in steps)
            seen = tuple(int(s["flare"]) if "flare" in s else -1 for s in steps)
            episodes.append((a, z, c, seen))
    return episodes


def tensors(episodes):
    n = len(episodes)
    a = torch.zeros(n, WATCH, dtype=torch.long)
    z = torch.zeros(n, WATCH, dtype=torch.long)
    c = torch.zeros(n, WATCH, dtype=torch.long)
    seen = torch.full((n, WATCH), -1, dtype=torch.long)
    length = torch.zeros(n, dtype=torch.long)
    for i, (ea, ez, ec, es) in enumerate(episodes):
        t = len(ea)
        length[i] = t
        a[i, :t] = torch.tensor(ea)
        z[i, :t] = torch.tensor(ez)
        c[i, :t] = torch.tensor(ec)
        seen[i, :t] = torch.tensor(es)
    return a, z, c, seen, length


def model(a, z, c, seen, length):
    p_flare = pyro.param("p_flare", torch.full((2,), 0.5), constraint=dist.constraints.unit_interval)
    p_treat = pyro.param("p_treat", torch.full((2,), 0.5), constraint=dist.constraints.unit_interval)
    p_next = pyro.param("p_next", torch.full((2, 2, 2, 4), 0.25), constraint=dist.constraints.simplex)
    p_alarm = pyro.param("p_alarm", torch.full((2, 2), 0.5), constraint=dist.constraints.unit_interval)
    n = a.shape[0]
    with pyro.plate("episodes", n, dim=-1):
        # Admission: stable, in a flare (last hour) with probability 1/3.
        flare = pyro.sample("flare_init", dist.Bernoulli(torch.tensor(1.0 / 3.0)), infer={"enumerate": "parallel"}).long()
        cond = torch.zeros((), dtype=torch.long)
        for t in pyro.markov(range(WATCH)):
            with poutine.mask(mask=t < length):
                flare = pyro.sample(
                    f"flare_{t}", dist.Bernoulli(Vindex(p_flare)[flare]), infer={"enumerate": "parallel"}
                ).long()
                pyro.factor(
                    f"seen_{t}",
                    torch.where((seen[:, t] < 0) | (seen[:, t] == flare), 0.0, NEG),
                )
                pyro.sample(f"a_{t}", dist.Bernoulli(Vindex(p_treat)[flare]), obs=a[:, t].double())
                frm = (cond == 1).long()
                cond = pyro.sample(
                    f"cond_{t}",
                    dist.Categorical(Vindex(p_next)[frm, a[:, t], flare]),
                    infer={"enumerate": "parallel"},
                )
                sick = (cond != 0).long()
                pyro.sample(f"z_{t}", dist.Bernoulli(Vindex(p_alarm)[sick, flare]), obs=z[:, t].double())
                # The reward shows the outcome class; the last logged hour ends the watch (a
                # terminal condition, or the handover after the sixth hour) and no earlier one.
                pyro.factor(f"outcome_{t}", torch.where(CLASS_OF[cond] == c[:, t], 0.0, NEG))


def guide(*args):
    pass


def main():
    path, steps, lr = sys.argv[1], int(sys.argv[2]), float(sys.argv[3])
    episodes = read_log(path)
    data = tensors(episodes)
    print(f"pyro-info episodes {len(episodes)}", flush=True)
    pyro.clear_param_store()
    elbo = TraceEnum_ELBO(max_plate_nesting=1)
    optim = pyro.optim.Adam({"lr": lr})
    svi = pyro.infer.SVI(model, guide, optim, elbo)
    t0 = time.process_time()
    for step in range(steps + 1):
        if step == steps:
            with torch.no_grad():
                loss = elbo.loss(model, guide, *data)
        else:
            loss = svi.step(*data)
        if step % 50 == 0 or step == steps:
            print(f"pyro {step} {time.process_time() - t0:.4f} {-loss:.4f}", flush=True)
    for name, value in pyro.get_param_store().items():
        flat = value.detach().reshape(-1).tolist()
        print("param", name, " ".join(f"{x:.4f}" for x in flat))


if __name__ == "__main__":
    main()
