//! A fitted parameter set: saved to and loaded from JSON, and plugged back into a model.

use std::path::Path;

use ahash::AHashMap;
use serde::{Deserialize, Serialize};

use crate::dist::{Distribution, Support};
use crate::effects::visits::not_visited;
use crate::effects::{
    AddrKey, Effect, Graph, Handler, Index, ModelInfo, Msg, SiteKind, VisitLog, With,
};
use crate::error::{Error, Result};
use crate::real::Real;

/// The support of a saved parameter, as written in JSON.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SupportKind {
    /// ℝ.
    Real,
    /// (0, ∞).
    Positive,
    /// (low, high).
    Interval {
        /// Lower end.
        low: f64,
        /// Upper end.
        high: f64,
    },
    /// A probability simplex.
    Simplex,
    /// ℝᵏ.
    Vector,
}

impl From<Support> for SupportKind {
    fn from(s: Support) -> Self {
        match s {
            Support::Real => SupportKind::Real,
            Support::Positive => SupportKind::Positive,
            Support::Interval { low, high } => SupportKind::Interval { low, high },
            Support::Simplex(_) => SupportKind::Simplex,
            Support::Vector(_) => SupportKind::Vector,
        }
    }
}

impl SupportKind {
    /// Why `value` is not a point of this support or of its boundary (a true parameter may be
    /// exactly 0 or 1, or a simplex may have zero coordinates), or `None` when it is.
    pub fn reject(&self, value: &[f64]) -> Option<String> {
        if let Some(x) = value.iter().find(|x| !x.is_finite()) {
            return Some(format!("{x} is not a finite number"));
        }
        match *self {
            SupportKind::Real | SupportKind::Vector => None,
            SupportKind::Positive => value
                .iter()
                .find(|x| **x < 0.0)
                .map(|x| format!("{x} is negative")),
            SupportKind::Interval { low, high } => value
                .iter()
                .find(|x| !(**x >= low && **x <= high))
                .map(|x| format!("{x} is outside [{low}, {high}]")),
            SupportKind::Simplex => {
                let sum: f64 = value.iter().sum();
                if let Some(x) = value.iter().find(|x| **x < 0.0) {
                    Some(format!("coordinate {x} of a simplex is negative"))
                } else if (sum - 1.0).abs() > 1e-6 {
                    Some(format!("the coordinates of a simplex sum to {sum}, not 1"))
                } else {
                    None
                }
            }
        }
    }
}

/// One fitted parameter: its site address and its value in the support.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FittedParam {
    /// The site address (`"p_u"`, `"p_uc[1,0]"`).
    pub site: String,
    /// The support.
    pub support: SupportKind,
    /// The value: one number, or a vector's coordinates.
    pub value: Vec<f64>,
}

/// A set of fitted parameters (point estimates of a model's declared parameters, `param!`).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Params {
    /// The model the parameters were fitted to.
    pub model: String,
    /// The parameters, in the order the model visits them.
    pub params: Vec<FittedParam>,
}

impl Params {
    /// The value at a site address.
    pub fn get(&self, site: &str) -> Option<&[f64]> {
        self.params
            .iter()
            .find(|p| p.site == site)
            .map(|p| p.value.as_slice())
    }

    /// The number of scalar coordinates over all parameters.
    pub fn coordinates(&self) -> usize {
        self.params.iter().map(|p| p.value.len()).sum()
    }

    /// JSON text (floats round-trip bit for bit).
    ///
    /// # Errors
    /// [`Error::InvalidQuery`] naming the parameter when a value is NaN or infinite (JSON has
    /// no such numbers), or if serialisation fails.
    pub fn to_json(&self) -> Result<String> {
        if let Some(p) = self
            .params
            .iter()
            .find(|p| p.value.iter().any(|x| !x.is_finite()))
        {
            return Err(Error::InvalidQuery(format!(
                "parameter `{}` has a non-finite value {:?}, which JSON cannot hold; refit it \
                 (a diverged fit reports Error::Diverged)",
                p.site, p.value
            )));
        }
        serde_json::to_string_pretty(self)
            .map_err(|e| Error::InvalidQuery(format!("cannot write parameters as JSON: {e}")))
    }

    /// Parses JSON written by [`Params::to_json`].
    ///
    /// # Errors
    /// [`Error::InvalidQuery`] naming what is malformed.
    pub fn from_json(text: &str) -> Result<Params> {
        serde_json::from_str(text)
            .map_err(|e| Error::InvalidQuery(format!("cannot read parameters from JSON: {e}")))
    }

    /// Saves to a file.
    ///
    /// # Errors
    /// [`Error::Io`] naming the file, or the errors of [`to_json`](Self::to_json).
    pub fn save(&self, path: impl AsRef<Path>) -> Result<()> {
        let path = path.as_ref();
        std::fs::write(path, self.to_json()?).map_err(|e| Error::io("write", path, e))
    }

    /// Loads from a file.
    ///
    /// # Errors
    /// [`Error::Io`] naming the file, or the errors of [`from_json`](Self::from_json).
    pub fn load(path: impl AsRef<Path>) -> Result<Params> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path).map_err(|e| Error::io("read", path, e))?;
        Params::from_json(&text)
    }
}

/// A model whose parameter sites take fitted values: each is fixed (cut from its prior, adding
/// nothing to the weight), so the model then runs under every handler like a model written
/// with those numbers.
pub type WithParams<M> = With<M, ParamValues>;

/// The effect [`WithParams`] installs: the fitted values, by address, with their supports.
#[derive(Clone, Debug)]
pub struct ParamValues {
    keys: Vec<(AddrKey, SupportKind, Vec<f64>)>,
    /// Each key's place in `keys`, by its site's name and index: a visit finds its value in
    /// one look-up however many parameters the set has.
    by_address: AHashMap<(&'static str, Index), u32>,
}

/// An address with `arity` index components, for a hint.
fn example_address(name: &str, arity: u8) -> String {
    if arity == 0 {
        name.to_string()
    } else {
        let zeros = vec!["0"; usize::from(arity)].join(",");
        format!("{name}[{zeros}]")
    }
}

impl<M: ModelInfo> With<M, ParamValues> {
    /// Plugs `params` into `model`.
    ///
    /// When a query runs, a parameter's support must be its site's, and a declared parameter
    /// (`param!`) that the set has no value for, and that nothing else fixes (conditioning,
    /// `do`), is [`Error::MissingParameter`] rather than a silent draw from its prior.
    ///
    /// # Errors
    /// [`Error::BadAddress`] for a malformed address in `params`, [`Error::UnknownSite`] for one
    /// the model lacks, [`Error::InvalidQuery`] for parameters fitted to another model (by
    /// name), a site given twice, or an address whose index does not match its site's (an
    /// unindexed name for an indexed site, or the wrong number of components), or a value
    /// outside the support the file gives it ([`SupportKind::reject`]).
    pub fn new(model: M, params: &Params) -> Result<Self> {
        let graph = model.graph();
        if params.model != graph.model {
            return Err(Error::InvalidQuery(format!(
                "the parameters were fitted to model `{}`, not `{}`; load the file that belongs \
                 to this model (a set built by hand names its model in `Params::model`)",
                params.model, graph.model
            )));
        }
        let mut keys: Vec<(AddrKey, SupportKind, Vec<f64>)> =
            Vec::with_capacity(params.params.len());
        let mut by_address = AHashMap::with_capacity(params.params.len());
        for p in &params.params {
            if p.site.trim() != p.site {
                return Err(Error::InvalidQuery(format!(
                    "parameter `{}` has white space around its address: a saved address is \
                     written without (`w[3]`, `x[1, 2]`); correct the file",
                    p.site
                )));
            }
            let key = AddrKey::parse(&p.site)?;
            let Some(site) = graph.site(&key.name) else {
                return Err(graph.unknown_site("with_params", &key.name));
            };
            let given = key.index.as_slice().len();
            if given != usize::from(site.arity) {
                return Err(Error::InvalidQuery(format!(
                    "parameter `{}` has {given} index components, but site `{}` has {}: name \
                     each instance, e.g. `{}`",
                    p.site,
                    site.name,
                    site.arity,
                    example_address(site.name, site.arity)
                )));
            }
            if by_address
                .insert((site.name, key.index), crate::cast::id32(keys.len()))
                .is_some()
            {
                return Err(Error::InvalidQuery(format!(
                    "parameter `{}` is given twice; keep one value per site",
                    p.site
                )));
            }
            if let Some(why) = p.support.reject(&p.value) {
                return Err(Error::InvalidQuery(format!(
                    "parameter `{}` = {:?} is not in its support {:?}: {why} (re-fit, or correct the \
                     file)",
                    p.site, p.value, p.support
                )));
            }
            keys.push((key, p.support, p.value.clone()));
        }
        Ok(With::wrap(model, ParamValues { keys, by_address }))
    }
}

/// The handler [`WithParams`] installs.
pub struct ParamValuesHandler<'a, H> {
    keys: &'a [(AddrKey, SupportKind, Vec<f64>)],
    by_address: &'a AHashMap<(&'static str, Index), u32>,
    /// Key `i`'s visit flag is `log`'s `i`.
    log: VisitLog<'a>,
    next: H,
}

impl<R: Real, H: Handler<R>> Handler<R> for ParamValuesHandler<'_, H> {
    #[inline]
    fn sample<D: Distribution<R>>(&mut self, msg: &mut Msg<'_, D, R>) -> Result<()> {
        if msg.blocked || msg.is_intervened() {
            return self.next.sample(msg);
        }
        let Some(support) = msg.dist.support() else {
            return self.next.sample(msg);
        };
        let found = self.by_address.get(&(msg.addr.site.name, msg.addr.index));
        let Some(i) = found.map(|&i| i as usize) else {
            // Not in the set. An ordinary continuous site (a per-record latent, noise) runs as
            // usual. A declared parameter is fine if something further out fixes it (evidence,
            // `do`), an error if it would be drawn from its prior (or enumerated over its
            // support).
            if msg.addr.site.kind != SiteKind::Param {
                return self.next.sample(msg);
            }
            match self.next.sample(msg) {
                Err(Error::InfiniteSupport { site, .. }) => {
                    return Err(Error::MissingParameter { site });
                }
                other => other?,
            }
            if msg.is_prior_draw() && !msg.is_intervened() {
                return Err(Error::MissingParameter {
                    site: msg.addr.to_string(),
                });
            }
            return Ok(());
        };
        let (_, kind, v) = &self.keys[i];
        // A parameter's site visited twice in one run uses the one value twice: not an error.
        let _ = self.log.mark(i);
        let expected = SupportKind::from(support);
        if *kind != expected {
            return Err(Error::InvalidQuery(format!(
                "parameter `{}` was saved with support {kind:?}, but the site's {} has support \
                 {expected:?}; the file belongs to another version of the model",
                msg.addr,
                msg.dist.name()
            )));
        }
        let flat: smallvec::SmallVec<[R; 8]> = v.iter().map(|x| R::from_f64(*x)).collect();
        let value = msg
            .dist
            .value_from_flat(&flat)
            .ok_or_else(|| Error::WrongType {
                handler: "with_params",
                site: msg.addr.to_string(),
                expected: <D::Value as crate::value::SiteValue>::TYPE_NAME,
                got: "a parameter of another dimension",
            })?;
        msg.intervene(value);
        self.next.sample(msg)
    }
}

impl Effect for ParamValues {
    type Handler<'a, R: Real, H: Handler<R> + 'a> = ParamValuesHandler<'a, H>;
    #[inline]
    fn handler<'a, R: Real, H: Handler<R> + 'a>(
        &'a self,
        next: H,
        log: VisitLog<'a>,
    ) -> ParamValuesHandler<'a, H> {
        ParamValuesHandler {
            keys: &self.keys,
            by_address: &self.by_address,
            log,
            next,
        }
    }
    #[inline]
    fn visit_entries(&self) -> u32 {
        crate::cast::id32(self.keys.len())
    }
    /// A parameter no run of the query used (an index past the model's loops, say
    /// `p_uc[9,9]`) is an error: it would otherwise be silently ignored.
    fn end(&self, graph: &'static Graph, log: VisitLog<'_>) -> Result<()> {
        match (0..self.keys.len()).find(|&i| !log.visited(i)) {
            None => Ok(()),
            Some(i) => Err(not_visited(
                "with_params",
                self.keys[i].0.to_string(),
                graph,
            )),
        }
    }
}
