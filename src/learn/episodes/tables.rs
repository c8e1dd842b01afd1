//! The step's weights as the forward algorithm asks for them: from a hidden state s under a
//! logged step e, every successor s′ with w(s, e, s′) = P(s′, e | s), found by enumerating the
//! step SCM conditioned on e (its latent sites summed out; an action chosen from outside is
//! do(A = a) instead, so that it says nothing of the reflex or what drives it), on the tape; each (s, e) once per
//! learner step, however many episodes pass through it.

use ahash::AHashMap;
use smallvec::SmallVec;

use crate::causal::CausalStep;
use crate::effects::handlers::{ConditionHandler, InterveneHandler};
use crate::effects::visits::{Resolved, not_visited};
use crate::effects::{AddrKey, Assignment, Enumerator, Graph, Model, ModelInfo, Visits};
use crate::error::{Error, Result};
use crate::infer::Query;
use crate::learn::episodes::bounds::{LearnerStep, LoggedProblem};
use crate::learn::episodes::format::LogValue;
use crate::learn::episodes::forward::Weights;
use crate::learn::episodes::log::EpisodeLog;
use crate::learn::objective::{ParamHandler, State};
use crate::learn::tape::Var;
use crate::value::Value;

/// A logged step as evidence for the step SCM, and the action as an intervention when it was
/// chosen from outside.
struct Prepared {
    evidence: Assignment,
    resolved: Resolved,
    intervention: Assignment,
    intervention_resolved: Resolved,
    /// Whether some path of some table explained it (visited every site it names).
    accepted: bool,
    /// An entry some path that ran to the end never visited (such a path is not counted: the
    /// log saw the site).
    missing: Option<usize>,
}

/// The tables of one learner step, and what persists across steps (the states met, the
/// prepared evidence, the parameters).
pub(crate) struct StepTables<'a, P: CausalStep, F> {
    problem: &'a P,
    step: &'a F,
    log: &'a EpisodeLog<P::Action, P::Obs>,
    graph: &'static Graph,
    prepared: Vec<Prepared>,
    pub(crate) states: Vec<P::State>,
    ids: AHashMap<P::State, u32>,
    index: AHashMap<(u32, u32), u32>,
    /// Per table: its first entry, its length, and its shift (the largest log-weight).
    spans: Vec<(u32, u32, f64)>,
    next: Vec<u32>,
    /// Per entry: log w on the tape, w / e^shift, and ∂ log L / ∂ log w.
    log_weight: Vec<Var>,
    value: Vec<f64>,
    pub(crate) adjoint: Vec<f64>,
    pub(crate) params: State,
    max_paths: usize,
    /// Whether the model's own effects were checked to be visited.
    own_checked: bool,
}

/// A logged reward and a computed one agree (to 10⁻⁹, relative above 1).
fn same_reward(logged: f64, computed: f64) -> bool {
    (logged - computed).abs() <= 1e-9 * logged.abs().max(1.0)
}

impl<'a, P, F> StepTables<'a, P, F>
where
    P: LoggedProblem,
    F: LearnerStep<P>,
{
    /// Prepares the log's distinct steps as evidence for the step SCM, checking their sites'
    /// names against it.
    ///
    /// # Errors
    /// [`Error::InEpisode`] around an unknown site (a column the step SCM lacks) at the first
    /// episode and step that has it.
    pub(crate) fn new(
        problem: &'a P,
        step: &'a F,
        log: &'a EpisodeLog<P::Action, P::Obs>,
        mut params: State,
        max_paths: usize,
    ) -> Result<Self> {
        let first = problem.initial().first().ok_or_else(|| {
            Error::InvalidQuery(
                "the problem has no initial belief: give one with `.initial_belief(..)`, the \
                 belief every logged episode starts from"
                    .into(),
            )
        })?;
        let graph = step(&first.0).graph();
        let mut prepared = Vec::with_capacity(log.steps.len());
        for d in &log.steps {
            let mut evidence = Assignment::new();
            let mut intervention = Assignment::new();
            let action = (
                AddrKey::parse(problem.action_site())?,
                d.step.action.site_value(),
            );
            if d.intervened {
                intervention.insert(action.0, action.1);
            } else {
                evidence.insert(action.0, action.1);
            }
            if let Some(z) = problem.observation_site() {
                evidence.insert(AddrKey::parse(z)?, d.step.obs.site_value());
            }
            if let (Some(r), Some(site)) = (d.step.reward, problem.reward_site()) {
                evidence.insert(AddrKey::parse(site)?, Value::Real(r));
            }
            for (k, v) in d.step.seen.iter() {
                evidence.insert(k.clone(), v.clone());
            }
            evidence
                .check_names(graph, "episode log")
                .and_then(|()| intervention.check_names(graph, "episode log"))
                .map_err(|e| Error::InEpisode {
                    episode: d.first_seen.0,
                    step: d.first_seen.1,
                    source: Box::new(e),
                })?;
            prepared.push(Prepared {
                resolved: Resolved::new(&evidence, graph),
                evidence,
                intervention_resolved: Resolved::new(&intervention, graph),
                intervention,
                accepted: false,
                missing: None,
            });
        }
        // The sites some step logs are data, never parameters: a continuous one a step leaves
        // unlogged is named as such by the learner.
        let mut names: Vec<String> = prepared
            .iter()
            .flat_map(|p| p.evidence.iter().chain(p.intervention.iter()))
            .map(|(k, _)| k.name.clone())
            .collect();
        names.sort();
        names.dedup();
        params.observed_names = names;
        Ok(StepTables {
            problem,
            step,
            log,
            graph,
            prepared,
            states: Vec::new(),
            ids: AHashMap::new(),
            index: AHashMap::new(),
            spans: Vec::new(),
            next: Vec::new(),
            log_weight: Vec::new(),
            value: Vec::new(),
            adjoint: Vec::new(),
            params,
            max_paths,
            own_checked: false,
        })
    }

    /// The id of state `s`, interning it.
    pub(crate) fn intern(&mut self, s: &P::State) -> u32 {
        if let Some(&i) = self.ids.get(s) {
            return i;
        }
        let i = crate::cast::id32(self.states.len());
        self.states.push(s.clone());
        self.ids.insert(s.clone(), i);
        i
    }

    /// Forgets this learner step's tables (the states and the evidence stay).
    pub(crate) fn begin_step(&mut self, step: u64) {
        self.index.clear();
        self.spans.clear();
        self.next.clear();
        self.log_weight.clear();
        self.value.clear();
        self.adjoint.clear();
        self.params.step = step;
        self.params.prior = Var::constant(0.0);
    }

    /// Why distinct step `k` is impossible from every state of the belief, when a site it
    /// names is the reason: no path that ran to the end visited it (a misspelt column, or a
    /// site the step never reaches).
    pub(crate) fn unvisited(&self, k: u32) -> Option<Error> {
        let prep = &self.prepared[k as usize];
        let i = prep.missing.filter(|_| !prep.accepted)?;
        let (key, _) = prep.evidence.iter().nth(i)?;
        Some(not_visited("episode log", key.to_string(), self.graph))
    }

    /// The number of tables built this learner step.
    pub(crate) fn table_count(&self) -> usize {
        self.spans.len()
    }

    /// Every entry's log-weight times its adjoint: a function with this step's gradient (its
    /// value is not the log-likelihood; the caller adds the difference).
    pub(crate) fn linearised(&self) -> Var {
        let mut total = Var::constant(0.0);
        for (w, g) in self.log_weight.iter().zip(&self.adjoint) {
            if *g != 0.0 {
                total += *w * *g;
            }
        }
        total
    }

    /// Builds the table of state `s` under distinct step `k`.
    fn build(&mut self, s: u32, k: u32) -> Result<()> {
        let state = self.states[s as usize].clone();
        let d = &self.log.steps[k as usize];
        let action = d.step.action;
        let problem = self.problem;
        let model = (self.step)(&state);
        let query = Query::begin(&model)?;
        let prep = &self.prepared[k as usize];
        let visits = Visits::new(crate::cast::id32(prep.evidence.len()));
        let intervened = Visits::new(crate::cast::id32(prep.intervention.len()));
        let mut e = Enumerator::<Var>::new();
        let mut found: SmallVec<[(P::State, Var); 16]> = SmallVec::new();
        // Whether some path ran to the end (only then do its visits say which sites the step
        // has: a path cut short by impossible evidence never reaches the later ones), and an
        // entry such a path skipped.
        let mut completed = false;
        let mut missing = None;
        while e.next_path(self.max_paths)? {
            self.params.cursor = 0;
            let (seen, done) = (visits.next_run(), intervened.next_run());
            let result = {
                let ph = ParamHandler {
                    state: &mut self.params,
                    next: &mut e,
                };
                let observed = ConditionHandler::new(&prep.evidence, &prep.resolved, seen, ph);
                let mut h = InterveneHandler::new(
                    &prep.intervention,
                    &prep.intervention_resolved,
                    done,
                    observed,
                );
                model.run_in(query.next_run(), &mut h)
            };
            let Some(next) = e.visited.finish(result)? else {
                continue;
            };
            completed = true;
            // A path that never reached a site the log saw does not explain the step.
            if let Some(i) = (0..prep.evidence.len()).find(|i| !seen.visited_in_this_run(*i)) {
                missing = missing.or(Some(i));
                continue;
            }
            if (0..prep.intervention.len()).any(|i| !done.visited_in_this_run(i)) {
                continue;
            }
            if problem.is_terminal(&next) != d.ends {
                continue;
            }
            if problem.observation_site().is_none()
                && problem.observation(&state, action, &next, None) != Some(d.step.obs)
            {
                continue;
            }
            if let Some(r) = d.step.reward
                && problem.reward_site().is_none()
            {
                match problem.reward(&state, action, &next, None) {
                    Some(x) if same_reward(r, x) => {}
                    _ => continue,
                }
            }
            found.push((next, e.log_joint));
        }
        let prep = &mut self.prepared[k as usize];
        prep.accepted |= !found.is_empty();
        prep.missing = prep.missing.or(missing);
        if completed && !self.own_checked {
            query.check_visited()?;
            self.own_checked = true;
        }
        // Paths to the same successor are one entry: log Σ exp(log joint), on the tape.
        let start = crate::cast::id32(self.next.len());
        let mut ids: SmallVec<[(u32, Var); 16]> =
            found.iter().map(|(n, lj)| (self.intern(n), *lj)).collect();
        ids.sort_by_key(|x| x.0);
        let mut i = 0;
        while i < ids.len() {
            let mut j = i + 1;
            while j < ids.len() && ids[j].0 == ids[i].0 {
                j += 1;
            }
            let group: SmallVec<[Var; 16]> = ids[i..j].iter().map(|x| x.1).collect();
            let lw = crate::learn::objective::log_sum_exp_var(&group);
            if lw.value() > f64::NEG_INFINITY {
                self.next.push(ids[i].0);
                self.log_weight.push(lw);
                self.adjoint.push(0.0);
            }
            i = j;
        }
        let shift = self.log_weight[start as usize..]
            .iter()
            .map(|w| w.value())
            .fold(f64::NEG_INFINITY, f64::max);
        for w in &self.log_weight[start as usize..] {
            self.value.push((w.value() - shift).exp());
        }
        let len = crate::cast::id32(self.next.len()) - start;
        self.spans.push((start, len, shift));
        Ok(())
    }
}

impl<P, F> Weights for StepTables<'_, P, F>
where
    P: LoggedProblem,
    F: LearnerStep<P>,
{
    fn table(&mut self, s: u32, step: u32) -> Result<u32> {
        if let Some(&t) = self.index.get(&(s, step)) {
            return Ok(t);
        }
        let t = crate::cast::id32(self.spans.len());
        self.build(s, step).map_err(|e| {
            let d = &self.log.steps[step as usize];
            Error::InEpisode {
                episode: d.first_seen.0,
                step: d.first_seen.1,
                source: Box::new(e),
            }
        })?;
        self.index.insert((s, step), t);
        Ok(t)
    }

    fn entries(&self, t: u32) -> (&[u32], &[f64], f64) {
        let (start, len, shift) = self.spans[t as usize];
        let r = start as usize..(start + len) as usize;
        (&self.next[r.clone()], &self.value[r], shift)
    }

    fn add_adjoint(&mut self, t: u32, j: usize, g: f64) {
        let (start, _, _) = self.spans[t as usize];
        self.adjoint[start as usize + j] += g;
    }

    fn states(&self) -> usize {
        self.states.len()
    }
}
