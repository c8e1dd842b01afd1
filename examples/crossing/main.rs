//! The windy crossing: CAR and OAR planners on a continuous-state causal POMDP, every step
//! sampled from the SCM, beliefs kept by particle filters.
//!
//! The model (`model.rs`) is written with the public API only: a continuous pose, a persistent
//! hidden gust that confounds the robot's reflex and its motion, and a GPS. The world is the
//! true SCM with the planner's action as `do(A = a)`; each planner sees only the GPS and keeps
//! its own particle belief, weighted by the GPS site's likelihood under its model's semantics.
//! The CAR planner reads the SCM interventionally, the OAR planner observationally (by
//! rejection sampling of the runs in which the reflex chooses the planner's action).
//!
//! Two sensors: `--sensor cells` (default), a GPS of 0.5 m cells planned on by AR-DESPOT;
//! `--sensor raw`, the pose plus N(0, 0.2²) noise per axis, a real-valued reading planned on by
//! POMCPOW with the reading's density weighing every belief.
//!
//! Run with `cargo run --release --example crossing` (`-- --help` for the flags); the figure
//! of trajectories goes to `target/crossing/trajectories.png` (`trajectories_raw.png`).

mod model;
mod plot;

use std::time::Instant;

use cardespot::Result;
use cardespot::causal::{CausalStep, Interventional, Observational, SampledPomdp};
use cardespot::planner::{
    Budget, DefaultPolicyLowerBound, Despot, DespotConfig, Exploration, ModelPolicy,
    ModelUpperBound, Pomcpow, PomcpowConfig, Widening,
};
use cardespot::pomdp::{
    EvalConfig, Evaluation, ParticleFilter, Pomdp, SimConfig, Termination, evaluate_in,
};
use clap::{Parser, ValueEnum};
use model::{Crossing, Move, Place, Robot, crossing_problem, crossing_problem_raw};

/// What the robot's GPS reports.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
enum Sensor {
    /// Its 0.5 m cell, often one off: AR-DESPOT plans.
    Cells,
    /// The pose plus N(0, 0.2²) per axis, a real-valued reading: POMCPOW plans.
    Raw,
}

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
    /// The GPS.
    #[arg(long, value_enum, default_value_t = Sensor::Cells)]
    sensor: Sensor,
    /// POMCPOW simulations per step (with `--sensor raw`).
    #[arg(long, default_value_t = 5_000)]
    simulations: u64,
    /// POMCPOW's exploration constant c (with `--sensor raw`).
    #[arg(long, default_value_t = 60.0)]
    exploration: f64,
    /// POMCPOW's observation widening k (with `--sensor raw`).
    #[arg(long, default_value_t = 2.0)]
    widening_k: f64,
    /// POMCPOW's observation widening α (with `--sensor raw`).
    #[arg(long, default_value_t = 0.05)]
    widening_alpha: f64,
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

/// POMCPOW for the raw GPS: the model's rollout (the safe way round), depth 12, c and the
/// observation widening k·N^α from the flags (default c = 60, k = 2, α = 0.05: a few branches
/// per move, each a belief of many weighted particles).
fn pomcpow<M: Pomdp>(args: &Args) -> Result<Pomcpow<M>> {
    let config = PomcpowConfig::default()
        .depth(12)
        .budget(Budget::Trials(args.simulations))
        .exploration(Exploration::Fixed(args.exploration))
        .observation_widening(Widening::new(args.widening_k, args.widening_alpha));
    Ok(Pomcpow::new(config)?)
}

/// The two evaluations, their wall times, and how often each model met an action its reflex
/// never took.
struct Runs {
    car: Evaluation<Robot>,
    oar: Evaluation<Robot>,
    wall: [f64; 2],
    never_taken: [u64; 2],
}

/// CAR and OAR on `problem` in its true world, planners from `car_planner` and `oar_planner`.
fn run<Pb, Pc, Po>(
    problem: &Pb,
    args: &Args,
    cfg: &EvalConfig,
    car_planner: Pc,
    oar_planner: Po,
) -> Result<Runs>
where
    Pb: CausalStep<State = Robot, Action = Move>,
    SampledPomdp<Pb, Interventional>: Pomdp<State = Robot>,
    SampledPomdp<Pb, Observational>:
        Pomdp<State = Robot, Obs = <SampledPomdp<Pb, Interventional> as Pomdp>::Obs>,
    Pc: cardespot::pomdp::Planner<SampledPomdp<Pb, Interventional>> + Clone + Send + Sync,
    Po: cardespot::pomdp::Planner<SampledPomdp<Pb, Observational>> + Clone + Send + Sync,
{
    let world = problem.interventional().sampled()?;
    let car = problem.interventional().sampled()?;
    let oar = problem.observational().sampled()?;
    println!("Confounders of the step: {:?}.", car.confounders());
    let t0 = Instant::now();
    let e_car = evaluate_in(
        &world,
        &car,
        || car_planner.clone(),
        || ParticleFilter::new(args.particles),
        cfg,
    )?;
    let t_car = t0.elapsed().as_secs_f64();
    let t1 = Instant::now();
    let e_oar = evaluate_in(
        &world,
        &oar,
        || oar_planner.clone(),
        || ParticleFilter::new(args.particles),
        cfg,
    )?;
    Ok(Runs {
        car: e_car,
        oar: e_oar,
        wall: [t_car, t1.elapsed().as_secs_f64()],
        never_taken: [car.never_taken(), oar.never_taken()],
    })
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
    let cfg = EvalConfig::default()
        .episodes(args.runs)
        .seed(args.seed)
        .sim(SimConfig::default().max_steps(STEPS).record_states(true))
        .progress(true)
        .histogram_bins(10);
    // Each planner built once (its errors returned here), copied into the episodes.
    let (names, runs, figure) = match args.sensor {
        Sensor::Cells => {
            println!(
                "The windy crossing: a continuous pose, a hidden lasting gust, a GPS of {} m \
                 cells. Both planners: AR-DESPOT, K = {}, depth 12, λ = 0.01, {} trials per \
                 step, rollouts of the safe way round and the optimistic distance bound; \
                 {}-particle filters; {} episodes of at most {STEPS} steps each in the true SCM.",
                model::CELL,
                args.scenarios,
                args.trials,
                args.particles,
                args.runs
            );
            let problem = crossing_problem(&c, args.particles);
            let runs = run(&problem, &args, &cfg, despot(&args)?, despot(&args)?)?;
            (["CAR-DESPOT", "OAR-DESPOT"], runs, "trajectories.png")
        }
        Sensor::Raw => {
            println!(
                "The windy crossing: a continuous pose, a hidden lasting gust, a raw GPS (the \
                 pose plus N(0, {}²) per axis, a real-valued 2-D reading). Both planners: \
                 POMCPOW, {} simulations per step, depth 12, c = {}, observation widening \
                 k = {}, α = {}, rollouts of the safe way round; {}-particle filters weighing by \
                 the reading's density; {} episodes of at most {STEPS} steps each in the true \
                 SCM.",
                model::GPS_SD,
                args.simulations,
                args.exploration,
                args.widening_k,
                args.widening_alpha,
                args.particles,
                args.runs
            );
            let problem = crossing_problem_raw(&c, args.particles);
            let runs = run(&problem, &args, &cfg, pomcpow(&args)?, pomcpow(&args)?)?;
            (["CAR-POMCPOW", "OAR-POMCPOW"], runs, "trajectories_raw.png")
        }
    };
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
    for (name, e, t) in [
        (names[0], &runs.car, runs.wall[0]),
        (names[1], &runs.oar, runs.wall[1]),
    ] {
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
            t
        );
    }
    let d = runs.car.paired_difference(&runs.oar)?;
    let (lo, hi) = d.ci95();
    println!(
        "  CAR − OAR, paired over the {} episodes (the same world randomness): {:+.2} ± {:.2} \
         (95% CI [{lo:.2}, {hi:.2}])",
        d.pairs, d.mean, d.std_error
    );
    println!(
        "  OAR's model met {} steps whose action the reflex never took in {} tries (ended at the \
         worst reward); CAR's {}.",
        runs.never_taken[1],
        cardespot::causal::DEFAULT_MAX_TRIES,
        runs.never_taken[0]
    );
    std::fs::create_dir_all(&args.out).map_err(|e| {
        cardespot::Error::InvalidQuery(format!("cannot create {}: {e}", args.out.display()))
    })?;
    let path = args.out.join(figure);
    plot::trajectories(&path, &[(names[0], &runs.car), (names[1], &runs.oar)], 40)?;
    println!("\nFigure written to {}", path.display());
    Ok(())
}
