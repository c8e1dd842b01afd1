//! GridWorldConfounded (Cannizzaro & Kunze): seeing versus doing at the magnet's influence cell,
//! and learning the model from logged records.
//!
//! 1. The relative transition probabilities at (0,2), observational P(ΔS | S, A = a) (the
//!    reactive action is conditioned on, so the confounder's back-door path stays open) and
//!    interventional P(ΔS | S, do(A = a)), exactly by enumeration and by importance sampling.
//! 2. The paper's learning experiment: N records ⟨UC, U, A, ΔS⟩ from the ground truth, MAP
//!    learning of P(U), P_UC(ΔS | A, U), P_0(ΔS | A) under uniform Dirichlet priors with Adam
//!    (lr 0.01, 5,001 steps), the learned tables (the content of the paper's Fig. 3) and their
//!    errors; then the same with U hidden, to show what is identifiable without it.
//! 3. Planning (the paper's Table I and Fig. 4): AR-DESPOT with interventional transitions
//!    (CAR-DESPOT), observational ones (OAR-DESPOT) and, beyond the paper, counterfactual ones
//!    (the agent sees its own reflex first), each with the learned and the ground-truth model,
//!    always executing in the ground-truth world; scored against the exact optimum V* and the
//!    exact value of each planner's policy.
//! 4. The model's causal graph.
//!
//! Run with `cargo run --release --example gridworld_confounded` (`-- --help` for the flags).

mod learning;
mod planning;
mod plots;
mod report;
mod scores;
mod seeing_doing;

use clap::Parser;

use cardespot::models::gridworld::{Grid, Pos, grid_step};
use cardespot::prelude::*;

/// Seeing versus doing in GridWorldConfounded, and learning it from data.
#[derive(Parser, Debug)]
struct Args {
    /// Records to generate for learning.
    #[arg(long, default_value_t = 800_000)]
    records: usize,
    /// The share of records taken in the influence cell.
    #[arg(long, default_value_t = 0.5)]
    uc_share: f64,
    /// Learner steps.
    #[arg(long, default_value_t = 5_001)]
    steps: usize,
    /// Adam's learning rate.
    #[arg(long, default_value_t = 0.01)]
    lr: f64,
    /// The seed of every random draw.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Particles for the importance-sampling tables.
    #[arg(long, default_value_t = 5_000)]
    particles: usize,
    /// Write the learned parameters to this JSON file.
    #[arg(long)]
    save_params: Option<std::path::PathBuf>,
    /// Episodes per planner.
    #[arg(long, default_value_t = 100)]
    runs: usize,
    /// Planning time per step, in milliseconds (ignored with --trials).
    #[arg(long, default_value_t = 50)]
    time_ms: u64,
    /// A fixed number of trials per step instead of a time budget (deterministic).
    #[arg(long)]
    trials: Option<u64>,
    /// Which planners to run.
    #[arg(long, value_enum, default_value_t = Which::All)]
    semantics: Which,
    /// How the planners' transition tables are computed.
    #[arg(long, value_enum, default_value_t = Tabulation::Exact)]
    inference: Tabulation,
    /// The folder for the figures.
    #[arg(long, default_value = "target/gridworld_confounded")]
    out: std::path::PathBuf,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
enum Which {
    All,
    Interventional,
    Observational,
    Counterfactual,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
enum Tabulation {
    /// Exact enumeration.
    Exact,
    /// Importance sampling with 5,000 particles per query, as in the paper.
    Importance,
}

fn main() -> Result<()> {
    let args = Args::parse();
    let world = Grid::paper();
    let s = Pos::new(0, 2);
    println!("GridWorldConfounded: the robot at {s}, under the magnet's influence.\n");
    // 1. Seeing versus doing, exactly and by importance sampling.
    seeing_doing::run(&world, s, &args)?;
    // 2. Learning.
    let (learned, truth) = learning::run(&world, &args)?;
    // 3. Planning.
    planning::plan(&world, &args, &learned, &truth)?;
    // 4. The graph.
    println!("\nThe model's causal graph (Graphviz DOT):");
    print!("{}", grid_step(&world, s).graph().to_dot());
    Ok(())
}
