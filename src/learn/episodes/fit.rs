//! The episode learner: MAP estimates of a step SCM's parameters from logged episodes, by Adam
//! on log p(θ) + Σ log p(episode | θ), each episode's hidden states summed out by the forward
//! algorithm.

use crate::effects::ModelInfo;
use crate::error::{Error, Result};
use crate::learn::adam::Adam;
use crate::learn::episodes::bounds::{LearnerStep, LoggedProblem};
use crate::learn::episodes::forward::{Forward, Weights};
use crate::learn::episodes::log::EpisodeLog;
use crate::learn::episodes::tables::StepTables;
use crate::learn::map::{
    MapConfig, Scratch, diverged, edge_of_support, fitted_params, update, validate_common,
};
use crate::learn::objective::State;
use crate::learn::params::Params;
use crate::learn::tape::{self, Var};

/// The result of [`fit_episodes`].
#[derive(Clone, Debug)]
#[non_exhaustive]
pub struct EpisodeFit {
    /// The point estimates.
    pub params: Params,
    /// The loss, −(log p(θ) + Σ log p(episode | θ)) / N, at each step (before its update).
    pub losses: Vec<f64>,
    /// Σ log p(episode | θ) over the log at each step (before its update), beside `losses`.
    pub log_likelihoods: Vec<f64>,
    /// Σ log p(episode | θ) over the log at the final parameters (no prior).
    pub log_likelihood: f64,
    /// Whether the relative-change rule stopped the fit early.
    pub converged: bool,
    /// The number of episodes N.
    pub episodes: u64,
    /// The number of distinct episodes.
    pub distinct: usize,
    /// The hidden states the forward algorithm met.
    pub states: usize,
    /// The (state, logged step) tables of the last step: the model's enumerations per step.
    pub tables: usize,
    /// The parameters' unconstrained coordinates, in the order the model declares them.
    pub(crate) theta: Vec<f64>,
}

impl EpisodeFit {
    /// The last recorded loss per episode.
    pub fn final_loss(&self) -> f64 {
        self.losses.last().copied().unwrap_or(f64::NAN)
    }
}

/// Fits the MAP estimates of the parameters of `step` (the problem's step SCM with its
/// parameters declared by `param!`, run with the tape's [`Var`]) to the logged episodes,
/// summing each episode's hidden state (and any confounder in it) out with the forward
/// algorithm: the cost of a learner step is linear in the logged steps, and each distinct
/// (state, logged step) pair is enumerated once per step however many episodes share it.
///
/// `problem` gives everything but the dynamics: the action and observation sites (or the
/// observation rule), the reward (a logged reward is evidence), the terminal rule (an episode
/// ends at its first terminal state, and an episode logged as truncated reaches none) and the
/// initial belief every episode starts from. Its own step is not run: build the learned model
/// from the fitted parameters (`WithParams`) afterwards.
///
/// The settings are [`fit_map`](crate::learn::fit_map)'s, but steps are full-batch (`batch`
/// must be `None`): episodes are grouped, so a batch gains little.
///
/// # Errors
/// - [`Error::InEpisode`] naming the episode and step, around: a site the step SCM lacks
///   ([`Error::UnknownSite`]) or never visits ([`Error::SiteNotVisited`]), a value of the
///   wrong type ([`Error::WrongType`]), and a step of probability zero
///   ([`Error::ZeroEvidence`]: no state the belief holds explains it; a log of another model);
/// - an empty log, no initial belief, or one that holds a terminal state
///   ([`Error::InvalidQuery`]), or whose weights are negative, not finite or all zero
///   ([`Error::InvalidBelief`]); bad settings ([`Error::InvalidConfig`]); divergence
///   ([`Error::Diverged`], naming the parameter).
pub fn fit_episodes<P, F>(
    problem: &P,
    step: F,
    log: &EpisodeLog<P::Action, P::Obs>,
    cfg: &MapConfig,
) -> Result<EpisodeFit>
where
    P: LoggedProblem,
    F: LearnerStep<P>,
{
    let progress = crate::progress::terminal_or_quiet(cfg.progress, "learning");
    fit_from(problem, &step, log, cfg, None, &*progress)
}

/// [`fit_episodes`] reporting its steps (and the loss every 50 steps) to `progress` instead of
/// the bar `cfg.progress` asks for.
///
/// # Errors
/// As [`fit_episodes`].
pub fn fit_episodes_with_progress<P, F>(
    problem: &P,
    step: F,
    log: &EpisodeLog<P::Action, P::Obs>,
    cfg: &MapConfig,
    progress: &dyn crate::progress::Progress,
) -> Result<EpisodeFit>
where
    P: LoggedProblem,
    F: LearnerStep<P>,
{
    fit_from(problem, &step, log, cfg, None, progress)
}

/// The log-likelihood of each distinct episode of `log` (in the order first logged, with its
/// count) under `step` with the parameters `params`: the forward algorithm alone, keeping one
/// belief whatever the episodes' lengths. An episode of probability zero scores −∞.
///
/// # Errors
/// As [`fit_episodes`], but for the step of probability zero; [`Error::MissingParameter`]
/// for a parameter `params` lacks, [`Error::InvalidQuery`] for a value outside its support.
pub fn score_episodes<P, F>(
    problem: &P,
    step: F,
    log: &EpisodeLog<P::Action, P::Obs>,
    params: &Params,
) -> Result<Vec<(f64, u64)>>
where
    P: LoggedProblem,
    F: LearnerStep<P>,
{
    let mut state = empty_state(None);
    state.preset = Some(params.clone());
    let mut tables = StepTables::new(problem, &step, log, state, MapConfig::default().max_paths)?;
    let start = start_belief(problem, &mut tables)?;
    tape::reset();
    tables.begin_step(0);
    let mut forward = Forward::default();
    let mut out = Vec::with_capacity(log.episodes.len());
    for ep in &log.episodes {
        let ll = forward
            .run(&mut tables, &start, &ep.steps, None)?
            .unwrap_or(f64::NEG_INFINITY);
        out.push((ll, ep.count));
    }
    Ok(out)
}

pub(super) fn empty_state(jitter: Option<u64>) -> State {
    State {
        entries: Vec::new(),
        cursor: 0,
        step: 0,
        prior: Var::constant(0.0),
        observed_names: Vec::new(),
        jitter,
        preset: None,
    }
}

/// The problem's initial belief, normalised, as state ids.
pub(super) fn start_belief<P, F>(
    problem: &P,
    tables: &mut StepTables<'_, P, F>,
) -> Result<Vec<(u32, f64)>>
where
    P: LoggedProblem,
    F: LearnerStep<P>,
{
    // The belief's own checks: finite, non-negative weights with a positive total.
    let initial = crate::pomdp::ParticleBelief::from_weighted(problem.initial().to_vec())?;
    let mut out: Vec<(u32, f64)> = Vec::with_capacity(initial.len());
    for (s, w) in initial.states().iter().zip(initial.weights()) {
        if *w == 0.0 {
            continue;
        }
        if problem.is_terminal(s) {
            return Err(Error::InvalidQuery(format!(
                "the initial belief holds the terminal state {s:?}: an episode cannot start \
                 where it ends"
            )));
        }
        let id = tables.intern(s);
        match out.iter_mut().find(|(i, _)| *i == id) {
            Some(e) => e.1 += w,
            None => out.push((id, *w)),
        }
    }
    Ok(out)
}

/// [`fit_episodes`], its new parameters started at their initial values moved by normal draws
/// under `jitter` (a restart's seed), if given.
pub(super) fn fit_from<P, F>(
    problem: &P,
    step: &F,
    log: &EpisodeLog<P::Action, P::Obs>,
    cfg: &MapConfig,
    jitter: Option<u64>,
    progress: &dyn crate::progress::Progress,
) -> Result<EpisodeFit>
where
    P: LoggedProblem,
    F: LearnerStep<P>,
{
    validate_common(cfg)?;
    if cfg.batch.is_some() {
        return Err(Error::InvalidConfig {
            param: "batch",
            reason: "the episode learner takes full-batch steps (episodes are grouped): set \
                     batch to None"
                .into(),
        });
    }
    if log.is_empty() {
        return Err(Error::InvalidQuery(
            "the episode log is empty: log some episodes first".into(),
        ));
    }
    let mut tables = StepTables::new(problem, step, log, empty_state(jitter), cfg.max_paths)?;
    let start = start_belief(problem, &mut tables)?;
    let model_name = step(&problem.initial()[0].0).graph().model;
    let mut forward = Forward::default();
    let mut adam = Adam::new();
    let mut scratch = Scratch::default();
    let mut losses = Vec::with_capacity(cfg.steps.min(1 << 16));
    let mut log_likelihoods = Vec::with_capacity(cfg.steps.min(1 << 16));
    let mut converged = false;
    let mut log_likelihood;
    progress.start(cfg.steps as u64, "steps");
    let mut reported = 0;
    let mut step_no = 0;
    loop {
        let last = step_no == cfg.steps || converged;
        let (ll, loss) = evaluate(&mut tables, &mut forward, &start, log, step_no, !last)?;
        log_likelihood = ll;
        let loss_value = loss.value();
        if !last {
            losses.push(loss_value);
            log_likelihoods.push(log_likelihood);
        }
        if !loss_value.is_finite() {
            return Err(diverged(&tables.params, "the loss", loss_value));
        }
        if last {
            progress.advance(
                (step_no - reported) as u64,
                &format!("loss {loss_value:.6}"),
            );
            break;
        }
        update(
            &mut tables.params,
            loss,
            &mut scratch,
            &mut adam,
            &cfg.adam,
            step_no,
        )?;
        if step_no % 50 == 0 {
            progress.advance(
                (step_no - reported) as u64,
                &format!("loss {loss_value:.6}"),
            );
            reported = step_no;
        }
        if let Some(tol) = cfg.rel_tol
            && losses.len() >= 2
        {
            let prev = losses[losses.len() - 2];
            if ((loss_value - prev) / prev.abs().max(1e-300)).abs() < tol {
                converged = true;
            }
        }
        step_no += 1;
    }
    progress.finish();
    Ok(EpisodeFit {
        params: fitted_params(&tables.params, model_name),
        losses,
        log_likelihoods,
        log_likelihood,
        converged,
        episodes: log.len(),
        distinct: log.distinct(),
        states: tables.states(),
        tables: tables.table_count(),
        theta: tables
            .params
            .entries
            .iter()
            .flat_map(|e| e.theta.iter().copied())
            .collect(),
    })
}

/// One evaluation of the objective at the parameters `tables` holds, on a fresh tape as
/// learner step `step_no`: Σ log p(episode | θ), and the loss −(log p(θ) + Σ log p(episode |
/// θ)) / N, whose gradient (with `gradient`) is on the tape.
///
/// # Errors
/// An episode of probability zero ([`Error::InEpisode`] around [`Error::ZeroEvidence`] at the
/// first step, divergence later), and the tables' errors.
pub(super) fn evaluate<P, F>(
    tables: &mut StepTables<'_, P, F>,
    forward: &mut Forward,
    start: &[(u32, f64)],
    log: &EpisodeLog<P::Action, P::Obs>,
    step_no: usize,
    gradient: bool,
) -> Result<(f64, Var)>
where
    P: LoggedProblem,
    F: LearnerStep<P>,
{
    tape::reset();
    tables.begin_step(step_no as u64);
    let mut log_likelihood = 0.0;
    for ep in &log.episodes {
        let count = ep.count as f64;
        match forward.run(tables, start, &ep.steps, gradient.then_some(count))? {
            Ok(ll) => log_likelihood += count * ll,
            Err(imp) => {
                let d = &log.steps[ep.steps[imp.step] as usize];
                let what = format!(
                    "the logged step (action {:?}, observation {:?}{}{}) from every state the \
                     belief holds",
                    d.step.action,
                    d.step.obs,
                    d.step
                        .reward
                        .map_or(String::new(), |r| format!(", reward {r}")),
                    if d.step.seen.is_empty() {
                        String::new()
                    } else {
                        format!(", seen {:?}", d.step.seen)
                    },
                );
                let why = tables
                    .unvisited(ep.steps[imp.step])
                    .unwrap_or(Error::ZeroEvidence { site: what.clone() });
                if step_no > 0 && matches!(why, Error::ZeroEvidence { .. }) {
                    return Err(edge_of_support(&tables.params, step_no, &what));
                }
                return Err(Error::InEpisode {
                    episode: ep.first,
                    step: imp.step,
                    source: Box::new(why),
                });
            }
        }
    }
    let n = log.len() as f64;
    let prior = tables.params.prior;
    let loss = if gradient {
        let lin = tables.linearised();
        -(lin - lin.value() + log_likelihood + prior) / n
    } else {
        Var::constant(-(log_likelihood + prior.value()) / n)
    };
    Ok((log_likelihood, loss))
}
