//! Every stream key of the library in one table: a random result is `stream(seed, key, index)`
//! (or a seed derived with [`derive_seed`](super::derive_seed)) for one of these keys, so two
//! parts of the library never draw from the same stream by accident. The values are fixed:
//! changing one changes every seeded result that uses it. `docs/streams.md` lists the same
//! table with the examples' keys.
//!
//! Most keys spell their name in ASCII (`0x5343_454e` is "SCEN"). The DESPOT scenario streams
//! have no key: scenario *i* at depth *d* is `stream(search seed, i, d)`.

/// DESPOT: the stream that draws the K scenarios from the belief (index 0).
pub(crate) const DESPOT_SCENARIOS: u64 = 0x5343_454e;
/// DESPOT: the seed of the rollout policies' streams, `derive_seed(search seed, POLICY, 0)`;
/// a policy's stream at a node is then `stream(that seed, first scenario, depth)`.
pub(crate) const DESPOT_POLICY: u64 = 0x504f_4c49_4359;
/// DESPOT as a `Planner`: the search seed of a step, `derive_seed(plan seed, 0, 0)`.
pub(crate) const DESPOT_PLAN: u64 = 0;

/// POMCP: the stream of simulation *n* (index n).
pub(crate) const POMCP_SIMULATION: u64 = 0x53_49_4d;
/// POMCP: the stream that tops up the root belief (index 0).
pub(crate) const POMCP_REINVIGORATE: u64 = 0x52_45_49;
/// POMCP: the stream that draws an own belief from the one passed (index 0).
pub(crate) const POMCP_OWN_START: u64 = 0x4f_57_4e;

/// POMCPOW: the stream of simulation *n* (index n).
pub(crate) const POMCPOW_SIMULATION: u64 = 0x50_4f_57;

/// Simulation: the seed of episode *i* of a run (index i).
pub(crate) const EPISODE: u64 = 0x45_50_49;
/// Simulation: the world's initial state of an episode (index 0).
pub(crate) const WORLD_START: u64 = 0;
/// Simulation: the world's step *t* (index t).
pub(crate) const WORLD_STEP: u64 = 1;
/// Simulation: the planner's seed at step *t* (index t), for per-step planner seeds.
pub(crate) const PLANNER: u64 = 2;
/// Simulation: the belief updater at step *t* (index t).
pub(crate) const UPDATER: u64 = 3;
/// Simulation: the planner's seed as a hash of the history (index: the history's hash), for
/// history-keyed planner seeds.
pub(crate) const HISTORY: u64 = 0x48_49_53;

/// Importance sampling: the query's one sampler stream (index 0).
pub(crate) const IMPORTANCE: u64 = 0x15;
/// MAP learning: the minibatch drawn at step *t* (index t).
pub(crate) const MAP_MINIBATCH: u64 = 0x6d62;
/// Learning from episodes: a restart's initial parameters, moved by standard normal draws
/// (index: the parameter's place in the order the model declares them).
pub(crate) const LEARN_RESTART: u64 = 0x7273_7472; // "rstr"
/// Logging episodes: the draws of step *t* of logged episode *i*, `stream(derive_seed(seed,
/// LOG_EPISODE, i), t, 0)`; the start state is step `u64::MAX`.
pub(crate) const LOG_EPISODE: u64 = 0x4c_4f_47; // "LOG"

/// Sampled causal POMDPs: the initial reflexes (exogenous draws) of a counterfactual model,
/// used as the seed (index: start state, copy), so the initial belief is fixed.
pub(crate) const CAUSAL_REFLEXES: u64 = 0x5245_464c;
/// Sampled causal POMDPs: the probe run of each action when a model is built, used as the
/// seed (index: the action).
pub(crate) const CAUSAL_PROBE: u64 = 0x5052_4f42;

/// GridWorld experiment: the data generator (index 0: episodes, 1: the model's sampler).
pub(crate) const GRIDWORLD_DATA: u64 = 0x6461;
/// LaserTag: the obstacles of a random map (index 0).
pub(crate) const LASER_TAG_MAP: u64 = 0x4c54;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn keys_sharing_a_seed_are_distinct() {
        // Keys mixed with the same seed must differ, or two streams would coincide.
        let simulation = [EPISODE, WORLD_START, WORLD_STEP, PLANNER, UPDATER, HISTORY];
        let planners = [
            DESPOT_SCENARIOS,
            DESPOT_POLICY,
            POMCP_SIMULATION,
            POMCP_REINVIGORATE,
            POMCP_OWN_START,
            POMCPOW_SIMULATION,
        ];
        for keys in [&simulation[..], &planners[..]] {
            for (i, a) in keys.iter().enumerate() {
                for b in &keys[i + 1..] {
                    assert_ne!(a, b);
                }
            }
        }
    }
}
