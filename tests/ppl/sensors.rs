//! The sensors a robot's model reaches for, used as a new user would: a sonar (`RangeSensor`)
//! locating a robot in a corridor by exact inference and by a planner, and a GPS that rounds
//! its fixes (`RoundedNormal`) whose noise the learner recovers through Φ.

use cardespot::dist::{Distribution, RangeSensor, RoundedNormal, Support};
use cardespot::learn::tape::Var;
use cardespot::learn::{AdamConfig, Dataset, MapConfig, fit_map};
use cardespot::prelude::*;
use cardespot::rand::RngExt;

/// A robot somewhere in cells 0..5 of a corridor (1 m each), a wall at 5 m, a sonar of 6 m
/// range with 5% dropouts reporting 0.5 m cells.
#[model]
fn corridor() -> usize {
    let cell = sample!("cell" => UniformInt::new(5)?);
    let distance = 5.0 - cell as f64 - 0.5;
    observe!("sonar" => RangeSensor::new(distance, 0.4, 6.0, 0.05, 0.5)?, 0);
    cell
}

#[model]
fn corridor_reading() -> usize {
    let cell = sample!("cell" => UniformInt::new(5)?);
    let distance = 5.0 - cell as f64 - 0.5;
    sample!("sonar" => RangeSensor::new(distance, 0.4, 6.0, 0.05, 0.5)?)
}

#[test]
fn a_sonar_reading_locates_the_robot_by_bayes_rule() {
    // Reading cell 3 ([1.5, 2.0) m): most likely the robot is in cell 3, whose centre is 1.5 m
    // from the wall, rather than cell 2 (2.5 m), whose readings fall there far less often.
    let sonar = |cell: usize| RangeSensor::new(4.5 - cell as f64, 0.4, 6.0, 0.05, 0.5).unwrap();
    let reading = 3usize;
    let like: Vec<f64> = (0..5)
        .map(|c| Distribution::<f64>::log_prob(&sonar(c), &reading).exp())
        .collect();
    let total: f64 = like.iter().sum();
    let post = corridor()
        .condition(values! { sonar => reading })
        .enumerate()
        .unwrap();
    for (c, l) in like.iter().enumerate() {
        let p = post.probability(|x| *x == c);
        assert!(
            (p - l / total).abs() < 1e-12,
            "cell {c}: {p} vs {}",
            l / total
        );
    }
    assert!(post.probability(|x| *x == 3) > 0.5);
    // The reading's marginal sums the sensor over the prior: 0.2 Σ_c P(3 | c).
    assert!((post.evidence() - 0.2 * total).abs() < 1e-12);
    // Every reading's probability, enumerated, sums to one.
    let readings = corridor_reading().enumerate().unwrap();
    let sum: f64 = (0..=12).map(|k| readings.probability(|r| *r == k)).sum();
    assert!((sum - 1.0).abs() < 1e-12);
    // The maximum reading: the dropouts, and hits at 6 m or more.
    let past_max: f64 = (0..5)
        .map(|c| 1.0 - cardespot::real::normal_cdf((6.0 - (4.5 - c as f64)) / 0.4))
        .sum();
    let p_max = 0.05 + 0.95 * 0.2 * past_max;
    assert!((readings.probability(|r| *r == 12) - p_max).abs() < 1e-12);
}

/// A fix of a known position 0 m, σ to learn, reported in 0.5 m cells.
#[model]
fn gps<R: Real>() -> i64 {
    let sigma = param!(1.0, Support::Positive);
    sample!("fix" => RoundedNormal::with_params(R::zero(), sigma, 0.5)?)
}

#[test]
fn the_learner_recovers_a_rounded_sensors_noise_through_phi() {
    // 2,000 fixes from σ = 0.7, drawn with the crate's own sampler.
    let truth = RoundedNormal::new(0.0, 0.7, 0.5).unwrap();
    let mut rng = cardespot::rng::stream(21, 0, 0);
    let mut data = Dataset::new(&["fix"]).unwrap();
    let mut fixes = Vec::new();
    for _ in 0..2000 {
        let k: i64 = rng.sample(truth);
        fixes.push(k);
        data.push_values([k]).unwrap();
    }
    let cfg = MapConfig::default()
        .adam(AdamConfig::default().lr(0.02))
        .steps(3000);
    let fit = fit_map(&gps::<Var>(), &data.group(), &cfg).unwrap();
    let sigma = fit.params.get("sigma").unwrap()[0];
    // The oracle: the maximum of the exact log-likelihood, by golden-section search.
    let log_lik = |s: f64| {
        let d = RoundedNormal::new(0.0, s, 0.5).unwrap();
        fixes
            .iter()
            .map(|k| Distribution::<f64>::log_prob(&d, k))
            .sum::<f64>()
    };
    let (mut a, mut b) = (0.2, 2.0);
    let g = (5f64.sqrt() - 1.0) / 2.0;
    for _ in 0..80 {
        let (c, d) = (b - g * (b - a), a + g * (b - a));
        if log_lik(c) > log_lik(d) {
            b = d;
        } else {
            a = c;
        }
    }
    let mle = (a + b) / 2.0;
    assert!(
        (sigma - mle).abs() < 1e-3,
        "fitted σ {sigma}, maximum likelihood {mle}"
    );
    // And the MLE is near the truth (SE of σ̂ about 0.7 / √4000 ≈ 0.011).
    assert!(
        (mle - 0.7).abs() < 4.0 * 0.7 / (2.0 * 2000f64).sqrt(),
        "{mle}"
    );
}
