//! Learning GridWorldConfounded's dynamics from logged records (the paper's section IV-B):
//! the data, the learning model and its ground truth. The experiment's scores (the
//! closed-form MAP, the tables of Fig. 3, the KL) are the example's,
//! `examples/gridworld_confounded/scores.rs`.
//!
//! A record is ⟨UC, U, A, ΔS⟩: whether the robot was in the influence cell, the orientation
//! error (observed by the survey team's extra sensor), the reactive action and the relative
//! transition. The learning model [`grid_learner`] has the same causal structure as the truth,
//! with P(U), P_UC(ΔS | A, U) and P_0(ΔS | A) unknown categoricals under uniform Dirichlet
//! priors; the robot's reflex P(A | U) is its own, known rule.

use smallvec::SmallVec;

use crate::dist::{Bernoulli, Categorical, Dirichlet, Simplex};
use crate::effects::{Assignment, ModelExt};
use crate::error::Result;
use crate::infer::Infer;
use crate::learn::{Dataset, FittedParam, Params, SupportKind};
use crate::model;
use crate::real::Real;
use crate::rng::stream;
use crate::value::{Category, SiteValue};

use super::{Action, Grid, OrientationError, Pos, Shift, grid_step};

/// The columns of a GridWorld record.
pub const COLUMNS: [&str; 4] = ["uc", "u", "a", "delta"];

/// The learning model: unknown P(U), P_UC(ΔS | A, U), P_0(ΔS | A) with uniform Dirichlet
/// priors; `uc_share` is the survey's known share of records taken in the influence cell.
#[model]
pub fn grid_learner<R: Real>(world: &Grid, uc_share: f64) -> Shift {
    let p_u = param!(prior = Dirichlet::<R>::symmetric(3, 1.0)?);
    let mut p_uc: SmallVec<[Simplex<R>; 12]> = SmallVec::new();
    for a in 0..4usize {
        for u in 0..3usize {
            let row = param!("p_uc"[a, u] => prior = Dirichlet::<R>::symmetric(4, 1.0)?);
            p_uc.push(row);
        }
    }
    let mut p_0: SmallVec<[Simplex<R>; 4]> = SmallVec::new();
    for a in 0..4usize {
        let row = param!("p_0"[a] => prior = Dirichlet::<R>::symmetric(4, 1.0)?);
        p_0.push(row);
    }
    let uc = sample!(Bernoulli::<R>::with_prob(R::from_f64(uc_share))?);
    let u = sample!(Categorical::<OrientationError, R>::with_probs(
        p_u.as_slice()
    )?);
    let a = sample!(Categorical::<Action, R>::with_probs(&reactive_probs::<R>(
        world, uc, u
    ))?);
    let row = if uc {
        &p_uc[a.index() * 3 + u.index()]
    } else {
        &p_0[a.index()]
    };
    let delta = sample!(Categorical::<Shift, R>::with_probs(row.as_slice())?);
    delta
}

/// The robot's known reflex P(A | U) in (`uc`) or out of the influence cell.
fn reactive_probs<R: Real>(world: &Grid, uc: bool, u: OrientationError) -> [R; 4] {
    let row = if uc {
        world.dynamics().reactive[u.index()]
    } else {
        [0.25; 4]
    };
    row.map(R::from_f64)
}

/// A free cell under the influence, and one not, for reading the true dynamics.
fn cells(world: &Grid) -> (Pos, Pos) {
    let infl = world.cells().find(|c| world.is_influenced(*c));
    let free = world.cells().find(|c| !world.is_influenced(*c));
    (infl.unwrap_or(world.start()), free.unwrap_or(world.start()))
}

/// Draws `n` records from the ground-truth SCM: a share `uc_share` in the influence cell, the
/// rest uniformly over the other free cells; then one step of [`grid_step`] each.
///
/// # Errors
/// Only if the model fails (it does not for a valid grid).
pub fn generate(world: &Grid, n: usize, uc_share: f64, seed: u64) -> Result<Dataset> {
    use rand::RngExt;
    let mut data = Dataset::new(&COLUMNS)?;
    data.reserve(n);
    let (infl, _) = cells(world);
    let others: Vec<Pos> = world.cells().filter(|c| !world.is_influenced(*c)).collect();
    let mut rng = stream(seed, crate::rng::keys::GRIDWORLD_DATA, 0);
    let mut sampler = crate::effects::Sampler::<_, f64>::new(
        stream(seed, crate::rng::keys::GRIDWORLD_DATA, 1),
        false,
    );
    let mut trace = crate::effects::Trace::with_capacity(4);
    for _ in 0..n {
        let uc = rng.random::<f64>() < uc_share;
        let s = if uc || others.is_empty() {
            infl
        } else {
            others[rng.random_range(0..others.len())]
        };
        trace.clear();
        sampler.reset();
        {
            let mut h = crate::effects::handlers::TraceHandler::new(&mut trace, &mut sampler);
            crate::effects::Model::run(&grid_step(world, s), &mut h)?;
        }
        sampler.check_sites()?;
        let e = trace.entries();
        // Sites in order: u, a, drift, delta.
        data.push(&[
            Some(uc.to_value()),
            Some(e[0].value.clone()),
            Some(e[1].value.clone()),
            Some(e[3].value.clone()),
        ])?;
    }
    Ok(data)
}

/// The exact P(ΔS | do(A = a), U = u) at cell `s`, by enumeration of the SCM.
pub fn true_shift_probs(world: &Grid, s: Pos, a: Action, u: OrientationError) -> Result<[f64; 4]> {
    let mut data = Assignment::new();
    data.insert(crate::effects::AddrKey::parse("u")?, u.to_value());
    let mut act = Assignment::new();
    act.insert(crate::effects::AddrKey::parse("a")?, a.to_value());
    let q = grid_step(world, s)
        .intervene(act)
        .condition(data)
        .enumerate()?;
    let mut out = [0.0; 4];
    for (d, p) in q.marginal_of::<Shift>("delta")? {
        out[d.index()] = p;
    }
    Ok(out)
}

/// The ground truth as a parameter set of [`grid_learner`].
///
/// # Errors
/// Only if enumeration fails (it does not for a valid grid).
pub fn true_params(world: &Grid) -> Result<Params> {
    let (infl, free) = cells(world);
    let mut params = vec![FittedParam {
        site: "p_u".into(),
        support: SupportKind::Simplex,
        value: world.dynamics().p_u.to_vec(),
    }];
    for a in Action::ALL {
        for u in OrientationError::ALL {
            params.push(FittedParam {
                site: format!("p_uc[{},{}]", a.index(), u.index()),
                support: SupportKind::Simplex,
                value: true_shift_probs(world, infl, a, u)?.to_vec(),
            });
        }
    }
    for a in Action::ALL {
        params.push(FittedParam {
            site: format!("p_0[{}]", a.index()),
            support: SupportKind::Simplex,
            value: true_shift_probs(world, free, a, OrientationError::Zero)?.to_vec(),
        });
    }
    Ok(Params {
        model: "grid_learner".into(),
        params,
    })
}
