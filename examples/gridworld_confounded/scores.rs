//! The learning experiment's scores (the paper's section IV-B): the closed-form MAP, the
//! relative-transition tables of Fig. 3, the transition KL and the data's entropy. Included
//! by the example and by `tests/ppl/learn.rs`.

use cardespot::infer::Infer;
use cardespot::learn::{FittedParam, Grouped, Params, SupportKind, WithParams};
use cardespot::models::gridworld::learning::{grid_learner, true_params};
use cardespot::models::gridworld::{Action, Grid, OrientationError, Pos, Shift};
use cardespot::prelude::*;

/// The MAP under uniform Dirichlet priors in closed form: the normalised counts.
pub(crate) fn closed_form_map(data: &Grouped) -> Params {
    let mut n_u = [0u64; 3];
    let mut n_uc = [[[0u64; 4]; 3]; 4];
    let mut n_0 = [[0u64; 4]; 4];
    for (rec, n) in data.groups() {
        let get = |name: &str| {
            rec.iter()
                .find(|(k, _)| k.name == name)
                .map(|(_, v)| v.clone())
        };
        let (Some(uc), Some(a), Some(d)) = (get("uc"), get("a"), get("delta")) else {
            continue;
        };
        let uc = bool::from_value(&uc).unwrap_or(false);
        let a = Action::from_value(&a).map_or(0, Category::index);
        let d = Shift::from_value(&d).map_or(0, Category::index);
        let u = get("u")
            .and_then(|v| OrientationError::from_value(&v))
            .map(Category::index);
        if let Some(u) = u {
            n_u[u] += n;
        }
        match (uc, u) {
            (true, Some(u)) => n_uc[a][u][d] += n,
            (false, _) => n_0[a][d] += n,
            _ => {}
        }
    }
    let norm = |c: &[u64]| {
        let t: u64 = c.iter().sum();
        c.iter()
            .map(|x| {
                if t == 0 {
                    1.0 / c.len() as f64
                } else {
                    *x as f64 / t as f64
                }
            })
            .collect::<Vec<f64>>()
    };
    let mut params = vec![FittedParam {
        site: "p_u".into(),
        support: SupportKind::Simplex,
        value: norm(&n_u),
    }];
    for (a, rows) in n_uc.iter().enumerate() {
        for (u, c) in rows.iter().enumerate() {
            params.push(FittedParam {
                site: format!("p_uc[{a},{u}]"),
                support: SupportKind::Simplex,
                value: norm(c),
            });
        }
    }
    for (a, c) in n_0.iter().enumerate() {
        params.push(FittedParam {
            site: format!("p_0[{a}]"),
            support: SupportKind::Simplex,
            value: norm(c),
        });
    }
    Params {
        model: "grid_learner".into(),
        params,
    }
}

/// The interventional relative transition P(ΔS | S ∈ influence, do(A = a)) = Σᵤ P(u) P_UC(ΔS | a, u)
/// under a parameter set, for each action.
pub(crate) fn interventional_table(params: &Params) -> [[f64; 4]; 4] {
    let p_u = params.get("p_u").unwrap_or(&[0.0; 3]);
    let mut out = [[0.0; 4]; 4];
    for (a, row) in out.iter_mut().enumerate() {
        for (u, pu) in p_u.iter().enumerate() {
            if let Some(p) = params.get(&format!("p_uc[{a},{u}]")) {
                for (d, x) in row.iter_mut().enumerate() {
                    *x += pu * p[d];
                }
            }
        }
    }
    out
}

/// The observational relative transition P(ΔS | S ∈ influence, A = a) under a parameter set:
/// the reflex P(A | U) weighs the orientation errors.
pub(crate) fn observational_table(world: &Grid, params: &Params) -> [[f64; 4]; 4] {
    let p_u = params.get("p_u").unwrap_or(&[0.0; 3]);
    let mut out = [[0.0; 4]; 4];
    for (a, row) in out.iter_mut().enumerate() {
        let mut z = 0.0;
        for (u, pu) in p_u.iter().enumerate() {
            let w = pu * world.dynamics().reactive[u][a];
            z += w;
            if let Some(p) = params.get(&format!("p_uc[{a},{u}]")) {
                for (d, x) in row.iter_mut().enumerate() {
                    *x += w * p[d];
                }
            }
        }
        row.iter_mut().for_each(|x| *x /= z);
    }
    out
}

/// KL(P ‖ P̂) of the full transition P(S′ | S, A, U), per (s, a, u): its mean over free cells
/// and actions (uniform) and orientation errors (weighted by the true P(U)), and its maximum.
///
/// The truth comes first: it has zeros (a move never goes backwards) where a fitted softmax does
/// not, so only this direction is finite.
pub(crate) fn transition_kl(world: &Grid, truth: &Params, learned: &Params) -> (f64, f64) {
    let p_u = truth.get("p_u").unwrap_or(&[0.0; 3]);
    let (mut mean, mut max, mut total_w) = (0.0, 0.0f64, 0.0);
    let cells: Vec<Pos> = world.cells().collect();
    for s in &cells {
        for a in 0..4 {
            for (u, pu) in p_u.iter().enumerate() {
                let site = if world.is_influenced(*s) {
                    format!("p_uc[{a},{u}]")
                } else {
                    format!("p_0[{a}]")
                };
                let (Some(p), Some(q)) = (truth.get(&site), learned.get(&site)) else {
                    continue;
                };
                let kl: f64 = p
                    .iter()
                    .zip(q)
                    .filter(|(p, _)| **p > 0.0)
                    .map(|(p, q)| p * (p / q).ln())
                    .sum();
                let w = pu / (cells.len() as f64 * 4.0);
                mean += w * kl;
                total_w += w;
                max = max.max(kl);
            }
        }
    }
    (mean / total_w.max(f64::MIN_POSITIVE), max)
}

/// The exact entropy (nats per record) of the data-generating distribution of records.
///
/// # Errors
/// Only if enumeration fails.
pub(crate) fn data_entropy(world: &Grid, uc_share: f64) -> Result<f64> {
    let truth = true_params(world)?;
    let m = WithParams::new(grid_learner::<f64>(world, uc_share), &truth)?;
    let q = m.enumerate()?;
    Ok(-q
        .iter()
        .filter(|(p, _)| *p > 0.0)
        .map(|(p, _)| p * p.ln())
        .sum::<f64>())
}
