//! A POMDP whose observation is a real number (`pomdp::Continuous`), written as a new user
//! would: a hidden, drifting room temperature read by a noisy thermometer. The particle
//! filter weighs particles by the reading's density and matches the Kalman filter (the exact
//! posterior of a linear-Gaussian model) within 4 standard errors; the episode simulator runs
//! it with a planner of the user's own, the same episode for the same seed.

use cardespot::pomdp::{
    BeliefUpdater, Continuous, ParticleBelief, ParticleFilter, PlanInfo, Planner, PlannerSeeds,
    Pomdp, SimConfig, Step, ValuedAction, run_episode,
};
use cardespot::rng::{Stream, stream};
use rand::RngExt;
use rand_distr::{Distribution as _, StandardNormal};

/// x′ = x + N(0, DRIFT²) while waiting; a reading z = x′ + N(0, NOISE²).
const DRIFT: f64 = 0.3;
const NOISE: f64 = 0.8;
const PRIOR: (f64, f64) = (20.0, 2.0); // mean, standard deviation

struct Room;

impl Room {
    const WAIT: usize = 0;
    const STOP: usize = 1;
}

fn density(z: f64, x: f64) -> f64 {
    let u = (z - x) / NOISE;
    (-0.5 * u * u).exp() / (NOISE * (2.0 * std::f64::consts::PI).sqrt())
}

impl Pomdp for Room {
    type State = f64;
    type Obs = Continuous<f64>;
    fn num_actions(&self) -> usize {
        2
    }
    fn discount(&self) -> f64 {
        0.95
    }
    fn step(
        &self,
        x: &f64,
        a: usize,
        rng: &mut Stream,
    ) -> cardespot::Result<Step<f64, Continuous<f64>>> {
        if a == Room::STOP {
            // Stopping pays for being near 21 °C.
            return Ok(Step {
                next: *x,
                reward: -(x - 21.0).abs(),
                obs: Continuous(0.0),
                terminal: true,
            });
        }
        let e: f64 = StandardNormal.sample(rng);
        let next = x + DRIFT * e;
        let n: f64 = StandardNormal.sample(rng);
        Ok(Step {
            next,
            reward: -0.1,
            obs: Continuous(next + NOISE * n),
            terminal: false,
        })
    }
    /// The reading's density, not an equality test: what a continuous observation needs (the
    /// particle filter's `weighted_step` and POMCPOW both weigh by it).
    fn scored_step(
        &self,
        x: &f64,
        a: usize,
        obs: Continuous<f64>,
        rng: &mut Stream,
    ) -> cardespot::Result<(Step<f64, Continuous<f64>>, f64)> {
        let out = self.step(x, a, rng)?;
        let like = if out.terminal {
            0.0
        } else {
            density(obs.0, out.next)
        };
        Ok((out, like))
    }
    fn initial_belief(&self) -> Vec<(f64, f64)> {
        // 4,000 draws of the prior, from a fixed stream.
        let mut rng = stream(99, 0, 0);
        (0..4000)
            .map(|_| {
                let e: f64 = StandardNormal.sample(&mut rng);
                (PRIOR.0 + PRIOR.1 * e, 1.0)
            })
            .collect()
    }
    fn max_reward(&self) -> f64 {
        0.0
    }
    fn best_worst_action(&self) -> ValuedAction {
        ValuedAction {
            action: Room::WAIT,
            value: -2.0,
        }
    }
}

fn mean_var(b: &ParticleBelief<f64>) -> (f64, f64) {
    let m: f64 = b.states().iter().zip(b.weights()).map(|(x, w)| x * w).sum();
    let v: f64 = b
        .states()
        .iter()
        .zip(b.weights())
        .map(|(x, w)| w * (x - m) * (x - m))
        .sum();
    (m, v)
}

#[test]
fn the_particle_filter_matches_the_kalman_filter() {
    let readings = [21.3, 20.7, 22.1, 21.8];
    let mut rng = stream(5, 0, 0);
    let n = 20_000;
    let mut belief = ParticleBelief::from_weighted(
        (0..n)
            .map(|_| {
                let e: f64 = StandardNormal.sample(&mut rng);
                (PRIOR.0 + PRIOR.1 * e, 1.0)
            })
            .collect(),
    )
    .unwrap();
    let mut filter = ParticleFilter::new(n);
    let (mut m, mut p) = (PRIOR.0, PRIOR.1 * PRIOR.1);
    for (t, z) in readings.into_iter().enumerate() {
        filter
            .update(&Room, &mut belief, Room::WAIT, Continuous(z), t, &mut rng)
            .unwrap();
        // Kalman: predict, then update.
        p += DRIFT * DRIFT;
        let k = p / (p + NOISE * NOISE);
        m += k * (z - m);
        p *= 1.0 - k;
        let (pm, pv) = mean_var(&belief);
        // The estimate of the mean has a standard error of about √(P / ESS); resampling adds
        // at most as much again.
        let se = (p / belief.ess().min(n as f64)).sqrt();
        assert!(
            (pm - m).abs() < 4.0 * 2.0 * se,
            "step {t}: mean {pm} vs Kalman {m} (SE {se})"
        );
        assert!(
            (pv / p - 1.0).abs() < 0.1,
            "step {t}: variance {pv} vs Kalman {p}"
        );
    }
}

/// The user's own planner: stop once the belief's mean is within 0.5 °C of 21.
struct StopNear21;

impl Planner<Room> for StopNear21 {
    fn plan(
        &mut self,
        _m: &Room,
        b: &ParticleBelief<f64>,
        seed: u64,
    ) -> cardespot::Result<PlanInfo> {
        let (mean, _) = mean_var(b);
        // A touch of randomness from the planner's own stream, as a real planner has.
        let jitter = stream(seed, 1, 0).random::<f64>() * 0.01;
        let a = if (mean - 21.0).abs() < 0.5 + jitter {
            Room::STOP
        } else {
            Room::WAIT
        };
        Ok(PlanInfo::new(a))
    }
}

#[test]
fn an_episode_with_continuous_readings_is_a_function_of_its_seed() {
    let sim = SimConfig::default()
        .max_steps(30)
        .record_states(true)
        .planner_seeds(PlannerSeeds::PerHistory { seed: 3 });
    let run = |seed| {
        run_episode(
            &Room,
            &Room,
            &mut StopNear21,
            &mut ParticleFilter::new(2000),
            seed,
            &sim,
        )
        .unwrap()
    };
    let (a, b) = (run(11), run(11));
    assert_eq!(a.actions, b.actions);
    assert_eq!(a.discounted_return.to_bits(), b.discounted_return.to_bits());
    assert_eq!(a.states.len(), a.steps + 1);
    // It stops only when the belief says so, and a stop ends the episode.
    assert!(a.steps <= 30);
    if a.actions.last() == Some(&Room::STOP) {
        assert_eq!(a.actions.iter().filter(|x| **x == Room::STOP).count(), 1);
    }
    // Another seed, another world.
    let c = run(12);
    assert!(c.actions != a.actions || c.discounted_return != a.discounted_return);
}
