//! Property tests: on random small POMDPs the lower bound never exceeds the upper bound at
//! any node, after any number of trials, with and without regularisation.

use cardespot::planner::{
    Budget, DefaultPolicyLowerBound, Despot, DespotConfig, MdpUpperBound, RandomPolicy,
    TrivialLowerBound, TrivialUpperBound,
};
use cardespot::pomdp::{FinitePomdp, ParticleBelief, Pomdp, Step, Transition, ValuedAction};
use cardespot::rng::Stream;
use proptest::prelude::*;
use proptest::test_runner::RngSeed;
use rand::RngExt;

/// A random tabular POMDP.
#[derive(Debug, Clone)]
struct Tabular {
    ns: usize,
    na: usize,
    no: usize,
    /// trans[s][a][s'], rows sum to 1.
    trans: Vec<Vec<Vec<f64>>>,
    /// obs[a][s'][o], rows sum to 1.
    obs: Vec<Vec<Vec<f64>>>,
    reward: Vec<Vec<f64>>,
    /// P(terminal | s, a).
    term: Vec<Vec<f64>>,
}

fn pick(p: &[f64], u: f64) -> usize {
    let mut c = 0.0;
    for (i, q) in p.iter().enumerate() {
        c += q;
        if u < c {
            return i;
        }
    }
    p.len() - 1
}

impl Pomdp for Tabular {
    type State = usize;
    type Obs = usize;
    fn num_actions(&self) -> usize {
        self.na
    }
    fn discount(&self) -> f64 {
        0.95
    }
    fn step(&self, s: &usize, a: usize, rng: &mut Stream) -> cardespot::Result<Step<usize, usize>> {
        let reward = self.reward[*s][a];
        if rng.random::<f64>() < self.term[*s][a] {
            return Ok(Step {
                next: *s,
                reward,
                obs: 0,
                terminal: true,
            });
        }
        let next = pick(&self.trans[*s][a], rng.random());
        let obs = pick(&self.obs[a][next], rng.random());
        Ok(Step {
            next,
            reward,
            obs,
            terminal: false,
        })
    }
    fn initial_belief(&self) -> Vec<(usize, f64)> {
        (0..self.ns).map(|s| (s, 1.0)).collect()
    }
    fn max_reward(&self) -> f64 {
        self.reward
            .iter()
            .flatten()
            .copied()
            .fold(f64::NEG_INFINITY, f64::max)
    }
    fn best_worst_action(&self) -> ValuedAction {
        (0..self.na)
            .map(|a| ValuedAction {
                action: a,
                value: (0..self.ns)
                    .map(|s| self.reward[s][a])
                    .fold(f64::INFINITY, f64::min),
            })
            .fold(
                ValuedAction {
                    action: 0,
                    value: f64::NEG_INFINITY,
                },
                |b, x| {
                    if x.value > b.value { x } else { b }
                },
            )
    }
}

impl FinitePomdp for Tabular {
    fn num_states(&self) -> usize {
        self.ns
    }
    fn state_index(&self, s: &usize) -> Option<usize> {
        (*s < self.ns).then_some(*s)
    }
    fn state_from_index(&self, i: usize) -> usize {
        i
    }
    fn transitions(&self, s: &usize, a: usize, out: &mut Vec<Transition<usize>>) {
        let t = self.term[*s][a];
        let r = self.reward[*s][a];
        out.push(Transition {
            next: *s,
            prob: t,
            reward: r,
            terminal: true,
        });
        for (n, p) in self.trans[*s][a].iter().enumerate() {
            out.push(Transition {
                next: n,
                prob: (1.0 - t) * p,
                reward: r,
                terminal: false,
            });
        }
    }
    fn obs_prob(&self, o: usize, _s: &usize, a: usize, next: &usize) -> f64 {
        self.obs[a][*next][o]
    }
}

fn normalise(v: Vec<f64>) -> Vec<f64> {
    let t: f64 = v.iter().sum();
    v.into_iter().map(|x| x / t).collect()
}

fn tabular() -> impl Strategy<Value = Tabular> {
    (2usize..5, 2usize..4, 2usize..4).prop_flat_map(|(ns, na, no)| {
        let row = |n: usize| proptest::collection::vec(0.01f64..1.0, n).prop_map(normalise);
        (
            proptest::collection::vec(proptest::collection::vec(row(ns), na), ns),
            proptest::collection::vec(proptest::collection::vec(row(no), ns), na),
            proptest::collection::vec(proptest::collection::vec(-10.0f64..10.0, na), ns),
            proptest::collection::vec(proptest::collection::vec(0.0f64..0.3, na), ns),
        )
            .prop_map(move |(trans, obs, reward, term)| Tabular {
                ns,
                na,
                no,
                trans,
                obs,
                reward,
                term,
            })
    })
}

fn check<L, U>(d: &Despot<Tabular, L, U>) -> Result<(), TestCaseError>
where
    L: cardespot::planner::LowerBound<Tabular>,
    U: cardespot::planner::UpperBound<Tabular>,
{
    for n in d.nodes() {
        prop_assert!(
            n.lower <= n.upper + 1e-9,
            "node {:?}: lower {} > upper {}",
            n,
            n.lower,
            n.upper
        );
        prop_assert!(n.lower.is_finite() && n.upper.is_finite());
    }
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 48, rng_seed: RngSeed::Fixed(0xCA5E), ..ProptestConfig::default() })]

    #[test]
    fn lower_never_exceeds_upper(
        m in tabular(),
        trials in 1u64..60,
        lambda in prop_oneof![Just(0.0), Just(0.01), Just(0.5)],
        k in 1usize..40,
        depth in 1usize..8,
        seed in any::<u64>(),
    ) {
        let _ = m.no;
        let cfg = DespotConfig::default().scenarios(k).depth(depth).lambda(lambda).budget(Budget::Trials(trials));
        let belief = ParticleBelief::from_weighted(m.initial_belief()).unwrap();
        let mut a = Despot::new(
            cfg,
            DefaultPolicyLowerBound::new(RandomPolicy),
            MdpUpperBound::new(&m).unwrap(),
        ).unwrap();
        let s = a.search(&m, &belief, seed).unwrap();
        prop_assert!(s.root_lower <= s.root_upper + 1e-9);
        check(&a)?;
        let mut b = Despot::new(cfg, TrivialLowerBound, TrivialUpperBound).unwrap();
        b.search(&m, &belief, seed).unwrap();
        check(&b)?;
    }
}
