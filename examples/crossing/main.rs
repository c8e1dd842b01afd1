//! The windy crossing: CAR- and OAR-DESPOT on a continuous-state causal POMDP, every step
//! sampled from the SCM, beliefs kept by particle filters.
//!
//! The model (`model.rs`) is written with the public API only: a continuous pose, a persistent
//! hidden gust that confounds the robot's reflex and its motion, and a GPS that reports a cell.
//! The world is the true SCM with the planner's action as `do(A = a)`; each planner sees only
//! the GPS and keeps its own particle belief, weighted by the GPS site's likelihood under its
//! model's semantics. CAR-DESPOT reads the SCM interventionally, OAR-DESPOT observationally (by
//! rejection sampling of the runs in which the reflex chooses the planner's action).
//!
//! Run with `cargo run --release --example crossing` (`-- --help` for the flags); the figure
//! of trajectories goes to `target/crossing/trajectories.png`.

mod model;
mod plot;

use std::time::Instant;

use cardespot::Result;
use cardespot::causal::CausalStep;
use cardespot::planner::{
    Budget, DefaultPolicyLowerBound, Despot, DespotConfig, ModelPolicy, ModelUpperBound,
};
use cardespot::pomdp::{
    EvalConfig, Evaluation, ParticleFilter, Pomdp, SimConfig, Termination, evaluate_in,
};
use clap::Parser;
use model::{Crossing, Place, Robot, crossing_problem};

/// CAR- versus OAR-DESPOT on the windy crossing.
#[derive(Parser, Debug)]
struct Args {
    /// Episodes per planner.
    #[arg(long, default_value_t = 1_000)]
    runs: usize,
    /// Scenarios per search.
    #[arg(long, default_value_t = 200)]
    scenarios: usize,
    /// Trials per search.
    #[arg(long, default_value_t = 100)]
    trials: u64,
    /// Particles of each planner's belief.
    #[arg(long, default_value_t = 1_000)]
    particles: usize,
    /// The seed of the episodes.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// The folder for the figure.
    #[arg(long, default_value = "target/crossing")]
    out: std::path::PathBuf,
}

/// The longest episode.
const STEPS: usize = 20;

/// AR-DESPOT with the model's own rollout action and upper bound.
type Planner<M> = Despot<
    M,
    DefaultPolicyLowerBound<ModelPolicy, <M as Pomdp>::State, <M as Pomdp>::Obs>,
    ModelUpperBound,
>;

fn despot<M: Pomdp<Obs: cardespot::pomdp::DiscreteObs>>(args: &Args) -> Result<Planner<M>> {
    let config = DespotConfig::default()
        .scenarios(args.scenarios)
        .depth(12)
        .lambda(0.01)
        .budget(Budget::Trials(args.trials));
    Ok(Despot::new(
        config,
        DefaultPolicyLowerBound::new(ModelPolicy),
        ModelUpperBound,
    )?)
}

/// How an episode went: over the bridge or round the river's head, and how it ended.
#[derive(Default, Debug)]
struct Tally {
    goal: usize,
    river: usize,
    away: usize,
    out_of_steps: usize,
    bridge: usize,
    round: usize,
}

fn tally(e: &Evaluation<Robot>) -> Tally {
    let mut t = Tally::default();
    for ep in &e.episodes {
        let last = ep.states.last().copied().unwrap_or(Robot {
            x: 0.0,
            y: 0.0,
            gust: false,
        });
        match Crossing::place(last.x, last.y) {
            Place::Goal => t.goal += 1,
            Place::River => t.river += 1,
            Place::Away => t.away += 1,
            Place::Land if ep.termination == Termination::MaxSteps => t.out_of_steps += 1,
            Place::Land => {} // a depleted belief: counted apart
        }
        if ep
            .states
            .iter()
            .any(|s| (1.5..=3.0).contains(&s.x) && s.y.abs() <= 0.5)
        {
            t.bridge += 1;
        } else if ep
            .states
            .iter()
            .any(|s| (1.5..=3.0).contains(&s.x) && s.y >= 3.0)
        {
            t.round += 1;
        }
    }
    t
}

fn main() -> Result<()> {
    let args = Args::parse();
    let c = Crossing::new()?;
    let problem = crossing_problem(&c, args.particles);
    let world = problem.interventional().sampled()?;
    let car = problem.interventional().sampled()?;
    let oar = problem.observational().sampled()?;
    println!(
        "The windy crossing: a continuous pose, a hidden lasting gust, a GPS of {} m cells; \
         confounders of the step: {:?}. Both planners: AR-DESPOT, K = {}, depth 12, λ = 0.01, \
         {} trials per step, rollouts of the safe way round and the optimistic distance bound; \
         {}-particle filters; {} episodes of at most {STEPS} steps each in the true SCM.",
        model::CELL,
        car.confounders(),
        args.scenarios,
        args.trials,
        args.particles,
        args.runs
    );
    let cfg = EvalConfig::default()
        .episodes(args.runs)
        .seed(args.seed)
        .sim(SimConfig::default().max_steps(STEPS).record_states(true))
        .progress(true)
        .histogram_bins(10);
    let t0 = Instant::now();
    // Each planner built once (its errors returned here), copied into the episodes.
    let despot_car = despot(&args)?;
    let e_car = evaluate_in(
        &world,
        &car,
        || despot_car.clone(),
        || ParticleFilter::new(args.particles),
        &cfg,
    )?;
    let t_car = t0.elapsed();
    let t1 = Instant::now();
    let despot_oar = despot(&args)?;
    let e_oar = evaluate_in(
        &world,
        &oar,
        || despot_oar.clone(),
        || ParticleFilter::new(args.particles),
        &cfg,
    )?;
    let t_oar = t1.elapsed();
    println!(
        "\n  {:<12} {:>16} {:>18} {:>6} {:>6} {:>5} {:>6} {:>9} {:>7} {:>6} {:>9} {:>8}",
        "planner",
        "mean ± SE",
        "95% CI",
        "goal",
        "river",
        "away",
        "steps",
        "depleted",
        "bridge",
        "round",
        "ms/step",
        "wall s"
    );
    for (name, e, t) in [("CAR-DESPOT", &e_car, t_car), ("OAR-DESPOT", &e_oar, t_oar)] {
        let (lo, hi) = e.ci95();
        let k = tally(e);
        println!(
            "  {:<12} {:>7.2} ± {:<6.2} [{:>7.2}, {:>7.2}] {:>6} {:>6} {:>5} {:>6} {:>9} {:>7} {:>6} {:>9.2} {:>8.1}",
            name,
            e.mean,
            e.std_error,
            lo,
            hi,
            k.goal,
            k.river,
            k.away,
            k.out_of_steps,
            e.depleted,
            k.bridge,
            k.round,
            e.time_per_step.as_secs_f64() * 1e3,
            t.as_secs_f64()
        );
    }
    let d = e_car.paired_difference(&e_oar)?;
    let (lo, hi) = d.ci95();
    println!(
        "  CAR − OAR, paired over the {} episodes (the same world randomness): {:+.2} ± {:.2} \
         (95% CI [{lo:.2}, {hi:.2}])",
        d.pairs, d.mean, d.std_error
    );
    println!(
        "  OAR's model met {} steps whose action the reflex never took in {} tries (ended at the \
         worst reward); CAR's {}.",
        oar.never_taken(),
        cardespot::causal::DEFAULT_MAX_TRIES,
        car.never_taken()
    );
    std::fs::create_dir_all(&args.out).map_err(|e| {
        cardespot::Error::InvalidQuery(format!("cannot create {}: {e}", args.out.display()))
    })?;
    let path = args.out.join("trajectories.png");
    plot::trajectories(&path, &[("CAR-DESPOT", &e_car), ("OAR-DESPOT", &e_oar)], 40)?;
    println!("\nFigure written to {}", path.display());
    Ok(())
}
