//! The ward: CAR-, OAR- and counterfactual AR-DESPOT on a partially observable causal POMDP
//! with a noisy sensor and a persistent hidden confounder, judged against exact oracles.
//!
//! The model (`model.rs`) is written with the public API only. Every planner sees only the
//! monitor (and, for the counterfactual planner, its own reflex) and keeps its own belief by
//! exact Bayes updates with its own model; the world is the true SCM with the planner's action
//! as `do(A = a)`. Each planner is seeded by its action–observation history and given a fixed
//! number of trials, so it is one deterministic policy whose exact value can be computed by
//! recursion over histories: the Monte Carlo mean of 1,000 episodes is compared with it.
//!
//! Run with `cargo run --release --example ward` (`-- --help` for the flags).

mod model;

use std::time::Instant;

use cardespot::Result;
use cardespot::causal::{
    CausalStep, Counterfactual, Interventional, Observational, TabulatedPomdp,
};
use cardespot::planner::{
    Budget, DefaultBoundsDespot, DefaultPolicyLowerBound, Despot, DespotConfig, RandomPolicy,
    TrivialUpperBound,
};
use cardespot::pomdp::exact::{self, BeliefSolver};
use cardespot::pomdp::{
    EvalConfig, Evaluation, ExactUpdater, FinitePomdp, ParticleBelief, ParticleFilter,
    PlannerSeeds, Pomdp, SimConfig, evaluate_in,
};
use clap::Parser;
use model::{Care, Condition, Patient, Reading, Ward, p_flare, ward_problem};

/// CAR, OAR and counterfactual planning on the ward, with exact oracles.
#[derive(Parser, Debug)]
struct Args {
    /// Episodes per planner.
    #[arg(long, default_value_t = 1_000)]
    runs: usize,
    /// Search trials per step (a fixed budget makes each planner one deterministic policy).
    #[arg(long, default_value_t = 300)]
    trials: u64,
    /// The seed of the episodes.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// The seed of the planners' policies (mixed with each history).
    #[arg(long, default_value_t = 7)]
    policy_seed: u64,
}

/// The longest episode: the watch (a search of this depth sees the handover).
const HORIZON: usize = model::WATCH as usize;

/// K = 500, a depth past the handover, λ = 0.01, a fixed number of trials.
fn config(trials: u64) -> DespotConfig {
    DespotConfig::default()
        .scenarios(500)
        .depth(HORIZON + 1)
        .lambda(0.01)
        .budget(Budget::Trials(trials))
}

/// AR-DESPOT for a tabulated model: random rollouts, the MDP's values above.
fn planner<M: FinitePomdp>(m: &M, trials: u64) -> Result<DefaultBoundsDespot<M>> {
    Despot::with_default_bounds(m, config(trials))
}

/// One row of the table.
struct Row {
    label: &'static str,
    eval: Evaluation<()>,
    exact: f64,
    optimum: f64,
}

/// Runs a planner of `model` in `world` for the episodes of `cfg`, and computes the exact value
/// of the same (history-seeded) planner.
fn row<W, M>(
    label: &'static str,
    world: &W,
    model: &M,
    optimum: f64,
    args: &Args,
    cfg: &EvalConfig,
) -> Result<Row>
where
    W: cardespot::pomdp::ExplicitPomdp,
    M: FinitePomdp<Obs = W::Obs>,
{
    let t0 = Instant::now();
    // Built once (its errors returned here), copied into each episode.
    let despot = planner(model, args.trials)?;
    let eval =
        evaluate_in(world, model, || despot.clone(), ExactUpdater::new, cfg)?.without_states();
    let t_mc = t0.elapsed();
    let t1 = Instant::now();
    let exact = exact::planner_value(
        world,
        model,
        &mut planner(model, args.trials)?,
        HORIZON,
        args.policy_seed,
        1_000_000,
    )?;
    eprintln!(
        "  {label}: {} episodes in {:.1} s, exact value over every history in {:.1} s",
        cfg.episodes,
        t_mc.as_secs_f64(),
        t1.elapsed().as_secs_f64()
    );
    Ok(Row {
        label,
        eval,
        exact,
        optimum,
    })
}

fn main() -> Result<()> {
    let args = Args::parse();
    let w = Ward::new()?;
    let problem = ward_problem(&w);
    let t0 = Instant::now();
    let car: TabulatedPomdp<_, Interventional> =
        problem.interventional().tabulate(Ward::states())?;
    let oar: TabulatedPomdp<_, Observational> = problem.observational().tabulate(Ward::states())?;
    let cf: TabulatedPomdp<_, Counterfactual> = problem.counterfactual().tabulate(Ward::states())?;
    println!(
        "The ward: a hidden condition (stable or unstable) and flare, a noisy monitor, wait or \
         treat, a {HORIZON}-hour watch, γ = {}.\nThe step's confounders (back-door paths from \
         the action to the successor): {:?}. Tables built in {:.1} ms ({} + {} + {} queries).",
        car.discount(),
        car.confounders(),
        t0.elapsed().as_secs_f64() * 1e3,
        car.build_stats().0,
        oar.build_stats().0,
        cf.build_stats().0,
    );

    // What each planner believes: treat, then the monitor stays calm.
    let admitted = ParticleBelief::from_weighted(car.initial_belief())?;
    let b_car = car.posterior(&admitted, Care::Treat, Reading::Calm)?;
    let b_oar = oar.posterior(&admitted, Care::Treat, Reading::Calm)?;
    println!(
        "\nAdmitted stable, P(flare) = 1/3. After treating and a calm reading, CAR believes \
         P(flare) = {:.3}; OAR believes {:.3}: it reads its own choice to treat as the reflex's, \
         which treats mostly in a flare.",
        p_flare(&b_car),
        p_flare(&b_oar)
    );
    let treat_do = car.transition(
        &Patient {
            hour: 0,
            condition: Condition::Stable,
            flare: false,
        },
        Care::Treat,
    )?;
    let treat_see = oar.transition(
        &Patient {
            hour: 0,
            condition: Condition::Stable,
            flare: false,
        },
        Care::Treat,
    )?;
    let recovered = |t: &[cardespot::pomdp::JointOutcome<Patient, Reading>]| -> f64 {
        t.iter()
            .filter(|e| e.next.condition == Condition::Recovered)
            .map(|e| e.prob)
            .sum()
    };
    println!(
        "From a stable patient whose last hour had no flare: P(recovered | do(treat)) = {:.3}, \
         P(recovered | treat observed) = {:.3}.",
        recovered(&treat_do),
        recovered(&treat_see)
    );

    // Exact oracles.
    let t1 = Instant::now();
    let v_car = exact::solve_pomdp(&car, HORIZON, 10_000_000)?;
    let mut oar_opt = BeliefSolver::new(&oar, HORIZON, 10_000_000);
    let v_oar_opt = exact::policy_value(&car, &oar, HORIZON, 0, 1_000_000, |b, t, _| {
        oar_opt.optimal_action(b, t)
    })?;
    let v_cf = exact::solve_pomdp(&cf, HORIZON, 10_000_000)?;
    println!(
        "\nExact (value iteration over beliefs, {:.2} s): the best deliberate policy V* = {:.3} \
         ({} beliefs); OAR's own optimal policy, executed in the true ward, is worth {:.3}; the \
         best policy that feels its reflex first is worth {:.3} ({} beliefs).",
        t1.elapsed().as_secs_f64(),
        v_car.value,
        v_car.beliefs,
        v_oar_opt,
        v_cf.value,
        v_cf.beliefs
    );

    // Planners.
    let cfg = EvalConfig::default()
        .episodes(args.runs)
        .seed(args.seed)
        .sim(
            SimConfig::default()
                .max_steps(HORIZON)
                .planner_seeds(PlannerSeeds::PerHistory {
                    seed: args.policy_seed,
                }),
        )
        .progress(true)
        .histogram_bins(10);
    println!(
        "\nAR-DESPOT, K = 500, depth {} (the watch and its handover), λ = 0.01, {} trials per step, seeded by the \
         history; {} episodes each in the true ward (the same world randomness for every \
         planner):",
        HORIZON + 1,
        args.trials,
        args.runs
    );
    let rows = [
        row("CAR-DESPOT", &car, &car, v_car.value, &args, &cfg)?,
        row("OAR-DESPOT", &car, &oar, v_car.value, &args, &cfg)?,
        row("counterfactual DESPOT", &cf, &cf, v_cf.value, &args, &cfg)?,
    ];
    // The same CAR planner on a sampled model (no table: every step runs the SCM) with a
    // particle filter (weighted by the monitor site's likelihood).
    let car_sampled = problem.interventional().sampled()?;
    let t2 = Instant::now();
    let despot = planner_sampled(&car_sampled, args.trials)?;
    let pf = evaluate_in(
        &car,
        &car_sampled,
        || despot.clone(),
        || ParticleFilter::new(2_000),
        &cfg,
    )?
    .without_states();
    eprintln!(
        "  CAR-DESPOT (sampled, particle filter): {} episodes in {:.1} s",
        cfg.episodes,
        t2.elapsed().as_secs_f64()
    );
    println!(
        "\n  {:<24} {:>16} {:>18} {:>12} {:>10} {:>12} {:>9} {:>9}",
        "planner",
        "mean ± SE",
        "95% CI",
        "exact value",
        "mean − exact",
        "optimum",
        "trials",
        "depleted"
    );
    for r in &rows {
        let (lo, hi) = r.eval.ci95();
        println!(
            "  {:<24} {:>8.3} ± {:<5.3} [{:>7.3}, {:>7.3}] {:>12.3} {:>+7.2} SE {:>12.3} {:>9.0} {:>9}",
            r.label,
            r.eval.mean,
            r.eval.std_error,
            lo,
            hi,
            r.exact,
            (r.eval.mean - r.exact) / r.eval.std_error,
            r.optimum,
            r.eval.trials_per_step,
            r.eval.depleted
        );
    }
    let d = rows[0].eval.paired_difference(&rows[1].eval)?;
    let (lo, hi) = d.ci95();
    println!(
        "  CAR − OAR, paired over the {} episodes: {:+.3} ± {:.3} (95% CI [{lo:.3}, {hi:.3}]); \
         exactly {:+.3}",
        d.pairs,
        d.mean,
        d.std_error,
        rows[0].exact - rows[1].exact
    );
    let d = rows[2].eval.paired_difference(&rows[0].eval)?;
    let (lo, hi) = d.ci95();
    println!(
        "  counterfactual − CAR, paired: {:+.3} ± {:.3} (95% CI [{lo:.3}, {hi:.3}]); exactly {:+.3}",
        d.mean,
        d.std_error,
        rows[2].exact - rows[0].exact
    );
    let (lo, hi) = pf.ci95();
    println!(
        "  CAR-DESPOT on a sampled model with a 2,000-particle filter: {:.3} ± {:.3} [{lo:.3}, \
         {hi:.3}], {:+.2} SE from the tabulated CAR planner's exact value ({:.0} trials per step, \
         {} depleted beliefs)",
        pf.mean,
        pf.std_error,
        (pf.mean - rows[0].exact) / pf.std_error,
        pf.trials_per_step,
        pf.depleted
    );
    Ok(())
}

/// AR-DESPOT for a model without tables: random rollouts, the trivial upper bound.
type SampledPlanner<M> = Despot<
    M,
    DefaultPolicyLowerBound<RandomPolicy, <M as Pomdp>::State, <M as Pomdp>::Obs>,
    TrivialUpperBound,
>;

/// A planner for a sampled model: no MDP table, so the trivial upper bound.
fn planner_sampled<M: Pomdp<Obs: cardespot::pomdp::DiscreteObs>>(
    m: &M,
    trials: u64,
) -> Result<SampledPlanner<M>> {
    Despot::for_model(
        m,
        config(trials),
        DefaultPolicyLowerBound::new(RandomPolicy),
        TrivialUpperBound,
    )
}
