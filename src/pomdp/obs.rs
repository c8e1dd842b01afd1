//! What a POMDP's observation must be: [`ObsKey`], a stable key (for seeding a planner by its
//! history), which every `Hash` type has; and [`Continuous`], a real-valued reading, hashed by
//! its bits but not `Eq`. The tree planners, which branch on equal observations,
//! ask for [`DiscreteObs`] besides.

use std::hash::Hash;

use crate::rng::stable_hash;

/// A 64-bit key of an observation, the same on every platform and in every run: what
/// [`PlannerSeeds::PerHistory`](crate::pomdp::PlannerSeeds::PerHistory) derives a history's
/// seed from. Every `Hash` type has it ([`stable_hash`]), [`Continuous`] included.
pub trait ObsKey {
    /// The key.
    fn obs_key(&self) -> u64;
}

impl<T: Hash> ObsKey for T {
    #[inline]
    fn obs_key(&self) -> u64 {
        stable_hash(self)
    }
}

/// An observation the tree planners can branch on (equal observations are one branch): every
/// `Copy + Eq + Hash` type. DESPOT, POMCP, `FinitePomdp` and the exact solvers require it; a
/// [`Continuous`] reading is refused at compile time ("the trait bound `Continuous: Eq` is not
/// satisfied … required for `Continuous` to implement `DiscreteObs`"). To plan on such a
/// sensor with them, report a cell instead (`dist::RoundedNormal`, `dist::RangeSensor`).
pub trait DiscreteObs: Copy + Eq + Hash {}

impl<T: Copy + Eq + Hash> DiscreteObs for T {}

/// A real-valued observation (a range, a temperature, a GPS coordinate): `Copy`, compared
/// exactly and hashed by its bits (so it has a stable [`ObsKey`]), but not `Eq`, so the tree
/// planners refuse it at compile time. A [`ParticleFilter`](crate::pomdp::ParticleFilter)
/// weighs particles by [`Pomdp::weighted_step`](crate::pomdp::Pomdp::weighted_step) and
/// [`Pomcpow`](crate::planner::Pomcpow) by
/// [`Pomdp::scored_step`](crate::pomdp::Pomdp::scored_step): a model with a continuous
/// observation implements `scored_step` with the reading's density (the default tests
/// equality, which a real reading almost never passes).
///
/// ```
/// use cardespot::pomdp::{Continuous, ObsKey};
/// let a = Continuous(1.5);
/// assert_eq!(a, Continuous(1.5));
/// assert_eq!(a.obs_key(), Continuous(1.5).obs_key());
/// assert_ne!(a.obs_key(), Continuous(-1.5).obs_key());
/// assert_eq!(Continuous(0.0).obs_key(), Continuous(-0.0).obs_key());
/// ```
#[derive(Clone, Copy, Debug, PartialEq, PartialOrd)]
pub struct Continuous<T = f64>(pub T);

/// The bits of `x`, with −0.0 as 0.0 (they compare equal: one key).
#[inline]
fn bits(x: f64) -> u64 {
    if x == 0.0 { 0 } else { x.to_bits() }
}

impl Hash for Continuous<f64> {
    #[inline]
    fn hash<H: std::hash::Hasher>(&self, state: &mut H) {
        bits(self.0).hash(state);
    }
}

impl<const N: usize> Hash for Continuous<[f64; N]> {
    #[inline]
    fn hash<H: std::hash::Hasher>(&self, state: &mut H) {
        self.0.map(bits).hash(state);
    }
}
