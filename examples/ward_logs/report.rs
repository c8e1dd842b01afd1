//! What the example prints: the fits, what the log identifies, the parameters against the
//! truth, the interventional tables' error, and the planners in the true ward.

use std::time::Duration;

use cardespot::Result;
use cardespot::causal::CausalStep;
use cardespot::learn::Params;
use cardespot::learn::episodes::{EpisodeLog, Identification};
use cardespot::planner::{Budget, Despot, DespotConfig};
use cardespot::pomdp::exact::{self, BeliefSolver};
use cardespot::pomdp::{
    EvalConfig, Evaluation, ExactUpdater, ExplicitPomdp, FinitePomdp, JointOutcome, PlannerSeeds,
    SimConfig, evaluate_in,
};

use crate::Args;
use crate::learner::{check, learned_problem, truth};
use crate::model::{Care, Condition, Patient, Reading, WATCH, Ward};

/// The watch: the exact solvers' horizon.
const HORIZON: usize = WATCH as usize;

/// The ward example's planner: K = 500, a depth past the handover, λ = 0.01, fixed trials.
fn despot_config(trials: u64) -> DespotConfig {
    DespotConfig::default()
        .scenarios(500)
        .depth(HORIZON + 1)
        .lambda(0.01)
        .budget(Budget::Trials(trials))
}

/// Episodes in the true ward: the same world randomness for every planner (paired), each
/// planner seeded by its history (one deterministic policy, whose exact value is computed).
fn eval_config(args: &Args) -> EvalConfig {
    EvalConfig::default().episodes(args.runs).seed(1).sim(
        SimConfig::default()
            .max_steps(HORIZON)
            .planner_seeds(PlannerSeeds::PerHistory { seed: 7 }),
    )
}

/// The interventional outcomes of one action from one state.
pub(crate) type StepTable = (Patient, Care, Vec<JointOutcome<Patient, Reading>>);

/// A planner judged in the true ward: its Monte Carlo episodes and its exact value.
pub(crate) struct Row {
    eval: Evaluation<()>,
    exact: f64,
}

/// AR-DESPOT planning with `model`, in `world`.
fn plan<W, M>(world: &W, model: &M, args: &Args) -> Result<Row>
where
    W: ExplicitPomdp<State = Patient, Obs = Reading>,
    M: FinitePomdp<Obs = Reading>,
{
    let despot = Despot::with_default_bounds(model, despot_config(args.trials))?;
    let eval = evaluate_in(
        world,
        model,
        || despot.clone(),
        ExactUpdater::new,
        &eval_config(args),
    )?
    .without_states();
    let exact = exact::planner_value(
        world,
        model,
        &mut Despot::with_default_bounds(model, despot_config(args.trials))?,
        HORIZON,
        7,
        1_000_000,
    )?;
    Ok(Row { eval, exact })
}

/// The true ward's tables and its planners, for comparison.
pub(crate) struct Truth {
    car: Vec<StepTable>,
    v_star: f64,
    car_row: Row,
    oar_row: Row,
}

impl Truth {
    /// CAR and OAR planning with the true model, and the true interventional tables.
    pub(crate) fn new<W, O>(w: &Ward, car: &W, oar: &O, args: &Args) -> Result<Truth>
    where
        W: ExplicitPomdp<State = Patient, Obs = Reading> + Tables,
        O: FinitePomdp<State = Patient, Obs = Reading>,
    {
        let _ = w;
        let v_star = exact::solve_pomdp(car, HORIZON, 10_000_000)?.value;
        let car_row = plan(car, car, args)?;
        let oar_row = plan(car, oar, args)?;
        println!(
            "With the true model, in the true ward (AR-DESPOT, K = 500, {} trials per step, \
             {} episodes; exact values over every history): CAR {:.3} ± {:.3} (exactly {:.3}), \
             OAR {:.3} ± {:.3} (exactly {:.3}); the optimum V* = {v_star:.3}.",
            args.trials,
            args.runs,
            car_row.eval.mean,
            car_row.eval.std_error,
            car_row.exact,
            oar_row.eval.mean,
            oar_row.eval.std_error,
            oar_row.exact
        );
        Ok(Truth {
            car: car.all_tables()?,
            v_star,
            car_row,
            oar_row,
        })
    }
}

/// Every interventional table of a tabulated model, from the states of the first hour.
pub(crate) trait Tables {
    /// (state, action, outcomes) for every non-terminal state of hour 0 and every action.
    fn all_tables(&self) -> Result<Vec<StepTable>>;
}

impl<P> Tables for cardespot::causal::TabulatedPomdp<P, cardespot::causal::Interventional>
where
    P: CausalStep<State = Patient, Action = Care, Obs = Reading>,
{
    fn all_tables(&self) -> Result<Vec<StepTable>> {
        let mut out = Vec::new();
        for s in Ward::states().into_iter().filter(|s| s.hour == 0) {
            for a in [Care::Wait, Care::Treat] {
                out.push((s, a, self.transition(&s, a)?));
            }
        }
        Ok(out)
    }
}

/// What the planner needs, computed from a fit: the parameters, the interventional tables of
/// the step from each hidden state (both in the flare's labels), and the interventional
/// prediction of the first two hours' readings and outcomes from admission, for every pair of
/// actions (in no hidden label: the flare is summed out).
pub(crate) fn quantities(w: &Ward, params: &Params) -> Result<Vec<(String, f64)>> {
    check(params)?;
    let mut out = Vec::new();
    for p in &params.params {
        for (i, x) in p.value.iter().enumerate() {
            out.push((format!("parameter {}[{i}]", p.site), *x));
        }
    }
    let problem = learned_problem(w, params);
    let car = problem.interventional().tabulate(Ward::states())?;
    for (s, a, outcomes) in car.all_tables()? {
        for o in outcomes {
            out.push((
                format!("do-table {s:?} {a:?} -> {:?} {:?}", o.next, o.obs),
                o.prob,
            ));
        }
    }
    // Two open-loop hours from admission: P(z₁, outcome₁, z₂, outcome₂ | do(a₁, a₂)).
    let class = |o: &JointOutcome<Patient, Reading>| match o.next.condition {
        Condition::Recovered => "recovered",
        Condition::Crisis => "crisis",
        _ => "on",
    };
    for a1 in [Care::Wait, Care::Treat] {
        for a2 in [Care::Wait, Care::Treat] {
            let mut table: std::collections::BTreeMap<String, f64> = Default::default();
            for (s0, p0) in crate::model::admission() {
                for o1 in car.transition(&s0, a1)? {
                    let first = format!("{:?} {}", o1.obs, class(&o1));
                    if o1.terminal {
                        *table.entry(first).or_default() += p0 * o1.prob;
                        continue;
                    }
                    for o2 in car.transition(&o1.next, a2)? {
                        let key = format!("{first}, {:?} {}", o2.obs, class(&o2));
                        *table.entry(key).or_default() += p0 * o1.prob * o2.prob;
                    }
                }
            }
            for (k, p) in table {
                out.push((format!("predict do({a1:?}, {a2:?}): {k}"), p));
            }
        }
    }
    Ok(out)
}

/// The true parameters as a parameter set of the learner.
pub(crate) fn true_params(w: &Ward) -> Params {
    use cardespot::learn::{FittedParam, SupportKind};
    Params {
        model: "ward_learner".into(),
        params: truth(w, false)
            .into_iter()
            .map(|(site, value)| FittedParam {
                support: if value.len() > 1 {
                    SupportKind::Simplex
                } else {
                    SupportKind::Interval {
                        low: 0.0,
                        high: 1.0,
                    }
                },
                site,
                value,
            })
            .collect(),
    }
}

/// The fits: their log-likelihoods and times.
pub(crate) fn fits(id: &Identification, log: &EpisodeLog<Care, Reading>, t: Duration, args: &Args) {
    let lls: Vec<String> = id
        .fits
        .iter()
        .map(|f| format!("{:.2}", f.log_likelihood))
        .collect();
    let best = &id.fits[id.best];
    println!(
        "{} fits on two threads in {:.1} s ({:.1} ms per Adam step over {} distinct episodes: \
         {} (state, logged step) tables per step, {} hidden states met). Log-likelihoods: {}; \
         {} tied with the best (within 1.92 nats).",
        id.fits.len(),
        t.as_secs_f64(),
        t.as_secs_f64() * 1e3 / (id.fits.len() * args.steps) as f64 * 2.0,
        log.distinct(),
        best.tables,
        best.states,
        lls.join(", "),
        id.tied.len()
    );
    if !id.failed.is_empty() {
        println!(
            "  {} restarts diverged and were set aside: {:?}",
            id.failed.len(),
            id.failed.iter().map(|(r, _)| r).collect::<Vec<_>>()
        );
    }
}

/// What the log identifies, by group of quantities.
pub(crate) fn identification(id: &Identification) {
    println!(
        "  the log-likelihood is flat along {} directions of the parameters at the best fit",
        id.flat_directions
    );
    println!(
        "  identified: the tied fits agree, and the curvature's 95% interval is within ±0.05{}:",
        if id.tied.len() == 1 {
            " (one fit reached the best likelihood, so only the curvature judges)"
        } else {
            ""
        }
    );
    for group in ["parameter", "do-table", "predict"] {
        let qs: Vec<_> = id
            .quantities
            .iter()
            .filter(|q| q.name.starts_with(group))
            .collect();
        let ok = qs.iter().filter(|q| q.identified).count();
        let worst = qs
            .iter()
            .max_by(|a, b| (a.high - a.low).total_cmp(&(b.high - b.low)));
        match worst {
            Some(q) => {
                let se = qs.iter().map(|q| q.se).fold(0.0, f64::max);
                let median_se = {
                    let mut v: Vec<f64> = qs.iter().map(|q| q.se).collect();
                    v.sort_by(f64::total_cmp);
                    v[v.len() / 2]
                };
                println!(
                    "  {group:>9}s: {ok} of {} identified; the widest spread among tied fits \
                     {:.3} at `{}` ([{:.3}, {:.3}]); standard errors: median {median_se:.4}, \
                     largest {se:.4}",
                    qs.len(),
                    q.high - q.low,
                    q.name,
                    q.low,
                    q.high
                );
            }
            None => println!("  {group:>9}s: none"),
        }
    }
}

/// The best fit's parameters against the truth, in the flare labelling that matches it best.
pub(crate) fn parameters(w: &Ward, params: &Params) {
    let err = |swap: bool| {
        truth(w, swap)
            .iter()
            .map(|(site, t)| {
                let v = params.get(site).unwrap_or(&[]);
                t.iter()
                    .zip(v)
                    .map(|(a, b)| (a - b).abs())
                    .fold(0.0, f64::max)
            })
            .fold(0.0, f64::max)
    };
    let swap = err(true) < err(false);
    println!(
        "  parameters against the truth ({}): largest error {:.3}",
        if swap {
            "the flare's labels exchanged"
        } else {
            "in the truth's labels"
        },
        err(swap)
    );
    for (site, t) in truth(w, swap) {
        let v = params.get(&site).unwrap_or(&[]);
        let f = |xs: &[f64]| {
            xs.iter()
                .map(|x| format!("{x:.3}"))
                .collect::<Vec<_>>()
                .join(" ")
        };
        println!("    {site:<14} truth {:<28} learned {}", f(&t), f(v));
    }
}

/// The learned model's interventional tables against the truth's (largest absolute error),
/// and CAR / OAR planned with the learned model in the true ward.
pub(crate) fn planning(w: &Ward, params: &Params, truth: &Truth, args: &Args) -> Result<()> {
    check(params)?;
    let problem = learned_problem(w, params);
    let car = problem.interventional().tabulate(Ward::states())?;
    let oar = problem.observational().tabulate(Ward::states())?;
    let learned = car.all_tables()?;
    let mut worst = 0.0_f64;
    for ((s, a, t), (s2, a2, l)) in truth.car.iter().zip(&learned) {
        assert_eq!((s, a), (s2, a2));
        let p = |o: &[JointOutcome<Patient, Reading>], next: &Patient, z: Reading| {
            o.iter()
                .filter(|e| e.next == *next && e.obs == z)
                .map(|e| e.prob)
                .sum::<f64>()
        };
        for e in t.iter().chain(l.iter()) {
            worst = worst.max((p(t, &e.next, e.obs) - p(l, &e.next, e.obs)).abs());
        }
    }
    // The learned model's own optimum, executed in the true ward.
    let world = &truth_world(w)?;
    let mut solver = BeliefSolver::new(&car, HORIZON, 10_000_000);
    let v_learned_opt = exact::policy_value(world, &car, HORIZON, 0, 1_000_000, |b, t, _| {
        solver.optimal_action(b, t)
    })?;
    let car_row = plan(world, &car, args)?;
    let oar_row = plan(world, &oar, args)?;
    println!(
        "  interventional tables P(S′, Z | S, do(A)): largest error against the truth {worst:.4}; \
         the learned CAR model's optimal policy is worth {v_learned_opt:.3} in the true ward \
         (V* = {:.3})",
        truth.v_star
    );
    let show = |label: &str, r: &Row, t: &Row| -> Result<()> {
        let d = r.eval.paired_difference(&t.eval)?;
        println!(
            "  {label} with the learned model: {:.3} ± {:.3} (exactly {:.3}); with the true \
             model {:.3} ± {:.3} (exactly {:.3}); learned − true, paired: {:+.3} ± {:.3} \
             (exactly {:+.3})",
            r.eval.mean,
            r.eval.std_error,
            r.exact,
            t.eval.mean,
            t.eval.std_error,
            t.exact,
            d.mean,
            d.std_error,
            r.exact - t.exact
        );
        Ok(())
    };
    show("CAR-DESPOT", &car_row, &truth.car_row)?;
    show("OAR-DESPOT", &oar_row, &truth.oar_row)?;
    let d = car_row.eval.paired_difference(&oar_row.eval)?;
    println!(
        "  CAR − OAR, both learned, paired: {:+.3} ± {:.3} (exactly {:+.3})",
        d.mean,
        d.std_error,
        car_row.exact - oar_row.exact
    );
    Ok(())
}

/// The true ward's interventional model: the world every planner is judged in.
fn truth_world(
    w: &Ward,
) -> Result<
    cardespot::causal::TabulatedPomdp<
        impl CausalStep<State = Patient, Action = Care, Obs = Reading> + '_,
        cardespot::causal::Interventional,
    >,
> {
    crate::model::ward_problem(w)
        .interventional()
        .tabulate(Ward::states())
}
