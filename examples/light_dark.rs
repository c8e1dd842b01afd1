//! POMCPOW on Light Dark at the settings of its paper (Sunberg & Kochenderfer, ICAPS 2018,
//! Table 1, "Light Dark": POMCPOW 56.1 ± 0.6 over 1,000 episodes): MaxUCB c = 90, observation
//! widening k = 5, α = 1/15, no action widening, leaves valued by the fully observed value,
//! search depth 20, a 10,000-particle filter, episodes of at most 100 steps, γ = 0.95. The
//! paper gave each step 1 s of planning in Julia; here each step gets a fixed number of
//! simulations (`--simulations`), so the result is a function of the seed.
//!
//! Run with `cargo run --release --example light_dark` (`-- --help` for the flags).

use std::time::Instant;

use cardespot::models::light_dark::LightDark;
use cardespot::planner::{Budget, Exploration, LeafValue, Pomcpow, PomcpowConfig, Widening};
use cardespot::pomdp::{EvalConfig, ParticleFilter, SimConfig, evaluate};
use clap::Parser;

/// POMCPOW on Light Dark.
#[derive(Parser, Debug)]
struct Args {
    /// Episodes.
    #[arg(long, default_value_t = 1_000)]
    runs: usize,
    /// Simulations per step.
    #[arg(long, default_value_t = 20_000)]
    simulations: u64,
    /// Particles of the belief filter.
    #[arg(long, default_value_t = 10_000)]
    particles: usize,
    /// The seed of the episodes.
    #[arg(long, default_value_t = 1)]
    seed: u64,
}

fn main() -> cardespot::Result<()> {
    let args = Args::parse();
    let model = LightDark::default();
    let config = PomcpowConfig::default()
        .budget(Budget::Trials(args.simulations))
        .depth(20)
        .exploration(Exploration::Fixed(90.0))
        .observation_widening(Widening::new(5.0, 1.0 / 15.0))
        .merge_equal_observations(false)
        .leaf_value(LeafValue::FullyObserved);
    let planner = Pomcpow::for_model(&model, config)?;
    println!(
        "Light Dark (POMCPOW's experiments): POMCPOW with c = 90, k = 5, α = 1/15, fully \
         observed leaf values, depth 20, {} simulations per step; {}-particle filter; {} \
         episodes of at most 100 steps.",
        args.simulations, args.particles, args.runs
    );
    let t0 = Instant::now();
    let eval = evaluate(
        &model,
        || planner.clone(),
        || ParticleFilter::new(args.particles),
        &EvalConfig::default()
            .episodes(args.runs)
            .seed(args.seed)
            .sim(SimConfig::default().max_steps(100))
            .progress(true),
    )?;
    let (lo, hi) = eval.ci95();
    let stopped = eval
        .episodes
        .iter()
        .filter(|e| e.termination == cardespot::pomdp::Termination::Terminal)
        .count();
    // A stop at 0 pays +100 after moves of −1 each: the episode's total is then positive.
    let at_origin = eval
        .episodes
        .iter()
        .filter(|e| e.total_reward > 0.0)
        .count();
    let steps = eval.episodes.iter().map(|e| e.steps).sum::<usize>() as f64 / args.runs as f64;
    println!(
        "\n  POMCPOW  {:.2} ± {:.2}  (95% CI [{lo:.2}, {hi:.2}]); {stopped} of {} episodes \
         stopped, {at_origin} at 0; {steps:.1} steps per episode; {} depleted beliefs; {:.1} ms \
         per step; {:.1} s",
        eval.mean,
        eval.std_error,
        eval.episodes.len(),
        eval.depleted,
        eval.time_per_step.as_secs_f64() * 1e3,
        t0.elapsed().as_secs_f64()
    );
    println!(
        "  published (Sunberg & Kochenderfer 2018, Table 1, 1 s per step in Julia): POMCPOW \
         56.1 ± 0.6; PFT-DPW 57.2 ± 0.5; POMCP on the discretised readings 61.1 ± 0.4."
    );
    Ok(())
}
