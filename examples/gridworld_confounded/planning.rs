//! Section 3: planning with CAR-, OAR- and counterfactual DESPOT, learned and ground-truth
//! models, always executing in the ground-truth world (the paper's Table I and Fig. 4).

use std::time::Instant;

use cardespot::causal::{CausalStep, Counterfactual, Inference, ReflexState, TabulatedPomdp};
use cardespot::learn::Params;
use cardespot::models::gridworld::{
    Action, Grid, LearnedDynamics, Pos, grid_problem, grid_step, learned_step,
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

use crate::report::{Ending, Route, ending, greedy_policy, route};
use crate::scores::{interventional_table, observational_table};
use crate::{Args, Tabulation, Which, plots};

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
    let config = DespotConfig::default()
        .scenarios(500)
        .depth(HORIZON)
        .xi(0.95)
        .lambda(0.01)
        .budget(budget);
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
    // Built once (its errors returned here), copied into each episode.
    let despot: Planner<M> = Despot::for_model(
        model,
        despot_config(args)?,
        DefaultPolicyLowerBound::new(RandomPolicy),
        MdpUpperBound::new(model)?,
    )?;
    // The episode seeds of the paper experiment's runs (kept so the table reproduces).
    let seeds: Vec<u64> = (0..args.runs as u64)
        .map(|i| derive_seed(args.seed, 9, i))
        .collect();
    let sim = SimConfig::default().max_steps(HORIZON).record_states(true);
    let episodes = evaluate_seeds(
        world,
        model,
        || despot.clone(),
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
    let policy = greedy_policy(&mut despot.clone(), model, args.seed)?;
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

pub(crate) fn plan(world: &Grid, args: &Args, learned: &Params, truth: &Params) -> Result<()> {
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
    let runs = |k: Which| args.semantics == Which::All || args.semantics == k;
    let mut rows = Vec::new();
    let mut queries = 0;
    // A planner's model: a semantics of a causal problem, tabulated over the grid's cells.
    macro_rules! tab {
        ($view:expr) => {
            $view.tabulate_with(world.cells(), inference)
        };
    }
    // Runs a planner on a tabulated model in `world` and keeps its row; gives the model back.
    macro_rules! planner_row {
        ($world:expr, $model:expr, $label:expr) => {{
            let m = $model;
            queries += m.build_stats().0;
            rows.push(run_planner(world, $world, &m, $label, args)?);
            m
        }};
    }
    if runs(Which::Observational) {
        planner_row!(&world_do, tab!(lp.observational())?, "OAR-DESPOT, learned");
        // The reflex takes every action somewhere it is asked (tabulating refuses otherwise).
        let m = tab!(gt.observational())?;
        planner_row!(&world_do, m, "OAR-DESPOT, ground truth");
    }
    if runs(Which::Interventional) {
        planner_row!(&world_do, tab!(lp.interventional())?, "CAR-DESPOT, learned");
        planner_row!(
            &world_do,
            tab!(gt.interventional())?,
            "CAR-DESPOT, ground truth"
        );
    }
    let mut v_star_cf = None;
    if runs(Which::Counterfactual) {
        // The counterfactual world: the robot feels its reflex before it acts.
        let world_cf = gt.counterfactual().tabulate(world.cells())?;
        v_star_cf =
            Some(exact::solve(&world_cf, HORIZON)?.value(&world_cf, &world_cf.initial_belief())?);
        planner_row!(
            &world_cf,
            tab!(lp.counterfactual())?,
            "counterfactual, learned"
        );
        let m = planner_row!(
            &world_cf,
            tab!(gt.counterfactual())?,
            "counterfactual, ground truth"
        );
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
