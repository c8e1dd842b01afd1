//! POMCPOW on Sub Hunt at the settings of its paper (Sunberg & Kochenderfer, ICAPS 2018,
//! Table 1, "Sub Hunt": POMCPOW 69.2 ± 1.3 over 1,000 episodes): MaxUCB c = 17, observation
//! widening k = 6, α = 1/100, no action widening, leaves valued by the fully observed value
//! (exact value iteration), the most tried root action, search depth 20, a 100,000-particle
//! filter, episodes of at most 100 steps, γ = 0.99. The paper gave each step 1 s of planning in
//! Julia; here each step gets a fixed number of simulations (`--simulations`).
//!
//! Run with `cargo run --release --example sub_hunt` (`-- --help` for the flags).

use std::time::Instant;

use cardespot::models::sub_hunt::SubHunt;
use cardespot::planner::{
    Budget, Exploration, LeafValue, Pomcpow, PomcpowConfig, RootAction, Widening,
};
use cardespot::pomdp::{EvalConfig, ParticleFilter, SimConfig, evaluate};
use clap::Parser;

/// POMCPOW on Sub Hunt.
#[derive(Parser, Debug)]
struct Args {
    /// Episodes (the paper ran 1,000: about 20 minutes on two cores).
    #[arg(long, default_value_t = 300)]
    runs: usize,
    /// Simulations per step.
    #[arg(long, default_value_t = 60_000)]
    simulations: u64,
    /// Particles of the belief filter.
    #[arg(long, default_value_t = 100_000)]
    particles: usize,
    /// The seed of the episodes.
    #[arg(long, default_value_t = 1)]
    seed: u64,
}

fn main() -> cardespot::Result<()> {
    let args = Args::parse();
    let t0 = Instant::now();
    let model = SubHunt::new();
    println!(
        "Sub Hunt (POMCPOW's experiments): fully observed values by value iteration in {:.1} s. \
         POMCPOW with c = 17, k = 6, α = 1/100, fully observed leaf values, the most tried root \
         action, depth 20, {} simulations per step; {}-particle filter; {} episodes of at most \
         100 steps.",
        t0.elapsed().as_secs_f64(),
        args.simulations,
        args.particles,
        args.runs
    );
    let config = PomcpowConfig::default()
        .budget(Budget::Trials(args.simulations))
        .depth(20)
        .exploration(Exploration::Fixed(17.0))
        .observation_widening(Widening::new(6.0, 1.0 / 100.0))
        .merge_equal_observations(false)
        .leaf_value(LeafValue::FullyObserved)
        .root_action(RootAction::MostVisited);
    let planner = Pomcpow::for_model(&model, config)?;
    let t1 = Instant::now();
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
    let kills = eval
        .episodes
        .iter()
        .filter(|e| e.total_reward > 0.0)
        .count();
    let steps = eval.episodes.iter().map(|e| e.steps).sum::<usize>() as f64 / args.runs as f64;
    let per_episode = |a: usize| {
        eval.episodes
            .iter()
            .map(|e| e.actions.iter().filter(|&&x| x == a).count())
            .sum::<usize>() as f64
            / args.runs as f64
    };
    let ping_first = eval
        .episodes
        .iter()
        .filter(|e| e.actions.first() == Some(&SubHunt::PING))
        .count();
    println!(
        "\n  POMCPOW  {:.2} ± {:.2}  (95% CI [{lo:.2}, {hi:.2}]); {kills} kills in {} episodes; \
         {steps:.1} steps, {:.2} pings and {:.2} engagements per episode, {ping_first} \
         pinging first; {} depleted beliefs; {:.1} ms per step; {:.1} s",
        eval.mean,
        eval.std_error,
        eval.episodes.len(),
        per_episode(SubHunt::PING),
        per_episode(SubHunt::ENGAGE),
        eval.depleted,
        eval.time_per_step.as_secs_f64() * 1e3,
        t1.elapsed().as_secs_f64()
    );
    println!(
        "  published (Sunberg & Kochenderfer 2018, Table 1, 1 s per step in Julia): POMCPOW \
         69.2 ± 1.3; PFT-DPW 77.4 ± 1.1; POMCP-DPW 28.3 ± 1.3; DESPOT 26.8 ± 1.3."
    );
    Ok(())
}
