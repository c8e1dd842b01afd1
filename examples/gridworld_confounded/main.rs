//! GridWorldConfounded (Cannizzaro & Kunze): seeing versus doing at the magnet's influence cell,
//! and learning the model from logged records.
//!
//! 1. The relative transition probabilities at (0,2), observational P(ΔS | S, A = a) (the
//!    reactive action is conditioned on, so the confounder's back-door path stays open) and
//!    interventional P(ΔS | S, do(A = a)), exactly by enumeration and by importance sampling.
//! 2. The paper's learning experiment: N records ⟨UC, U, A, ΔS⟩ from the ground truth, MAP
//!    learning of P(U), `P_UC(ΔS` | A, U), `P_0(ΔS` | A) under uniform Dirichlet priors with Adam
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

mod plots;

use std::time::Instant;

use clap::Parser;

use cardespot::causal::{CausalStep, Counterfactual, Inference, Kind, ReflexState, TabulatedPomdp};
use cardespot::infer::{ImportanceOptions, Record, importance_with};
use cardespot::learn::{AdamConfig, Fit, MapConfig, Params, Var, fit_map};
use cardespot::models::gridworld::experiment::{Ending, Route, ending, greedy_policy, route};
use cardespot::models::gridworld::learning::{
    closed_form_map, data_entropy, generate, grid_learner, interventional_table,
    observational_table, transition_kl, true_params,
};
use cardespot::models::gridworld::{
    Action, Grid, LearnedDynamics, Pos, Shift, grid_problem, grid_step, learned_step,
};
use cardespot::planner::{
    Budget, DefaultPolicyLowerBound, Despot, DespotConfig, MdpUpperBound, RandomPolicy,
};
use cardespot::pomdp::{
    EpisodeResult, Evaluation, ExactUpdater, FinitePomdp, Pomdp, SimConfig, Termination,
    evaluate_seeds, exact,
};
use cardespot::prelude::*;
use cardespot::rng::derive_seed;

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

fn print_tables(title: &str, rows: &[(&str, [[f64; 4]; 4])]) {
    println!("{title}");
    print!("  {:<7}{:<20}", "action", "");
    for d in Shift::ALL {
        print!("{:>9}", d.to_value().to_string());
    }
    println!();
    for a in Action::ALL {
        for (label, t) in rows {
            print!("  {:<7}{:<20}", a.label(), label);
            for p in t[a as usize] {
                print!("{p:>9.4}");
            }
            println!();
        }
    }
}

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

fn learn(world: &Grid, args: &Args, hide_u: bool) -> Result<(Fit, f64, f64)> {
    let t0 = Instant::now();
    let mut data = generate(world, args.records, args.uc_share, args.seed)?;
    if hide_u {
        data = data.hide("u");
    }
    let t_gen = t0.elapsed().as_secs_f64();
    let t1 = Instant::now();
    let grouped = data.group();
    let cfg = MapConfig {
        adam: AdamConfig {
            lr: args.lr,
            ..AdamConfig::default()
        },
        steps: args.steps,
        progress: true,
        ..MapConfig::default()
    };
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

fn main() -> Result<()> {
    let args = Args::parse();
    let world = Grid::paper();
    let s = Pos::new(0, 2);
    println!("GridWorldConfounded: the robot at {s}, under the magnet's influence.\n");

    // 1. Seeing versus doing, exactly.
    let mut doing = [[0.0; 4]; 4];
    let mut seeing = [[0.0; 4]; 4];
    for a in Action::ALL {
        let d = grid_step(&world, s)
            .intervene(values! { a => a })
            .enumerate()?;
        let o = grid_step(&world, s)
            .condition(values! { a => a })
            .enumerate()?;
        for (shift, p) in d.marginal_of::<Shift>("delta")? {
            doing[a as usize][shift as usize] = p;
        }
        for (shift, p) in o.marginal_of::<Shift>("delta")? {
            seeing[a as usize][shift as usize] = p;
        }
    }
    print_tables(
        "Relative transition probabilities at (0,2), exact (enumeration):",
        &[("do(A = a)", doing), ("A = a (observed)", seeing)],
    );
    println!(
        "\nUP at (0,2): P(ΔS = (0,+1) | do(A = UP)) = {:.4}, but P(ΔS = (0,+1) | A = UP) = {:.4}:\n\
         when the robot reflexively chooses UP it is usually because the magnet has turned its \
         heading by ±90°,\nso a planner that learns from observed behaviour undervalues UP here.",
        doing[1][1], seeing[1][1]
    );

    println!(
        "\nThe same two tables for UP by importance sampling ({} particles, seed {}):",
        args.particles, args.seed
    );
    for intervene in [true, false] {
        let opts = ImportanceOptions {
            particles: args.particles,
            seed: args.seed,
            record: Record::Only(vec!["delta".into()]),
            ..ImportanceOptions::default()
        };
        let t0 = Instant::now();
        let step = grid_step(&world, s);
        let p = if intervene {
            importance_with(&step.intervene(values! { a => Action::Up }), opts)?
        } else {
            importance_with(&step.condition(values! { a => Action::Up }), opts)?
        };
        let table = p.marginal("delta")?;
        let dt = t0.elapsed();
        let label = if intervene {
            "P(ΔS | do(A = UP))"
        } else {
            "P(ΔS | A = UP)"
        };
        println!(
            "{label}   (ESS {:.0}, log evidence {:.4} ± {:.4}, {:.2} ms)",
            p.ess(),
            p.log_evidence(),
            p.log_evidence_se(),
            dt.as_secs_f64() * 1e3
        );
        print!("{table:.4}");
    }

    // 2. Learning.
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
    let truth = true_params(&world)?;
    let (fit, t_gen, t_fit) = learn(&world, &args, false)?;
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
    let h = data_entropy(&world, args.uc_share)?;
    println!(
        "  final loss per record {:.4} nats; the exact entropy of the data-generating model is \
         {h:.4} ({:+.2}%)",
        fit.final_loss(),
        100.0 * (fit.final_loss() - h) / h
    );
    let (kl_mean, kl_max) = transition_kl(&world, &truth, &fit.params);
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
            ("A = a, truth", observational_table(&world, &truth)),
            ("A = a, learned", observational_table(&world, &fit.params)),
        ],
    );

    println!("\nThe same learning with U hidden (summed out by enumeration in every record):");
    let (hidden, _, _) = learn(&world, &args, true)?;
    let hp_u = hidden.params.get("p_u").unwrap_or(&[]);
    println!(
        "  learned P(U) = [{}]: P(U = 0°) is identified through P(A | UC) = Σᵤ P(u) P(A | u), but \
         the ±90° rows of the reflex are equal, so only P(−90°) + P(+90°) is, not the split",
        hp_u.iter()
            .map(|p| format!("{p:.4}"))
            .collect::<Vec<_>>()
            .join(", ")
    );
    let obs_err = observational_table(&world, &hidden.params)
        .iter()
        .zip(observational_table(&world, &truth).iter())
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

    // 3. Planning.
    plan(&world, &args, &fit.params, &truth)?;

    // 4. The graph.
    println!("\nThe model's causal graph (Graphviz DOT):");
    print!("{}", grid_step(&world, s).graph().to_dot());
    Ok(())
}

/// The planner every row uses: AR-DESPOT with random rollouts and the MDP upper bound of the
/// planner's own model.
type Planner<M> = Despot<
    M,
    DefaultPolicyLowerBound<RandomPolicy, <M as Pomdp>::State, <M as Pomdp>::Obs>,
    MdpUpperBound,
>;

/// The paper's planner settings: 500 scenarios, search depth 15, ξ = 0.95, λ = 0.01 (γ = 0.95
/// is the model's).
fn despot_config(args: &Args) -> Result<DespotConfig> {
    let budget = match args.trials {
        Some(n) => Budget::Trials(n),
        None => Budget::Time(std::time::Duration::from_millis(args.time_ms)),
    };
    let config = DespotConfig {
        scenarios: 500,
        depth: HORIZON,
        xi: 0.95,
        lambda: 0.01,
        budget,
        ..DespotConfig::default()
    };
    config.validate()?;
    Ok(config)
}

struct Row {
    label: String,
    eval: Evaluation<Pos>,
    endings: [usize; 3],
    routes: [usize; 3],
    first_up: usize,
    policy_value: f64,
}

const HORIZON: usize = 15;

/// The cell of a world state (the counterfactual world's states also carry the reflex).
trait Cell {
    fn cell(&self) -> Pos;
}
impl Cell for Pos {
    fn cell(&self) -> Pos {
        *self
    }
}
impl Cell for ReflexState<Pos, Action> {
    fn cell(&self) -> Pos {
        self.state
    }
}

/// Runs one planner in the ground-truth `world` (interventional or counterfactual) and scores
/// it: the Monte Carlo episodes, their endings and routes, and the exact value in the world of
/// the stationary policy the planner executes.
fn run_planner<W, M>(grid: &Grid, world: &W, model: &M, label: &str, args: &Args) -> Result<Row>
where
    W: FinitePomdp<State = M::State, Obs = M::Obs>,
    W::State: Cell,
    M: FinitePomdp,
{
    let config = despot_config(args)?;
    let upper = MdpUpperBound::new(model)?;
    let build = || -> Result<Planner<M>> {
        Despot::new(
            config,
            DefaultPolicyLowerBound::new(RandomPolicy),
            upper.clone(),
        )
    };
    build()?;
    // The episode seeds of the paper experiment's runs (kept so the table reproduces).
    let seeds: Vec<u64> = (0..args.runs as u64)
        .map(|i| derive_seed(args.seed, 9, i))
        .collect();
    let sim = SimConfig {
        max_steps: HORIZON,
        record_states: true,
        ..SimConfig::default()
    };
    let episodes = evaluate_seeds(
        world,
        model,
        || build().expect("the configuration was validated"),
        ExactUpdater::new,
        &seeds,
        &sim,
        &cardespot::progress::TerminalBar::new(label),
    )?;
    let mut endings = [0; 3];
    let mut routes = [0; 3];
    let mut first_up = 0;
    let episodes: Vec<EpisodeResult<Pos>> = episodes
        .into_iter()
        .map(|e| e.map_states(|s| s.cell()))
        .collect();
    for e in &episodes {
        endings[match ending(grid, &e.states, e.termination == Termination::Terminal) {
            Ending::Goal => 0,
            Ending::Collision => 1,
            Ending::OutOfSteps => 2,
        }] += 1;
        routes[match route(grid, &e.states) {
            Route::LeftColumn => 0,
            Route::RightDetour => 1,
            Route::Undecided => 2,
        }] += 1;
        if e.actions.first() == Some(&(Action::Up as usize)) {
            first_up += 1;
        }
    }
    let eval = Evaluation::from_episodes(episodes, 10)?;
    // The exact value, in the true world, of the stationary policy this planner executes.
    let policy = greedy_policy(&mut build()?, model, args.seed)?;
    let policy_value = exact::evaluate_policy(world, HORIZON, &world.initial_belief(), |s, _| {
        Ok(policy[model.index_of(s)?])
    })?;
    Ok(Row {
        label: label.to_string(),
        eval,
        endings,
        routes,
        first_up,
        policy_value,
    })
}

fn plan(world: &Grid, args: &Args, learned: &Params, truth: &Params) -> Result<()> {
    let inference = match args.inference {
        Tabulation::Exact => Inference::Exact,
        Tabulation::Importance => Inference::Importance {
            particles: 5_000,
            seed: args.seed,
        },
    };
    let gt = grid_problem(world, |s: &Pos| grid_step(world, *s));
    let dynamics = LearnedDynamics::from_params(learned)?;
    let lp = grid_problem(world, |s: &Pos| learned_step(world, &dynamics, *s));
    let t0 = Instant::now();
    let world_do = gt.interventional().tabulate(world.cells())?;
    let v_star = exact::solve(&world_do, HORIZON)?.value(&world_do, &world_do.initial_belief())?;
    let budget = match args.trials {
        Some(n) => format!("{n} trials"),
        None => format!("{} ms", args.time_ms),
    };
    println!(
        "\nPlanning: {} episodes per planner of at most {HORIZON} steps, AR-DESPOT with K = 500, \
         depth {HORIZON}, γ = {}, ξ = 0.95, λ = 0.01, {budget} per step; every episode runs in \
         the ground-truth world, and each planner sees only its observations. The back-door \
         path from A to S′ runs through {:?}.",
        args.runs,
        world_do.discount(),
        world_do.confounders()
    );
    let runs = |k: Kind| match args.semantics {
        Which::All => true,
        Which::Interventional => k == Kind::Interventional,
        Which::Observational => k == Kind::Observational,
        Which::Counterfactual => k == Kind::Counterfactual,
    };
    let mut rows = Vec::new();
    let mut queries = 0;
    if runs(Kind::Observational) {
        let m = lp.observational().tabulate_with(world.cells(), inference)?;
        queries += m.build_stats().0;
        rows.push(run_planner(
            world,
            &world_do,
            &m,
            "OAR-DESPOT, learned",
            args,
        )?);
        let m = gt.observational().tabulate_with(world.cells(), inference)?;
        queries += m.build_stats().0;
        println!(
            "  OAR's model: {} (state, action) pairs the reflex never takes, so OAR cannot \
             predict them and avoids them",
            m.never_taken().len()
        );
        rows.push(run_planner(
            world,
            &world_do,
            &m,
            "OAR-DESPOT, ground truth",
            args,
        )?);
    }
    if runs(Kind::Interventional) {
        let m = lp
            .interventional()
            .tabulate_with(world.cells(), inference)?;
        queries += m.build_stats().0;
        rows.push(run_planner(
            world,
            &world_do,
            &m,
            "CAR-DESPOT, learned",
            args,
        )?);
        let m = gt
            .interventional()
            .tabulate_with(world.cells(), inference)?;
        queries += m.build_stats().0;
        rows.push(run_planner(
            world,
            &world_do,
            &m,
            "CAR-DESPOT, ground truth",
            args,
        )?);
    }
    let mut v_star_cf = None;
    if runs(Kind::Counterfactual) {
        // The counterfactual world: the robot feels its reflex before it acts.
        let world_cf = gt.counterfactual().tabulate(world.cells())?;
        v_star_cf =
            Some(exact::solve(&world_cf, HORIZON)?.value(&world_cf, &world_cf.initial_belief())?);
        let m = lp
            .counterfactual()
            .tabulate_with(world.cells(), inference)?;
        queries += m.build_stats().0;
        rows.push(run_planner(
            world,
            &world_cf,
            &m,
            "counterfactual, learned",
            args,
        )?);
        let m = gt
            .counterfactual()
            .tabulate_with(world.cells(), inference)?;
        queries += m.build_stats().0;
        rows.push(run_planner(
            world,
            &world_cf,
            &m,
            "counterfactual, ground truth",
            args,
        )?);
        explain_counterfactual(world, &m, args)?;
    }
    println!(
        "  ({queries} transition queries memoised before planning; all planning set up and run in {:.1} s)",
        t0.elapsed().as_secs_f64()
    );
    println!(
        "\nTable I: mean total discounted reward ± SE over {} episodes (95% CI), endings, route, \
         and the exact value of each planner's policy:",
        args.runs
    );
    println!(
        "  {:<30} {:>16} {:>17} {:>5} {:>5} {:>5} {:>6} {:>6} {:>5} {:>8} {:>9} {:>8}",
        "planner",
        "return",
        "95% CI",
        "goal",
        "coll",
        "steps",
        "left",
        "right",
        "none",
        "exact V",
        "ms/step",
        "trials"
    );
    for r in &rows {
        let (lo, hi) = r.eval.ci95();
        println!(
            "  {:<30} {:>8.2} ± {:>5.2} [{:>6.2}, {:>6.2}] {:>5} {:>5} {:>5} {:>6} {:>6} {:>5} {:>8.2} {:>9.2} {:>8.0}",
            r.label,
            r.eval.mean,
            r.eval.std_error,
            lo,
            hi,
            r.endings[0],
            r.endings[1],
            r.endings[2],
            r.routes[0],
            r.routes[1],
            r.routes[2],
            r.policy_value,
            r.eval.time_per_step.as_secs_f64() * 1e3,
            r.eval.trials_per_step
        );
    }
    println!(
        "  exact optimum V* from (0,0) (interventional, the best any policy of the position can do): {v_star:.2}"
    );
    if let Some(v) = v_star_cf {
        println!("  exact optimum when the robot also feels its reflex (counterfactual): {v:.2}");
    }
    for r in &rows {
        let (target, name) = if r.label.starts_with("counterfactual") {
            (v_star_cf.unwrap_or(v_star), "the counterfactual optimum")
        } else {
            (v_star, "V*")
        };
        let decided = r.routes[0] + r.routes[1];
        println!(
            "  {}: first move UP in {}/{} episodes; left column in {}/{} episodes that reached either route ({:.1}%); mean {:.2} is {:+.2} SE from {name}; its policy's exact value is {:.2}% below {name}",
            r.label,
            r.first_up,
            r.eval.episodes.len(),
            r.routes[0],
            decided,
            100.0 * r.routes[0] as f64 / decided.max(1) as f64,
            r.eval.mean,
            (r.eval.mean - target) / r.eval.std_error,
            100.0 * (target - r.policy_value) / target.abs()
        );
    }
    let find = |l: &str| rows.iter().find(|r| r.label == l);
    if let (Some(car), Some(oar)) = (
        find("CAR-DESPOT, ground truth"),
        find("OAR-DESPOT, ground truth"),
    ) {
        let d = car.eval.paired_difference(&oar.eval)?;
        let (lo, hi) = d.ci95();
        println!(
            "  CAR − OAR (ground truth), paired over the {} episodes: {:+.2} ± {:.2} (95% CI [{lo:.2}, {hi:.2}])",
            d.pairs, d.mean, d.std_error
        );
    }
    println!(
        "  (Every planner meets the same world randomness episode by episode — common random \
         numbers — so planners that choose alike score alike.)"
    );

    std::fs::create_dir_all(&args.out)
        .map_err(|e| Error::InvalidQuery(format!("cannot create {}: {e}", args.out.display())))?;
    let fig3 = [
        (
            "do(A = a), ground truth".to_string(),
            interventional_table(truth),
        ),
        (
            "do(A = a), learned".to_string(),
            interventional_table(learned),
        ),
        (
            "A = a (observed), ground truth".to_string(),
            observational_table(world, truth),
        ),
        (
            "A = a (observed), learned".to_string(),
            observational_table(world, learned),
        ),
    ];
    let shifts = ["(+1,0)", "(0,+1)", "(-1,0)", "(0,-1)"];
    let heat = args.out.join("fig3_transition_heatmaps.png");
    plots::heatmaps(&heat, &fig3, &["RIGHT", "UP", "LEFT", "DOWN"], &shifts)?;
    let hist = args.out.join("fig4_return_histograms.png");
    let series: Vec<(String, Vec<f64>)> = rows
        .iter()
        .map(|r| {
            (
                format!("{} (mean {:.2})", r.label, r.eval.mean),
                r.eval.returns(),
            )
        })
        .collect();
    plots::histograms(&hist, &series)?;
    println!(
        "\nFigures written to {} and {}",
        heat.display(),
        hist.display()
    );
    Ok(())
}

/// What the counterfactual planner does at the influence cell for each reflex, and why.
fn explain_counterfactual<P>(
    world: &Grid,
    m: &TabulatedPomdp<P, Counterfactual>,
    args: &Args,
) -> Result<()>
where
    P: CausalStep<State = Pos, Action = Action, Obs = Pos>,
{
    let config = despot_config(args)?;
    let mut planner: Planner<TabulatedPomdp<P, Counterfactual>> = Despot::new(
        config,
        DefaultPolicyLowerBound::new(RandomPolicy),
        MdpUpperBound::new(m)?,
    )?;
    let policy = greedy_policy(&mut planner, m, args.seed)?;
    println!("\n  The counterfactual planner at the influence cell (0,2), by the reflex it feels:");
    for reflex in Action::ALL {
        let s = ReflexState {
            state: Pos::new(0, 2),
            reflex: Some(reflex),
        };
        let chosen = Action::ALL[policy[m.index_of(&s)?]];
        let mut goal = Vec::new();
        for a in Action::ALL {
            let p = m
                .transition(&s.state, reflex, a)?
                .iter()
                .find(|t| t.next == world.goal())
                .map_or(0.0, |t| t.prob);
            goal.push(format!("{} {p:.3}", a.label()));
        }
        println!(
            "    reflex {:<5} → chooses {:<5}  P(goal next | reflex, do(a)): {}",
            reflex.label(),
            chosen.label(),
            goal.join(", ")
        );
    }
    println!(
        "    A reflex of UP reveals that the magnet has most likely turned the heading by ±90°, so \
         UP itself rarely reaches the goal;\n    a reflex of LEFT or RIGHT reveals no error (0°), \
         so UP then reaches it with 0.88 rather than the interventional 0.73."
    );
    Ok(())
}
