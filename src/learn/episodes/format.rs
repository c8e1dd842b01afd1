//! Episode logs on disk: JSON lines (one episode per line) and CSV (one step per row), and
//! how a logged value is read and written ([`LogValue`]).
//!
//! A JSON line is an object with the episode's `steps` and its `end`:
//!
//! ```text
//! {"steps":[{"a":"Treat","z":"Alarm","reward":-2.0},{"a":"Wait","z":"Calm","reward":19.0,"flare":true}],"end":"terminal"}
//! ```
//!
//! Each step names the action site and the observation (by the problem's site names; a computed
//! observation is `"observation"`), optionally `"reward"`, and any other site seen at that
//! step under the names declared with [`LogFormat::column`]. A category is written by its
//! label (`"Treat"`), a boolean as `true`/`false`, a number as a number. `end` is
//! `"terminal"` or `"truncated"`; an episode whose actions were chosen from outside the SCM
//! (a planner's) has `"actions":"intervened"` (without it, they are `"observed"`).

use std::io::{BufRead, Write};

use serde_json::{Map, Value as Json};

use crate::causal::CausalStep;
use crate::effects::{AddrKey, Assignment};
use crate::error::{Error, Result};
use crate::learn::episodes::log::{Actions, Episode, EpisodeEnd, EpisodeLog, LoggedStep};
use crate::pomdp::Continuous;
use crate::value::{Category, Value};

/// A value a log can hold: written to and read from JSON, and given to the model as a site
/// value. Every [`Category`] (by its label, or as a number or boolean for the integer and
/// boolean types), `f64` and [`Continuous`] readings are.
pub trait LogValue: Sized + Clone {
    /// The value as JSON.
    fn to_json(&self) -> Json;
    /// The value read from JSON; `None` when `j` is no value of this type.
    fn from_json(j: &Json) -> Option<Self>;
    /// The site value the model's site takes.
    fn site_value(&self) -> Value;
    /// The value a site's value shows; `None` when it is of another type.
    fn from_site_value(v: &Value) -> Option<Self>;
    /// What a value of this type looks like, for messages.
    fn expected() -> String;
}

/// A site value as JSON: a category by its label, the rest as JSON numbers, booleans and
/// arrays (`None` for a struct value, which has no JSON form).
pub(crate) fn value_to_json(v: &Value) -> Option<Json> {
    Some(match v {
        Value::Finite { index, ty } => Json::from(*ty.labels.get(*index as usize)?),
        Value::Int(i) => {
            if let Ok(x) = i64::try_from(*i) {
                Json::from(x)
            } else {
                Json::from(u64::try_from(*i).ok()?)
            }
        }
        Value::Real(x) => Json::from(serde_json::Number::from_f64(*x)?),
        Value::Bool(b) => Json::from(*b),
        Value::Vector(xs) => Json::Array(
            xs.iter()
                .map(|x| serde_json::Number::from_f64(*x).map(Json::from))
                .collect::<Option<_>>()?,
        ),
        Value::Record { .. } => return None,
    })
}

impl<T: Category> LogValue for T {
    fn to_json(&self) -> Json {
        value_to_json(&self.to_value()).unwrap_or(Json::Null)
    }
    fn from_json(j: &Json) -> Option<Self> {
        match j {
            Json::Bool(b) => T::from_value(&Value::Bool(*b)),
            Json::Number(n) => n
                .as_i64()
                .map(i128::from)
                .or_else(|| n.as_u64().map(i128::from))
                .and_then(|i| T::from_value(&Value::Int(i))),
            Json::String(s) => (0..T::COUNT?)
                .filter_map(T::from_index)
                .find(|t| matches!(t.to_value(), Value::Finite { index, ty } if ty.labels.get(index as usize) == Some(&s.as_str()))),
            _ => None,
        }
    }
    fn site_value(&self) -> Value {
        self.to_value()
    }
    fn from_site_value(v: &Value) -> Option<Self> {
        T::from_value(v)
    }
    fn expected() -> String {
        let labels: Vec<String> = (0..T::COUNT.unwrap_or(0).min(12))
            .filter_map(T::from_index)
            .filter_map(|t| value_to_json(&t.to_value()).map(|j| j.to_string()))
            .collect();
        if labels.is_empty() {
            format!("a value of type {}", T::TYPE_NAME)
        } else {
            format!("one of {}", labels.join(", "))
        }
    }
}

impl LogValue for f64 {
    fn to_json(&self) -> Json {
        serde_json::Number::from_f64(*self).map_or(Json::Null, Json::from)
    }
    fn from_json(j: &Json) -> Option<Self> {
        j.as_f64().filter(|x| x.is_finite())
    }
    fn site_value(&self) -> Value {
        Value::Real(*self)
    }
    fn from_site_value(v: &Value) -> Option<Self> {
        match v {
            Value::Real(x) => Some(*x),
            _ => None,
        }
    }
    fn expected() -> String {
        "a finite number".into()
    }
}

impl LogValue for Continuous<f64> {
    fn to_json(&self) -> Json {
        self.0.to_json()
    }
    fn from_json(j: &Json) -> Option<Self> {
        f64::from_json(j).map(Continuous)
    }
    fn site_value(&self) -> Value {
        Value::Real(self.0)
    }
    fn from_site_value(v: &Value) -> Option<Self> {
        f64::from_site_value(v).map(Continuous)
    }
    fn expected() -> String {
        "a finite number".into()
    }
}

type Parse = fn(&Json) -> Option<Value>;

/// How a problem's episodes are written: the keys of the action, the observation and the
/// reward, and the other sites a log may hold (declared with their types).
///
/// ```
/// use cardespot::causal::{CausalProblem, CausalStep};
/// use cardespot::learn::episodes::{self, Episode, EpisodeEnd, EpisodeLog, LogFormat, LoggedStep};
/// use cardespot::prelude::*;
///
/// #[model]
/// fn step(s: bool) -> bool {
///     let u = sample!(Bernoulli::new(0.5)?);
///     let a = sample!(Bernoulli::new(if u { 0.9 } else { 0.2 })?);
///     let next = sample!(Bernoulli::new(if a && !u { 0.8 } else { 0.1 })?);
///     let z = sample!(Bernoulli::new(if next { 0.9 } else { 0.1 })?);
///     s || next
/// }
/// let problem = CausalProblem::new(|s: &bool| step(*s))
///     .action::<bool>("a")
///     .observation::<bool>("z")
///     .reward(|_, _, next: &bool| f64::from(u8::from(*next)))
///     .terminal(|next: &bool| *next)
///     .initial_belief([(false, 1.0)])
///     .discount(0.9);
/// let format = LogFormat::of(&problem).column::<bool>("u");
/// let ep = Episode::new(
///     vec![LoggedStep::new(true, true).reward(1.0).seen("u", false)?],
///     EpisodeEnd::Terminal,
/// );
/// let mut text = Vec::new();
/// episodes::write_jsonl(&mut text, &format, &ep)?;
/// assert_eq!(
///     String::from_utf8(text.clone()).unwrap(),
///     "{\"end\":\"terminal\",\"steps\":[{\"a\":true,\"reward\":1.0,\"u\":false,\"z\":true}]}\n"
/// );
/// let log: EpisodeLog<bool, bool> = episodes::read_jsonl(&text[..], &format)?;
/// assert_eq!(log.episodes().next().unwrap().0, ep);
/// # Ok::<(), cardespot::Error>(())
/// ```
#[derive(Clone, Debug)]
pub struct LogFormat {
    action: String,
    observation: String,
    columns: Vec<(String, Parse, String)>,
}

/// The key of the reward in a logged step.
pub const REWARD_KEY: &str = "reward";

/// The key of a computed observation (one that is not a site) in a logged step.
pub const OBSERVATION_KEY: &str = "observation";

impl LogFormat {
    /// The format of `problem`'s episodes: its action site, its observation site (or
    /// `"observation"` for a computed one) and `"reward"`, and no other column yet.
    pub fn of<P: CausalStep>(problem: &P) -> LogFormat {
        LogFormat {
            action: problem.action_site().to_string(),
            observation: problem
                .observation_site()
                .unwrap_or(OBSERVATION_KEY)
                .to_string(),
            columns: Vec::new(),
        }
    }

    /// The same format with another site a log may hold: `name` (an address, `"flare"`), of
    /// type `T`.
    pub fn column<T: LogValue>(mut self, name: &str) -> LogFormat {
        fn parse<T: LogValue>(j: &Json) -> Option<Value> {
            T::from_json(j).map(|t| t.site_value())
        }
        self.columns.retain(|c| c.0 != name);
        self.columns
            .push((name.to_string(), parse::<T> as Parse, T::expected()));
        self
    }

    /// The action's key.
    pub fn action_key(&self) -> &str {
        &self.action
    }

    /// The observation's key.
    pub fn observation_key(&self) -> &str {
        &self.observation
    }

    fn reserved(&self, key: &str) -> bool {
        key == self.action || key == self.observation || key == REWARD_KEY
    }

    /// Reads one step from its JSON object.
    fn step<A: LogValue, O: LogValue>(
        &self,
        obj: &Map<String, Json>,
        at: &dyn Fn() -> String,
    ) -> Result<LoggedStep<A, O>> {
        let field = |key: &str| {
            obj.get(key)
                .ok_or_else(|| Error::InvalidQuery(format!("{}: the step has no `{key}`", at())))
        };
        let bad = |key: &str, j: &Json, expected: String| {
            Error::InvalidQuery(format!(
                "{}: `{key}` is {j}, but the problem's `{key}` is {expected}: this log is of \
                 another model, or its values are spelt differently",
                at()
            ))
        };
        let aj = field(&self.action)?;
        let action = A::from_json(aj).ok_or_else(|| bad(&self.action, aj, A::expected()))?;
        let oj = field(&self.observation)?;
        let obs = O::from_json(oj).ok_or_else(|| bad(&self.observation, oj, O::expected()))?;
        let reward = match obj.get(REWARD_KEY) {
            None | Some(Json::Null) => None,
            Some(j) => Some(
                j.as_f64()
                    .filter(|r| r.is_finite())
                    .ok_or_else(|| bad(REWARD_KEY, j, "a finite number".into()))?,
            ),
        };
        let mut seen = Assignment::new();
        for (key, j) in obj {
            if self.reserved(key) || j.is_null() {
                continue;
            }
            let Some((_, parse, expected)) = self.columns.iter().find(|c| c.0 == *key) else {
                return Err(Error::InvalidQuery(format!(
                    "{}: the step has a column `{key}` the format does not declare; declare it \
                     with `LogFormat::column::<T>(\"{key}\")` (or drop it from the log)",
                    at()
                )));
            };
            let v = parse(j).ok_or_else(|| bad(key, j, expected.clone()))?;
            seen.insert(AddrKey::parse(key)?, v);
        }
        Ok(LoggedStep {
            action,
            obs,
            reward,
            seen,
        })
    }
}

/// Writes `episode` as one JSON line.
///
/// # Errors
/// [`Error::InvalidQuery`] when writing fails, and when a seen site's value has no JSON form
/// (a struct value).
pub fn write_jsonl<W: Write, A: LogValue, O: LogValue>(
    out: &mut W,
    format: &LogFormat,
    episode: &Episode<A, O>,
) -> Result<()> {
    let mut steps = Vec::with_capacity(episode.steps.len());
    for (t, s) in episode.steps.iter().enumerate() {
        let mut obj = Map::new();
        obj.insert(format.action.clone(), s.action.to_json());
        obj.insert(format.observation.clone(), s.obs.to_json());
        if let Some(r) = s.reward {
            obj.insert(REWARD_KEY.into(), r.to_json());
        }
        for (k, v) in s.seen.iter() {
            let j = value_to_json(v).ok_or_else(|| {
                Error::InvalidQuery(format!(
                    "step {t}: the value {v} of `{k}` has no JSON form (a struct value): log \
                     its fields as separate sites"
                ))
            })?;
            obj.insert(k.to_string(), j);
        }
        steps.push(Json::Object(obj));
    }
    let mut line = Map::new();
    line.insert("steps".into(), Json::Array(steps));
    line.insert(
        "end".into(),
        Json::from(match episode.end {
            EpisodeEnd::Terminal => "terminal",
            EpisodeEnd::Truncated => "truncated",
        }),
    );
    if episode.actions == Actions::Intervened {
        line.insert("actions".into(), Json::from("intervened"));
    }
    let text = serde_json::to_string(&Json::Object(line))
        .map_err(|e| Error::InvalidQuery(format!("writing an episode: {e}")))?;
    writeln!(out, "{text}").map_err(|e| Error::InvalidQuery(format!("writing an episode: {e}")))
}

fn read_actions(j: Option<&Json>, at: &dyn Fn() -> String) -> Result<Actions> {
    match j.map(|j| j.as_str()) {
        None | Some(Some("observed")) => Ok(Actions::Observed),
        Some(Some("intervened")) => Ok(Actions::Intervened),
        Some(_) => Err(Error::InvalidQuery(format!(
            "{}: `actions` must be \"observed\" or \"intervened\", got {}",
            at(),
            j.map_or(String::new(), ToString::to_string)
        ))),
    }
}

fn read_end(j: Option<&Json>, at: &dyn Fn() -> String) -> Result<EpisodeEnd> {
    match j.and_then(Json::as_str) {
        Some("terminal") => Ok(EpisodeEnd::Terminal),
        Some("truncated") => Ok(EpisodeEnd::Truncated),
        _ => Err(Error::InvalidQuery(format!(
            "{}: `end` must be \"terminal\" or \"truncated\", got {}",
            at(),
            j.map_or("nothing".to_string(), ToString::to_string)
        ))),
    }
}

/// Reads a log of JSON lines (one episode per line; blank lines are skipped), streaming: each
/// line is grouped into the log as it is read.
///
/// # Errors
/// [`Error::InvalidQuery`] naming the line (and the step) for a line that is not an episode,
/// a missing or misspelt key, a value the problem's type cannot take (a log of another model),
/// an undeclared column, an episode without steps, and a read that fails.
pub fn read_jsonl<R: BufRead, A, O>(input: R, format: &LogFormat) -> Result<EpisodeLog<A, O>>
where
    A: LogValue + std::fmt::Debug,
    O: LogValue + std::fmt::Debug,
{
    let mut log = EpisodeLog::new();
    for (n, line) in input.lines().enumerate() {
        let line = line.map_err(|e| Error::InvalidQuery(format!("reading line {}: {e}", n + 1)))?;
        if line.trim().is_empty() {
            continue;
        }
        let at_line = || format!("line {}", n + 1);
        let j: Json = serde_json::from_str(&line)
            .map_err(|e| Error::InvalidQuery(format!("{}: not JSON: {e}", at_line())))?;
        let Some(obj) = j.as_object() else {
            return Err(Error::InvalidQuery(format!(
                "{}: an episode is a JSON object with `steps` and `end`",
                at_line()
            )));
        };
        let Some(steps) = obj.get("steps").and_then(Json::as_array) else {
            return Err(Error::InvalidQuery(format!(
                "{}: the episode has no `steps` array",
                at_line()
            )));
        };
        let end = read_end(obj.get("end"), &at_line)?;
        let mut episode = Episode {
            steps: Vec::with_capacity(steps.len()),
            end,
            actions: read_actions(obj.get("actions"), &at_line)?,
        };
        for (t, s) in steps.iter().enumerate() {
            let at = || format!("line {}, step {t}", n + 1);
            let obj = s
                .as_object()
                .ok_or_else(|| Error::InvalidQuery(format!("{}: a step is a JSON object", at())))?;
            episode.steps.push(format.step(obj, &at)?);
        }
        log.push(&episode)
            .map_err(|e| Error::InvalidQuery(format!("{}: {e}", at_line())))?;
    }
    Ok(log)
}

/// Reads a log from CSV: a header row, then one row per step, the rows of an episode
/// consecutive and in order under the same `episode` id. The columns are `episode`, the
/// action's and the observation's keys, `end` (`terminal` or `truncated` on an episode's last
/// row, empty on the others), and optionally `reward`, `actions` (`observed` or `intervened`,
/// on an episode's first row) and the format's declared sites. An empty cell is a value not
/// logged. Cells are split at commas
/// (no quoting): category labels, numbers and `true`/`false`.
///
/// # Errors
/// As [`read_jsonl`], naming the row.
pub fn read_csv<R: BufRead, A, O>(input: R, format: &LogFormat) -> Result<EpisodeLog<A, O>>
where
    A: LogValue + std::fmt::Debug,
    O: LogValue + std::fmt::Debug,
{
    let mut lines = input.lines().enumerate();
    let header = match lines.next() {
        Some((_, Ok(h))) => h,
        Some((_, Err(e))) => return Err(Error::InvalidQuery(format!("reading the header: {e}"))),
        None => return Err(Error::InvalidQuery("the CSV file is empty".into())),
    };
    let names: Vec<String> = header.split(',').map(|c| c.trim().to_string()).collect();
    let Some(id_col) = names.iter().position(|c| c == "episode") else {
        return Err(Error::InvalidQuery(
            "the CSV header has no `episode` column (the id that groups a row into its episode)"
                .into(),
        ));
    };
    let end_col = names.iter().position(|c| c == "end");
    let actions_col = names.iter().position(|c| c == "actions");
    let Some(end_col) = end_col else {
        return Err(Error::InvalidQuery(
            "the CSV header has no `end` column: each episode's last row must say how it \
             ended (`terminal` or `truncated`)"
                .into(),
        ));
    };
    let mut log = EpisodeLog::new();
    // The episode being read: its id, its rows so far, and the `end` of its last row.
    let mut current: Option<(String, Episode<A, O>, Option<EpisodeEnd>)> = None;
    let mut done: ahash::AHashSet<String> = ahash::AHashSet::new();
    let flush = |cur: Option<(String, Episode<A, O>, Option<EpisodeEnd>)>,
                 log: &mut EpisodeLog<A, O>| {
        if let Some((id, mut ep, end)) = cur {
            ep.end = end.ok_or_else(|| {
                Error::InvalidQuery(format!(
                    "episode `{id}`: its last row has no `end` (`terminal` or `truncated`)"
                ))
            })?;
            log.push(&ep)
                .map_err(|e| Error::InvalidQuery(format!("episode `{id}`: {e}")))?;
        }
        Ok::<(), Error>(())
    };
    for (n, line) in lines {
        let line = line.map_err(|e| Error::InvalidQuery(format!("reading row {}: {e}", n + 1)))?;
        if line.trim().is_empty() {
            continue;
        }
        let cells: Vec<&str> = line.split(',').map(str::trim).collect();
        if cells.len() != names.len() {
            return Err(Error::InvalidQuery(format!(
                "row {}: {} cells under a header of {} columns",
                n + 1,
                cells.len(),
                names.len()
            )));
        }
        let id = cells[id_col].to_string();
        let mut obj = Map::new();
        for (i, (name, cell)) in names.iter().zip(&cells).enumerate() {
            if i == id_col || i == end_col || Some(i) == actions_col || cell.is_empty() {
                continue;
            }
            let j = match *cell {
                "true" => Json::Bool(true),
                "false" => Json::Bool(false),
                c => serde_json::from_str::<serde_json::Number>(c)
                    .map(Json::Number)
                    .unwrap_or_else(|_| Json::String(c.to_string())),
            };
            obj.insert(name.clone(), j);
        }
        let at = || format!("row {}", n + 1);
        let step = format.step(&obj, &at)?;
        let end = match cells[end_col] {
            "" => None,
            e => Some(read_end(Some(&Json::from(e)), &at)?),
        };
        let actions = match actions_col.map(|c| cells[c]) {
            None | Some("") => None,
            Some(a) => Some(read_actions(Some(&Json::from(a)), &at)?),
        };
        match &mut current {
            Some((cid, ep, cend)) if *cid == id => {
                if cend.is_some() {
                    return Err(Error::InvalidQuery(format!(
                        "row {}: episode `{id}` goes on after a row that gave its `end`: only \
                         an episode's last row says how it ended",
                        n + 1
                    )));
                }
                if actions.is_some_and(|a| a != ep.actions) {
                    return Err(Error::InvalidQuery(format!(
                        "row {}: episode `{id}` says its actions came from elsewhere than its \
                         first row did",
                        n + 1
                    )));
                }
                ep.steps.push(step);
                *cend = end;
            }
            _ => {
                if let Some((cid, ..)) = &current {
                    done.insert(cid.clone());
                }
                if done.contains(&id) {
                    return Err(Error::InvalidQuery(format!(
                        "row {}: episode `{id}` appears again after other episodes: keep each \
                         episode's rows together, in order",
                        n + 1
                    )));
                }
                flush(current.take(), &mut log)?;
                current = Some((
                    id,
                    Episode {
                        steps: vec![step],
                        end: EpisodeEnd::Truncated,
                        actions: actions.unwrap_or_default(),
                    },
                    end,
                ));
            }
        }
    }
    flush(current.take(), &mut log)?;
    Ok(log)
}
