//! Section 2: learning the dynamics from logged records, with U observed and with U hidden.

use std::time::Instant;

use cardespot::learn::tape::Var;
use cardespot::learn::{AdamConfig, Fit, MapConfig, Params, fit_map};
use cardespot::models::gridworld::Grid;
use cardespot::models::gridworld::learning::{generate, grid_learner, true_params};
use cardespot::prelude::*;

use crate::Args;
use crate::scores::{
    closed_form_map, data_entropy, interventional_table, observational_table, transition_kl,
};
use crate::seeing_doing::print_tables;

/// Learns the model from `args.records` records and reports the fit, then again with U
/// hidden; returns the learned parameters (U observed) and the ground truth.
pub(crate) fn run(world: &Grid, args: &Args) -> Result<(Params, Params)> {
    println!(
        "\nLearning from {} records ⟨UC, U, A, ΔS⟩ ({:.0}% taken in the influence cell, the rest \
         uniformly over the other free cells: half the data goes to the 48 confounded \
         probabilities, which are the hard ones to estimate), MAP with uniform Dirichlet priors, \
         Adam lr {}, {} steps:",
        args.records,
        100.0 * args.uc_share,
        args.lr,
        args.steps
    );
    let truth = true_params(world)?;
    let (fit, t_gen, t_fit) = learn(world, args, false)?;
    let p_u = fit.params.get("p_u").unwrap_or(&[]);
    println!(
        "  learned P(U) = [{}] (truth [0.10, 0.80, 0.10]; the paper: [0.1004, 0.7997, 0.0999])",
        p_u.iter()
            .map(|p| format!("{p:.4}"))
            .collect::<Vec<_>>()
            .join(", ")
    );
    let (err, site) = max_error(&fit.params, &truth);
    println!("  largest |learned − true| probability: {err:.4} (at {site})");
    let h = data_entropy(world, args.uc_share)?;
    println!(
        "  final loss per record {:.4} nats; the exact entropy of the data-generating model is \
         {h:.4} ({:+.2}%)",
        fit.final_loss(),
        100.0 * (fit.final_loss() - h) / h
    );
    let (kl_mean, kl_max) = transition_kl(world, &truth, &fit.params);
    println!(
        "  KL(P ‖ P̂) of the full transition P(S′ | S, A, U): mean {kl_mean:.5} over (S, A, U), \
         max {kl_max:.5} (the paper: 0.0021)"
    );
    println!(
        "  the whole experiment: {:.2} s (generation {t_gen:.2} s, grouping and learning {t_fit:.2} s)",
        t_gen + t_fit
    );
    if let Some(path) = &args.save_params {
        fit.params.save(path)?;
        println!("  learned parameters written to {}", path.display());
    }
    println!();
    print_tables(
        "Interventional and observational relative transition probabilities at the influence \
         cell, ground truth and learned (Fig. 3):",
        &[
            ("do(A = a), truth", interventional_table(&truth)),
            ("do(A = a), learned", interventional_table(&fit.params)),
            ("A = a, truth", observational_table(world, &truth)),
            ("A = a, learned", observational_table(world, &fit.params)),
        ],
    );

    println!("\nThe same learning with U hidden (summed out by enumeration in every record):");
    let (hidden, _, _) = learn(world, args, true)?;
    let hp_u = hidden.params.get("p_u").unwrap_or(&[]);
    println!(
        "  learned P(U) = [{}]: P(U = 0°) is identified through P(A | UC) = Σᵤ P(u) P(A | u), but \
         the ±90° rows of the reflex are equal, so only P(−90°) + P(+90°) is, not the split",
        hp_u.iter()
            .map(|p| format!("{p:.4}"))
            .collect::<Vec<_>>()
            .join(", ")
    );
    let obs_err = observational_table(world, &hidden.params)
        .iter()
        .zip(observational_table(world, &truth).iter())
        .flat_map(|(a, b)| a.iter().zip(b.iter()).map(|(x, y)| (x - y).abs()))
        .fold(0.0, f64::max);
    let do_err = interventional_table(&hidden.params)
        .iter()
        .zip(interventional_table(&truth).iter())
        .flat_map(|(a, b)| a.iter().zip(b.iter()).map(|(x, y)| (x - y).abs()))
        .fold(0.0, f64::max);
    let p0_err = (0..4)
        .flat_map(|a| {
            let site = format!("p_0[{a}]");
            let l = hidden.params.get(&site).unwrap_or(&[]).to_vec();
            let t = truth.get(&site).unwrap_or(&[]).to_vec();
            l.into_iter()
                .zip(t)
                .map(|(x, y)| (x - y).abs())
                .collect::<Vec<_>>()
        })
        .fold(0.0, f64::max);
    println!(
        "  identified: P_0(ΔS | A) (largest error {p0_err:.4}) and the observational mixture \
         P(ΔS | A, UC) (largest error {obs_err:.4});\n  not identified: P_UC(ΔS | A, U) per U, so \
         neither is the interventional P(ΔS | do(A), UC) (largest error {do_err:.4})"
    );
    Ok((fit.params, truth))
}

/// The largest difference between a learned and a true probability, and its site.
fn max_error(learned: &Params, truth: &Params) -> (f64, String) {
    let mut worst = (0.0, String::new());
    for p in &truth.params {
        if let Some(l) = learned.get(&p.site) {
            for (a, b) in l.iter().zip(&p.value) {
                if (a - b).abs() > worst.0 {
                    worst = ((a - b).abs(), p.site.clone());
                }
            }
        }
    }
    worst
}

/// Generates the records, fits the MAP and reports the time of each (and, with U observed, the
/// distance to the closed-form MAP).
fn learn(world: &Grid, args: &Args, hide_u: bool) -> Result<(Fit, f64, f64)> {
    let t0 = Instant::now();
    let mut data = generate(world, args.records, args.uc_share, args.seed)?;
    if hide_u {
        data = data.hide("u");
    }
    let t_gen = t0.elapsed().as_secs_f64();
    let t1 = Instant::now();
    let grouped = data.group();
    let cfg = MapConfig::default()
        .adam(AdamConfig::default().lr(args.lr))
        .steps(args.steps)
        .progress(true);
    let fit = fit_map(&grid_learner::<Var>(world, args.uc_share), &grouped, &cfg)?;
    let t_fit = t1.elapsed().as_secs_f64();
    println!(
        "  {} records ({} distinct) generated in {:.3} s; {} learner steps (grouped) in {:.3} s",
        fit.records,
        fit.distinct,
        t_gen,
        fit.losses.len(),
        t_fit
    );
    if !hide_u {
        let cf = closed_form_map(&grouped);
        let (d, site) = max_error(&fit.params, &cf);
        println!(
            "  largest |learned − normalised counts| (the closed-form MAP): {d:.2e} at {site} \
             (zero counts put the MAP on the simplex boundary, which Adam approaches asymptotically)"
        );
    }
    Ok((fit, t_gen, t_fit))
}
