//! What a POMDP's observation must be: [`ObsKey`], a stable key (for seeding a planner by its
//! history), which every `Hash` type has; and [`Continuous`], a real-valued reading, which has
//! one but is neither `Eq` nor `Hash`. The tree planners, which branch on equal observations,
//! ask for [`DiscreteObs`] besides.

use std::hash::Hash;

use crate::rng::stable_hash;

/// A 64-bit key of an observation, the same on every platform and in every run: what
/// [`PlannerSeeds::PerHistory`](crate::pomdp::PlannerSeeds::PerHistory) derives a history's
/// seed from. Every `Hash` type has it ([`stable_hash`]); so does [`Continuous`].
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

/// A real-valued observation (a range, a temperature, a GPS coordinate): `Copy` and compared
/// exactly, keyed by its bits, but neither `Eq` nor `Hash`, so the tree planners refuse it at
/// compile time. A [`ParticleFilter`](crate::pomdp::ParticleFilter) weighs particles by
/// [`Pomdp::weighted_step`](crate::pomdp::Pomdp::weighted_step): a model with a continuous
/// observation implements it with the reading's density (the default tests equality, which a
/// real reading almost never passes).
///
/// ```
/// use cardespot::pomdp::{Continuous, ObsKey};
/// let a = Continuous(1.5);
/// assert_eq!(a, Continuous(1.5));
/// assert_eq!(a.obs_key(), Continuous(1.5).obs_key());
/// assert_ne!(a.obs_key(), Continuous(-1.5).obs_key());
/// ```
#[derive(Clone, Copy, Debug, PartialEq, PartialOrd)]
pub struct Continuous<T = f64>(pub T);

impl ObsKey for Continuous<f64> {
    #[inline]
    fn obs_key(&self) -> u64 {
        // -0.0 and 0.0 compare equal: one key.
        let x = if self.0 == 0.0 { 0.0 } else { self.0 };
        stable_hash(&x.to_bits())
    }
}

impl<const N: usize> ObsKey for Continuous<[f64; N]> {
    #[inline]
    fn obs_key(&self) -> u64 {
        let bits = self.0.map(|x| if x == 0.0 { 0u64 } else { x.to_bits() });
        stable_hash(&bits)
    }
}
