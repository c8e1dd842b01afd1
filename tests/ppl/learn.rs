//! The learner: gradients against finite differences, closed-form MAPs, the paper's GridWorld
//! accuracy, identifiability with U hidden, saving, and bad input.

use cardespot::dist::{
    Bernoulli, Beta, Categorical, Dirichlet, Distribution, Gamma, MultivariateNormal, Normal,
    Simplex, Support, Uniform,
};
use cardespot::effects::Assignment;
use cardespot::learn::tape::{self, Var};
use cardespot::learn::{AdamConfig, transform};
use cardespot::learn::{Dataset, MapConfig, Params, WithParams, fit_map};
use cardespot::models::gridworld::learning::{generate, grid_learner, true_params};
use cardespot::models::gridworld::{Action, Grid};
use cardespot::prelude::*;
use cardespot::value::Value;
use nalgebra::{Matrix2, Vector2};

// The GridWorld experiment's scores, from the example that reports them.
#[path = "../../examples/gridworld_confounded/scores.rs"]
#[allow(dead_code)]
mod scores;
use scores::{
    closed_form_map, data_entropy, interventional_table, observational_table, transition_kl,
};

/// Checks d f / d θ from the tape against central differences of the f64 version.
fn check_grad(name: &str, theta: &[f64], f: impl Fn(&[Var]) -> Var) {
    tape::reset();
    let vars: Vec<Var> = theta.iter().map(|t| Var::input(*t)).collect();
    let out = f(&vars);
    let g = tape::gradient(out).unwrap();
    for i in 0..theta.len() {
        let h = 1e-6 * theta[i].abs().max(1.0);
        let mut up = theta.to_vec();
        let mut down = theta.to_vec();
        up[i] += h;
        down[i] -= h;
        let c = |t: &[f64]| f(&t.iter().map(|x| Var::constant(*x)).collect::<Vec<_>>()).value();
        let fd = (c(&up) - c(&down)) / (2.0 * h);
        let ad = g.wrt(vars[i]);
        assert!(
            (fd - ad).abs() < 1e-6 * fd.abs().max(1.0),
            "{name}: ∂/∂θ{i} tape {ad} vs finite difference {fd}"
        );
    }
}

#[test]
fn every_log_prob_gradient_matches_finite_differences() {
    // θ = (parameters…, value) for each distribution.
    check_grad("Normal", &[0.3, 1.7, -0.4], |t| {
        Normal::with_params(t[0], t[1]).unwrap().log_prob(&t[2])
    });
    check_grad("Gamma", &[2.5, 1.3, 0.8], |t| {
        Gamma::with_params(t[0], t[1]).unwrap().log_prob(&t[2])
    });
    check_grad("Beta", &[2.2, 3.1, 0.35], |t| {
        Beta::with_params(t[0], t[1]).unwrap().log_prob(&t[2])
    });
    // The sensors: a rounded reading near its mean, one in the upper tail, a clamped end cell,
    // and a range sensor (range, noise, dropout).
    for (k, loc) in [(1i64, 0.7), (6, 0.1), (-2, 0.4)] {
        check_grad("RoundedNormal", &[loc, 0.9], move |t| {
            cardespot::dist::RoundedNormal::with_params(t[0], t[1], 0.5)
                .unwrap()
                .saturating(-2, 8)
                .unwrap()
                .log_prob(&k)
        });
    }
    for k in [3usize, 8] {
        check_grad("RangeSensor", &[2.2, 0.4, 0.1], move |t| {
            cardespot::dist::RangeSensor::with_params(t[0], t[1], 4.0, t[2], 0.5)
                .unwrap()
                .log_prob(&k)
        });
    }
    check_grad("Uniform", &[-1.0, 2.5, 0.5], |t| {
        Uniform::with_bounds(t[0], t[1]).unwrap().log_prob(&t[2])
    });
    check_grad("Bernoulli", &[0.3], |t| {
        Bernoulli::with_prob(t[0]).unwrap().log_prob(&true)
            + Bernoulli::with_prob(t[0]).unwrap().log_prob(&false) * 2.0
    });
    check_grad("Categorical", &[0.2, 0.5, 0.3], |t| {
        // Renormalise so the finite differences stay on the simplex.
        let s = t[0] + t[1] + t[2];
        let p = [t[0] / s, t[1] / s, t[2] / s];
        Categorical::<usize, Var>::with_probs(&p)
            .unwrap()
            .log_prob(&1)
    });
    check_grad(
        "MultivariateNormal",
        &[0.3, -0.5, 1.4, 0.6, 0.8, 1.1, -0.2],
        |t| {
            let mean = Vector2::new(t[0], t[1]);
            let l = Matrix2::new(t[2], Var::constant(0.0), t[3], t[4]);
            MultivariateNormal::with_cholesky(mean, l)
                .unwrap()
                .log_prob(&Vector2::new(t[5], t[6]))
        },
    );
    check_grad("Dirichlet", &[1.5, 2.0, 3.5, 0.2, 0.3], |t| {
        let x = Simplex::from_slice(&[t[3], t[4], Var::constant(1.0) - t[3] - t[4]]);
        Dirichlet::with_concentration(&t[..3]).unwrap().log_prob(&x)
    });
    // The bijections too.
    check_grad("simplex transform", &[0.4, -1.2, 2.0], |t| {
        let p = transform::constrain(cardespot::dist::Support::Simplex(4), t);
        p[0] * 2.0 + p[3].ln()
    });
    check_grad("interval transform", &[0.7], |t| {
        transform::constrain(
            cardespot::dist::Support::Interval {
                low: -2.0,
                high: 5.0,
            },
            t,
        )[0]
        .powi(2)
    });
}

/// Normal observations with a Normal prior on the mean and a Gamma prior on the scale.
#[model]
fn normal_model<R: Real>() -> R {
    let mu = param!(prior = Normal::with_params(R::from_f64(1.0), R::from_f64(3.0))?);
    let sigma = param!(prior = Gamma::with_params(R::from_f64(3.0), R::from_f64(2.0))?);
    let x = sample!(Normal::with_params(mu, sigma)?);
    x
}

#[test]
fn a_continuous_model_recovers_its_closed_form_map() {
    let xs = [2.1, 3.4, 1.9, 2.8, 3.9, 2.2, 3.1, 2.5];
    let mut data = Dataset::new(&["x"]).unwrap();
    for x in xs {
        data.push_values([x]).unwrap();
    }
    let cfg = MapConfig::default()
        .adam(AdamConfig::default().lr(0.05))
        .steps(20_000);
    let fit = fit_map(&normal_model::<Var>(), &data.group(), &cfg).unwrap();
    let mu = fit.params.get("mu").unwrap()[0];
    let sigma = fit.params.get("sigma").unwrap()[0];
    // The MAP solves ∂/∂μ = 0 and ∂/∂σ = 0:
    //   μ = (μ₀/τ² + Σx/σ²) / (1/τ² + n/σ²),
    //   (a − 1 − n)σ² − bσ³ + Σ(x − μ)² = 0   (prior Gamma(a, rate b));
    // solved here by fixed-point iteration.
    let (m0, tau, a, b) = (1.0, 3.0, 3.0, 2.0);
    let n = xs.len() as f64;
    let (mut m, mut s) = (2.0f64, 1.0f64);
    for _ in 0..10_000 {
        m = (m0 / (tau * tau) + xs.iter().sum::<f64>() / (s * s))
            / (1.0 / (tau * tau) + n / (s * s));
        let ss: f64 = xs.iter().map(|x| (x - m) * (x - m)).sum();
        // Newton on g(σ) = (a−1−n)σ² − bσ³ + ss.
        for _ in 0..50 {
            let g = (a - 1.0 - n) * s * s - b * s.powi(3) + ss;
            let dg = 2.0 * (a - 1.0 - n) * s - 3.0 * b * s * s;
            s -= g / dg;
        }
    }
    assert!(
        (mu - m).abs() < 1e-4,
        "mu {mu} vs {m}, sigma {sigma} vs {s}"
    );
    assert!((sigma - s).abs() < 1e-4, "sigma {sigma} vs {s}");
}

fn gridworld_fit(data: &Dataset, lr: f64) -> cardespot::learn::Fit {
    let world = Grid::paper();
    let cfg = MapConfig::default()
        .adam(AdamConfig::default().lr(lr))
        .steps(5_001);
    fit_map(&grid_learner::<Var>(&world, 0.5), &data.group(), &cfg).unwrap()
}

#[test]
fn gridworld_learning_matches_the_paper_and_the_closed_form() {
    let world = Grid::paper();
    let data = generate(&world, 800_000, 0.5, 2024).unwrap();
    let grouped = data.group();
    assert_eq!(grouped.total(), 800_000);
    let truth = true_params(&world).unwrap();

    // The paper's settings: lr = 0.01, 5,001 steps.
    let fit = gridworld_fit(&data, 0.01);
    let p_u = fit.params.get("p_u").unwrap();
    for (l, t) in p_u.iter().zip([0.1, 0.8, 0.1]) {
        assert!((l - t).abs() < 0.002, "P(U) {p_u:?}");
    }
    let learned = interventional_table(&fit.params);
    let exact = interventional_table(&truth);
    for a in 0..4 {
        for d in 0..4 {
            assert!(
                (learned[a][d] - exact[a][d]).abs() < 0.01,
                "P(ΔS | do(A = {a})) [{d}]: {} vs {}",
                learned[a][d],
                exact[a][d]
            );
        }
    }
    let (kl_mean, _kl_max) = transition_kl(&world, &truth, &fit.params);
    assert!(kl_mean <= 0.0021, "KL {kl_mean}");
    let h = data_entropy(&world, 0.5).unwrap();
    assert!(
        (fit.final_loss() - h).abs() < 0.01 * h,
        "loss {} vs entropy {h}",
        fit.final_loss()
    );
    // The loss decreased.
    assert!(fit.losses[0] > fit.final_loss());

    // With uniform Dirichlet priors the MAP is the normalised counts. Zero counts put the MAP on
    // the simplex's boundary, which an unconstrained optimiser approaches only asymptotically:
    // lr = 0.1 gets there within 1e-4 in 5,001 steps (lr = 0.01 leaves ~1e-3 on those entries).
    let fit = gridworld_fit(&data, 0.1);
    let cf = closed_form_map(&grouped);
    for p in &cf.params {
        let l = fit.params.get(&p.site).unwrap();
        for (a, b) in l.iter().zip(&p.value) {
            assert!(
                (a - b).abs() < 1e-4,
                "{}: learned {l:?} vs counts {:?}",
                p.site,
                p.value
            );
        }
    }
}

#[test]
fn with_u_hidden_the_observational_quantities_are_identified_and_p_u_splits_are_not() {
    let world = Grid::paper();
    let data = generate(&world, 200_000, 0.5, 7).unwrap().hide("u");
    let fit = gridworld_fit(&data, 0.05);
    let truth = true_params(&world).unwrap();
    // P(A | UC) = Σᵤ P(u) P(A | u) pins P(U = 0°) (the ±90° rows of the reflex are equal, so
    // only their sum is identified).
    let p_u = fit.params.get("p_u").unwrap();
    assert!((p_u[1] - 0.8).abs() < 0.01, "{p_u:?}");
    // P_0 does not involve U: identified.
    for a in 0..4 {
        let site = format!("p_0[{a}]");
        for (l, t) in fit
            .params
            .get(&site)
            .unwrap()
            .iter()
            .zip(truth.get(&site).unwrap())
        {
            assert!((l - t).abs() < 0.01, "{site}");
        }
    }
    // The observational mixture P(ΔS | A, UC) is what the data show: identified.
    let learned = observational_table(&world, &fit.params);
    let exact = observational_table(&world, &truth);
    for a in 0..4 {
        for d in 0..4 {
            assert!((learned[a][d] - exact[a][d]).abs() < 0.01, "obs [{a}][{d}]");
        }
    }
}

#[test]
fn fitted_params_save_reload_and_plug_back_into_the_model() {
    let world = Grid::paper();
    let truth = true_params(&world).unwrap();
    let json = truth.to_json().unwrap();
    let back = Params::from_json(&json).unwrap();
    assert_eq!(truth, back);
    let path = std::env::temp_dir().join("cardespot_params_test.json");
    truth.save(&path).unwrap();
    assert_eq!(Params::load(&path).unwrap(), truth);
    // The learning model with the true parameters reproduces the ground-truth SCM's tables.
    let m = WithParams::new(grid_learner::<f64>(&world, 0.5), &back).unwrap();
    let q = m
        .clone()
        .condition(values! { uc => true })
        .intervene(values! { a => Action::Up })
        .enumerate()
        .unwrap();
    let p = q
        .site_probability("delta", cardespot::models::gridworld::Shift::North)
        .unwrap();
    assert!((p - 0.73).abs() < 1e-12, "{p}");
    let q = m
        .condition(values! { uc => true, a => Action::Up })
        .enumerate()
        .unwrap();
    let p = q
        .site_probability("delta", cardespot::models::gridworld::Shift::North)
        .unwrap();
    assert!((p - 0.0445 / 0.21).abs() < 1e-12, "{p}");
}

#[test]
fn mini_batches_and_the_stopping_rule() {
    let world = Grid::paper();
    let data = generate(&world, 100_000, 0.5, 3).unwrap();
    let cfg = MapConfig::default()
        .adam(AdamConfig::default().lr(0.05))
        .steps(1_500)
        .batch(Some(2_000))
        .seed(5);
    let fit = fit_map(&grid_learner::<Var>(&world, 0.5), &data.group(), &cfg).unwrap();
    let p_u = fit.params.get("p_u").unwrap();
    for (l, t) in p_u.iter().zip([0.1, 0.8, 0.1]) {
        assert!((l - t).abs() < 0.02, "P(U) {p_u:?}");
    }
    let stop = MapConfig::default()
        .steps(5_001)
        .rel_tol(Some(1e-7))
        .adam(AdamConfig::default().lr(0.05));
    let fit = fit_map(&grid_learner::<Var>(&world, 0.5), &data.group(), &stop).unwrap();
    assert!(
        fit.converged && fit.losses.len() < 5_001,
        "{}",
        fit.losses.len()
    );
}

#[test]
fn bad_learning_input_is_a_clear_error() {
    let world = Grid::paper();
    let model = grid_learner::<Var>(&world, 0.5);
    let cfg = MapConfig::default().steps(3);
    // A record naming a site the model lacks.
    let mut d = Dataset::new(&["uc", "delt"]).unwrap();
    d.push_values([true.to_value(), Action::Up.to_value()])
        .unwrap();
    let e = fit_map(&model, &d.group(), &cfg).unwrap_err();
    assert!(
        e.to_string().contains("`delt`") && e.to_string().contains("did you mean `delta`"),
        "{e}"
    );
    // A value of the wrong type.
    let mut d = Dataset::new(&["a"]).unwrap();
    d.push_values([1.5]).unwrap();
    let e = fit_map(&model, &d.group(), &cfg).unwrap_err();
    assert!(
        matches!(e, Error::WrongType { .. }) && e.to_string().contains("`a`"),
        "{e}"
    );
    // A record of probability zero: outside the influence cell the reflex is uniform, but a
    // record with uc = false and u's probability... use an impossible survey share instead.
    let mut d = Dataset::new(&["uc"]).unwrap();
    d.push_values([true]).unwrap();
    let e = fit_map(&grid_learner::<Var>(&world, 0.0), &d.group(), &cfg).unwrap_err();
    assert!(
        matches!(e, Error::ZeroEvidence { .. }) && e.to_string().contains("uc"),
        "{e}"
    );
    // A divergent learning rate.
    let mut d = Dataset::new(&["x"]).unwrap();
    for x in [1.0, 2.0, 30.0] {
        d.push_values([x]).unwrap();
    }
    let wild = MapConfig::default()
        .adam(AdamConfig::default().lr(1e6))
        .steps(50);
    let e = fit_map(&normal_model::<Var>(), &d.group(), &wild).unwrap_err();
    assert!(
        matches!(e, Error::Diverged { .. }) && e.to_string().contains("parameter `"),
        "{e}"
    );
    assert!(e.to_string().contains("learning rate"), "{e}");
    let e = fit_map(
        &model,
        &d.group(),
        &cfg.clone().adam(AdamConfig::default().lr(-1.0)),
    )
    .unwrap_err();
    assert!(e.to_string().contains("learning rate"), "{e}");
}

/// Normal observations with parameters but no priors: the MAP is the maximum likelihood.
#[model]
fn normal_mle<R: Real>() -> R {
    let mu = param!(0.0);
    let sigma = param!(1.0, Support::Positive);
    let x = sample!(Normal::with_params(mu, sigma)?);
    x
}

#[test]
fn param_sites_without_priors_fit_the_maximum_likelihood() {
    let xs = [2.1, 3.4, 1.9, 2.8, 3.9, 2.2, 3.1, 2.5];
    let mut data = Dataset::new(&["x"]).unwrap();
    for x in xs {
        data.push_values([x]).unwrap();
    }
    let cfg = MapConfig::default()
        .adam(AdamConfig::default().lr(0.05))
        .steps(20_000);
    let fit = fit_map(&normal_mle::<Var>(), &data.group(), &cfg).unwrap();
    let n = xs.len() as f64;
    let mean = xs.iter().sum::<f64>() / n;
    let sd = (xs.iter().map(|x| (x - mean) * (x - mean)).sum::<f64>() / n).sqrt();
    let mu = fit.params.get("mu").unwrap()[0];
    let sigma = fit.params.get("sigma").unwrap()[0];
    assert!(
        (mu - mean).abs() < 1e-4 && (sigma - sd).abs() < 1e-4,
        "{mu} {sigma} vs {mean} {sd}"
    );
    // Outside learning, a parameter is a point mass at its value: the initial one, or the fit.
    let q = normal_mle::<f64>()
        .condition(values! { x => 0.0 })
        .enumerate()
        .unwrap();
    let lp = -0.5 * (2.0 * std::f64::consts::PI).ln();
    assert!((q.log_evidence() - lp).abs() < 1e-12);
    let fitted = WithParams::new(normal_mle::<f64>(), &fit.params)
        .unwrap()
        .condition(values! { x => mean })
        .enumerate()
        .unwrap();
    let lp =
        -sigma.ln() - 0.5 * (2.0 * std::f64::consts::PI).ln() - 0.5 * ((mean - mu) / sigma).powi(2);
    assert!((fitted.log_evidence() - lp).abs() < 1e-9);
}

/// A parameter visited only on some records: `q` only when `g` is false.
#[model]
fn branch_param<R: Real>() -> bool {
    let g = sample!(Bernoulli::<R>::with_prob(R::from_f64(0.5))?);
    let mut out = g;
    if !g {
        let q = param!(prior = Beta::with_params(R::from_f64(1.0), R::from_f64(1.0))?);
        out = sample!(Bernoulli::with_prob(q)?);
    }
    out
}

#[test]
fn the_model_s_own_effects_hold_while_it_learns() {
    use cardespot::Error;
    let cfg = MapConfig::default()
        .adam(AdamConfig::default().lr(0.05))
        .steps(2_000);
    // Under the model's own do(g = false), `out` ~ Bernoulli(q) on every record: with a flat
    // prior the MAP is the share of trues, 3 / 10.
    let mut d = Dataset::new(&["out"]).unwrap();
    for i in 0..10 {
        d.push_values([i < 3]).unwrap();
    }
    let doing = branch_param::<Var>().intervene(values! { g => false });
    let q = fit_map(&doing, &d.group(), &cfg)
        .unwrap()
        .params
        .get("q")
        .unwrap()[0];
    assert!((q - 0.3).abs() < 1e-3, "q = {q}");
    // A name of the model's own effect that is not a site: refused before any step.
    let e = fit_map(
        &branch_param::<Var>().condition(values! { nope => true }),
        &d.group(),
        &cfg,
    )
    .unwrap_err();
    assert!(matches!(e, Error::UnknownSite { .. }), "{e:?}");
    // A strict condition of the model's own that no record's run visits (every record has
    // g = true, so `out` is never a site): refused once every record has been scored, as a
    // query refuses it. Before, the learner ran the model without its effects' checks.
    let mut d = Dataset::new(&["g"]).unwrap();
    for _ in 0..5 {
        d.push_values([true]).unwrap();
    }
    let e = fit_map(
        &branch_param::<Var>().condition(values! { out => true }),
        &d.group(),
        &cfg,
    )
    .unwrap_err();
    assert!(
        matches!(&e, Error::SiteNotVisited { site, .. } if site == "out"),
        "{e:?}"
    );
    // Lenient, it is allowed.
    assert!(
        fit_map(
            &branch_param::<Var>()
                .condition(values! { out => true })
                .lenient(),
            &d.group(),
            &cfg,
        )
        .is_ok()
    );
    // A group of count 0 is never scored, and does not keep the check from running: the one
    // record that would visit `out` has count 0.
    let groups = cardespot::learn::Grouped::from_counts(vec![
        (values! { g => true }, 5),
        (values! { g => false }, 0),
    ])
    .unwrap();
    let e = fit_map(
        &branch_param::<Var>().condition(values! { out => true }),
        &groups,
        &cfg,
    )
    .unwrap_err();
    assert!(
        matches!(&e, Error::SiteNotVisited { site, .. } if site == "out"),
        "{e:?}"
    );
}

#[test]
fn mini_batches_leave_unvisited_parameters_alone() {
    // 400 records with g = true (where `out` is not a site); with g = false, 100 of 400 have
    // out = true.
    let mut d = Dataset::new(&["g", "out"]).unwrap();
    for i in 0..800 {
        if i < 400 {
            d.push(&[Some(true.to_value()), None]).unwrap();
        } else {
            d.push_values([false, i < 500]).unwrap();
        }
    }
    for seed in 0..4 {
        let cfg = MapConfig::default()
            .adam(AdamConfig::default().lr(0.01))
            .steps(3_000)
            .batch(Some(4))
            .seed(seed);
        let fit = fit_map(&branch_param::<Var>(), &d.group(), &cfg).unwrap();
        let q = fit.params.get("q").unwrap()[0];
        // The MAP with a flat prior is 100 / 400; noisy mini-batches of 4 land near it.
        assert!((q - 0.25).abs() < 0.08, "seed {seed}: q = {q}");
    }
}

#[test]
fn more_bad_learning_input() {
    // A continuous site missing from some records cannot become a shared parameter.
    let mut d = Dataset::new(&["x"]).unwrap();
    for _ in 0..5 {
        d.push_values([2.0]).unwrap();
    }
    d.push(&[None]).unwrap();
    let e = fit_map(
        &normal_model::<Var>(),
        &d.group(),
        &MapConfig::default().steps(5),
    )
    .unwrap_err();
    assert!(
        e.to_string().contains("`x`") && e.to_string().contains("missing"),
        "{e}"
    );
    // Groups whose counts are all zero are no data.
    let empty = cardespot::learn::Grouped::from_counts(vec![(Assignment::new(), 0)]).unwrap();
    let e = fit_map(
        &normal_model::<Var>(),
        &empty,
        &MapConfig::default().batch(Some(1)),
    )
    .unwrap_err();
    assert!(e.to_string().contains("empty"), "{e}");
    // powi(0) has derivative 0 everywhere, including at 0.
    tape::reset();
    let x = Var::input(0.0);
    let g = tape::gradient(x.powi(0) + x).unwrap();
    assert_eq!(g.wrt(x), 1.0);
}

/// A 2-D normal whose mean and Cholesky factor are parameters without priors.
#[model]
fn mvn_mle<R: Real>() -> Vector2<R> {
    let m0 = param!(0.0);
    let m1 = param!(0.0);
    let l00 = param!(1.0, Support::Positive);
    let l10 = param!(0.0);
    let l11 = param!(1.0, Support::Positive);
    let mean = Vector2::new(m0, m1);
    let l = Matrix2::new(l00, R::zero(), l10, l11);
    let x = sample!(MultivariateNormal::with_cholesky(mean, l)?);
    x
}

fn mvn_data() -> (Vec<Vector2<f64>>, Dataset) {
    let xs: Vec<Vector2<f64>> = [
        (1.2, 0.4),
        (2.5, 1.9),
        (0.3, -0.6),
        (1.8, 1.1),
        (2.9, 2.4),
        (1.1, 0.2),
        (0.7, 0.9),
        (2.2, 1.3),
        (1.6, 0.3),
        (2.0, 1.7),
    ]
    .iter()
    .map(|&(a, b)| Vector2::new(a, b))
    .collect();
    let mut data = Dataset::new(&["x"]).unwrap();
    for x in &xs {
        data.push(&[Some(x.to_value())]).unwrap();
    }
    (xs, data)
}

/// The maximum-likelihood mean and Cholesky factor have a closed form: the sample mean and
/// the Cholesky factor of the (biased) sample covariance.
#[test]
fn a_multivariate_normal_learns_its_mean_and_cholesky_factor() {
    let (xs, data) = mvn_data();
    let n = xs.len() as f64;
    let mean = xs.iter().sum::<Vector2<f64>>() / n;
    let cov = xs
        .iter()
        .map(|x| (x - mean) * (x - mean).transpose())
        .sum::<Matrix2<f64>>()
        / n;
    let l = cov.cholesky().unwrap().l();
    let cfg = MapConfig::default()
        .adam(AdamConfig::default().lr(0.02))
        .steps(200_000);
    let fit = fit_map(&mvn_mle::<Var>(), &data.group(), &cfg).unwrap();
    let got = |name: &str| fit.params.get(name).unwrap()[0];
    let want = [
        ("m0", mean[0]),
        ("m1", mean[1]),
        ("l00", l[(0, 0)]),
        ("l10", l[(1, 0)]),
        ("l11", l[(1, 1)]),
    ];
    for (name, w) in want {
        assert!(
            (got(name) - w).abs() < 1e-4,
            "{name}: fitted {} vs MLE {w}",
            got(name)
        );
    }
}

/// A latent vector with a multivariate-normal prior is fitted as one site: z ~ N(0, I), each
/// record x ~ N(z, I), so the MAP of z is n·x̄ / (n + 1).
#[model]
fn mvn_latent<R: Real>(records: usize) -> Vector2<R> {
    let z = param!(
        prior = MultivariateNormal::with_cholesky(
            Vector2::new(R::zero(), R::zero()),
            Matrix2::new(R::one(), R::zero(), R::zero(), R::one())
        )?
    );
    for i in 0..records {
        let x = sample!([i] => MultivariateNormal::with_cholesky(
            z,
            Matrix2::new(R::one(), R::zero(), R::zero(), R::one())
        )?);
        let _ = x;
    }
    z
}

#[test]
fn a_latent_multivariate_normal_site_gets_its_map() {
    let (xs, _) = mvn_data();
    let n = xs.len();
    let columns: Vec<String> = (0..n).map(|i| format!("x[{i}]")).collect();
    let names: Vec<&str> = columns.iter().map(String::as_str).collect();
    let mut data = Dataset::new(&names).unwrap();
    let row: Vec<Option<Value>> = xs.iter().map(|x| Some(x.to_value())).collect();
    data.push(&row).unwrap();
    let cfg = MapConfig::default()
        .adam(AdamConfig::default().lr(0.02))
        .steps(20_000);
    let fit = fit_map(&mvn_latent::<Var>(n), &data.group(), &cfg).unwrap();
    let z = fit.params.get("z").unwrap();
    let mean = xs.iter().sum::<Vector2<f64>>() / n as f64;
    let want = mean * (n as f64 / (n as f64 + 1.0));
    assert_eq!(z.len(), 2);
    for i in 0..2 {
        assert!(
            (z[i] - want[i]).abs() < 1e-4,
            "z[{i}] = {} vs {}",
            z[i],
            want[i]
        );
    }
}

/// A confounded linear-Gaussian SCM as a new user writes it first: the confounder `u` varies per
/// record but is written like a parameter.
#[model]
fn confounded_undeclared<R: Real>() -> R {
    let slope = param!(0.0);
    let u = sample!(Normal::with_params(R::zero(), R::one())?);
    let x = sample!(Normal::with_params(u, R::one())?);
    let y = sample!(Normal::with_params(slope * x + u, R::one())?);
    y
}

/// The same SCM with the confounder discrete (u = ±1), so each record sums it out.
#[model]
fn confounded_binary<R: Real>() -> R {
    let slope = param!(0.0);
    let effect_of_u = param!(0.0);
    let mean_x = param!(0.0);
    let up = sample!(Bernoulli::<R>::with_prob(R::from_f64(0.5))?);
    let u = if up { R::one() } else { -R::one() };
    let x = sample!(Normal::with_params(u + mean_x, R::one())?);
    let y = sample!(Normal::with_params(slope * x + effect_of_u * u, R::one())?);
    y
}

/// Draws (x, y) with u = ±1, x = u + e₁, y = 0.5·x + u + e₂.
fn confounded_records(n: usize, seed: u64) -> (Dataset, f64) {
    use rand::RngExt;
    let mut rng = cardespot::rng::stream(seed, 0, 0);
    let normal = rand_distr::StandardNormal;
    let mut d = Dataset::new(&["x", "y"]).unwrap();
    let (mut sx, mut sy, mut sxx, mut sxy) = (0.0, 0.0, 0.0, 0.0);
    for _ in 0..n {
        let u: f64 = if rng.random_bool(0.5) { 1.0 } else { -1.0 };
        let x = u + rng.sample::<f64, _>(normal);
        let y = 0.5 * x + u + rng.sample::<f64, _>(normal);
        d.push_values([x, y]).unwrap();
        sx += x;
        sy += y;
        sxx += x * x;
        sxy += x * y;
    }
    let nf = n as f64;
    let naive = (sxy - sx * sy / nf) / (sxx - sx * sx / nf);
    (d, naive)
}

#[test]
fn a_per_record_continuous_confounder_is_not_fitted_as_one_shared_value() {
    // Before: `u` became one global parameter, and the causal slope came out 1.48 (truth 0.5).
    let (data, _) = confounded_records(200, 3);
    let e = fit_map(
        &confounded_undeclared::<Var>(),
        &data.group(),
        &MapConfig::default(),
    )
    .unwrap_err();
    assert!(
        matches!(e, Error::UndeclaredParameter { ref site } if site == "u"),
        "{e:?}"
    );
    assert!(e.to_string().contains("param!(prior = ..)"), "{e}");
}

#[test]
fn a_discrete_confounder_summed_out_per_record_recovers_the_causal_slope() {
    // Regressing y on x gives 0.5 + 1/2 = 1.0 in the limit; the model with u summed out per
    // record recovers the causal slope 0.5. Its standard error with 600 records is about 0.05.
    let (data, naive) = confounded_records(600, 11);
    assert!((naive - 1.0).abs() < 0.15, "naive slope {naive}");
    let cfg = MapConfig::default()
        .adam(AdamConfig::default().lr(0.05))
        .steps(600);
    let fit = fit_map(&confounded_binary::<Var>(), &data.group(), &cfg).unwrap();
    let slope = fit.params.get("slope").unwrap()[0];
    let effect = fit.params.get("effect_of_u").unwrap()[0];
    assert!((slope - 0.5).abs() < 0.2, "slope {slope} (naive {naive})");
    assert!((effect - 1.0).abs() < 0.25, "effect of u {effect}");
}

#[test]
fn the_learner_reports_its_steps_to_an_observer() {
    use std::sync::Mutex;
    /// Records every call.
    #[derive(Default)]
    struct Log(Mutex<(u64, u64, Vec<String>, bool)>);
    impl cardespot::progress::Progress for Log {
        fn start(&self, total: u64, unit: &'static str) {
            assert_eq!(unit, "steps");
            self.0.lock().unwrap().0 = total;
        }
        fn advance(&self, n: u64, note: &str) {
            let mut l = self.0.lock().unwrap();
            l.1 += n;
            l.2.push(note.to_string());
        }
        fn finish(&self) {
            self.0.lock().unwrap().3 = true;
        }
    }
    let world = Grid::paper();
    let data = generate(&world, 2_000, 0.5, 3).unwrap();
    let cfg = MapConfig::default().steps(120);
    let log = Log::default();
    let fit = cardespot::learn::fit_map_with_progress(
        &grid_learner::<Var>(&world, 0.5),
        &data.group(),
        &cfg,
        &log,
    )
    .unwrap();
    let (total, done, notes, finished) = log.0.into_inner().unwrap();
    assert_eq!(total, 120);
    assert_eq!(done, fit.losses.len() as u64);
    assert_eq!(done, 120);
    assert!(finished);
    // Every 50 steps and at the end: steps 0, 50, 100 and the final pass.
    assert_eq!(notes.len(), 4);
    assert!(notes.iter().all(|n| n.starts_with("loss ")), "{notes:?}");
}
