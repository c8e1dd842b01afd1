//! The curvature of the log-likelihood at a fit: the observed information matrix (by central
//! differences of the exact gradient), its eigen-decomposition, and the delta-method standard
//! error of each quantity, infinite where the quantity moves along a direction the log leaves
//! flat. The curvature is that of the objective the learner maximises (the log-likelihood and
//! the log prior: with the uniform priors of the examples, the log-likelihood's alone).

use crate::effects::ModelInfo;
use crate::error::{Error, Result};
use crate::learn::episodes::bounds::{LearnerStep, LoggedProblem};
use crate::learn::episodes::fit::{EpisodeFit, empty_state, evaluate, start_belief};
use crate::learn::episodes::forward::Forward;
use crate::learn::episodes::log::EpisodeLog;
use crate::learn::episodes::tables::StepTables;
use crate::learn::map::fitted_params;
use crate::learn::params::Params;
use crate::learn::tape;

/// The step of the central differences, in unconstrained coordinates.
const H: f64 = 1e-4;

/// Per episode, an information below this marks a direction the log leaves flat.
const FLAT: f64 = 1e-6;

/// The standard error of each quantity at `fit` (infinite for one that moves along a flat
/// direction: information below 10⁻⁶ per episode), with the number of flat directions. The
/// curvature is the MAP objective's: an informative prior adds its own.
// Matrices indexed by row and column read as the formulas do.
#[allow(clippy::needless_range_loop)]
pub(super) fn standard_errors<P, F, Q>(
    problem: &P,
    step: &F,
    log: &EpisodeLog<P::Action, P::Obs>,
    max_paths: usize,
    fit: &EpisodeFit,
    quantities: &Q,
) -> Result<(Vec<f64>, usize)>
where
    P: LoggedProblem,
    F: LearnerStep<P>,
    Q: Fn(&Params) -> Result<Vec<(String, f64)>>,
{
    let mut tables = StepTables::new(problem, step, log, empty_state(None), max_paths)?;
    let start = start_belief(problem, &mut tables)?;
    let mut forward = Forward::default();
    let model = step(&problem.initial()[0].0).graph().model;
    // One pass declares the parameters (in the fit's order); then they are set to the fit's.
    evaluate(&mut tables, &mut forward, &start, log, 0, false)?;
    let d = fit.theta.len();
    let mut eval_no = 1;
    let set = |tables: &mut StepTables<'_, P, F>, theta: &[f64]| {
        let mut k = 0;
        for e in &mut tables.params.entries {
            for t in &mut e.theta {
                *t = theta[k];
                k += 1;
            }
        }
    };
    let mut gradient = |tables: &mut StepTables<'_, P, F>, theta: &[f64]| -> Result<Vec<f64>> {
        set(tables, theta);
        let (_, loss) = evaluate(tables, &mut forward, &start, log, eval_no, true)?;
        eval_no += 1;
        let g = tape::gradient(loss)?;
        let mut out = Vec::with_capacity(d);
        for e in &tables.params.entries {
            for v in &e.inputs {
                out.push(g.wrt(*v));
            }
        }
        out.resize(d, 0.0);
        Ok(out)
    };
    // The information matrix, n · ∇² loss.
    let n = log.len() as f64;
    let mut info = vec![vec![0.0; d]; d];
    let mut theta = fit.theta.clone();
    for j in 0..d {
        theta[j] = fit.theta[j] + H;
        let up = gradient(&mut tables, &theta)?;
        theta[j] = fit.theta[j] - H;
        let down = gradient(&mut tables, &theta)?;
        theta[j] = fit.theta[j];
        for i in 0..d {
            info[i][j] = n * (up[i] - down[i]) / (2.0 * H);
        }
    }
    for i in 0..d {
        for j in 0..i {
            let m = (info[i][j] + info[j][i]) / 2.0;
            info[i][j] = m;
            info[j][i] = m;
        }
    }
    if let Some(bad) = info.iter().flatten().find(|x| !x.is_finite()) {
        return Err(Error::Diverged {
            what: "the curvature of the log-likelihood at the best fit".into(),
            value: *bad,
            hint: "a parameter sits where the likelihood is not smooth; check the fit".into(),
        });
    }
    let (values, vectors) = jacobi_eigen(info);
    // Each quantity's gradient in the unconstrained coordinates.
    let mut params_at = |theta: &[f64]| -> Params {
        set(&mut tables, theta);
        fitted_params(&tables.params, model)
    };
    let base = quantities(&params_at(&fit.theta))?;
    let mut grads = vec![vec![0.0; d]; base.len()];
    for j in 0..d {
        theta[j] = fit.theta[j] + H;
        let up = quantities(&params_at(&theta))?;
        theta[j] = fit.theta[j] - H;
        let down = quantities(&params_at(&theta))?;
        theta[j] = fit.theta[j];
        for (k, g) in grads.iter_mut().enumerate() {
            let (Some(u), Some(l)) = (up.get(k), down.get(k)) else {
                continue;
            };
            g[j] = (u.1 - l.1) / (2.0 * H);
        }
    }
    // A direction whose information is below the floor (or negative: not a maximum there) is
    // flat: a quantity with a visible component along it (more than 1% of its gradient's
    // length) is not determined by the log at all, whatever the log's size.
    let floor = FLAT * n;
    let se = grads
        .iter()
        .map(|g| {
            let norm = g.iter().map(|x| x * x).sum::<f64>().sqrt();
            let mut var = 0.0;
            for (v, l) in vectors.iter().zip(&values) {
                let along: f64 = v.iter().zip(g).map(|(a, b)| a * b).sum();
                if *l < floor {
                    if along.abs() > 0.01 * norm {
                        return f64::INFINITY;
                    }
                } else {
                    var += along * along / l;
                }
            }
            var.sqrt()
        })
        .collect();
    Ok((se, values.iter().filter(|l| **l < floor).count()))
}

/// The eigenvalues and unit eigenvectors (as rows) of a symmetric matrix, by cyclic Jacobi
/// rotations.
#[allow(clippy::needless_range_loop)]
fn jacobi_eigen(mut a: Vec<Vec<f64>>) -> (Vec<f64>, Vec<Vec<f64>>) {
    let n = a.len();
    let mut v: Vec<Vec<f64>> = (0..n)
        .map(|i| (0..n).map(|j| f64::from(u8::from(i == j))).collect())
        .collect();
    for _sweep in 0..100 {
        let off: f64 = (0..n)
            .flat_map(|i| (0..n).filter(move |j| *j != i).map(move |j| (i, j)))
            .map(|(i, j)| a[i][j] * a[i][j])
            .sum();
        let scale: f64 = (0..n).map(|i| a[i][i] * a[i][i]).sum::<f64>().max(1e-300);
        if off <= 1e-30 * scale {
            break;
        }
        for p in 0..n {
            for q in p + 1..n {
                if a[p][q].abs() < 1e-300 {
                    continue;
                }
                let theta = (a[q][q] - a[p][p]) / (2.0 * a[p][q]);
                let t = theta.signum() / (theta.abs() + (theta * theta + 1.0).sqrt());
                let t = if theta == 0.0 { 1.0 } else { t };
                let c = 1.0 / (t * t + 1.0).sqrt();
                let s = t * c;
                for k in 0..n {
                    let (akp, akq) = (a[k][p], a[k][q]);
                    a[k][p] = c * akp - s * akq;
                    a[k][q] = s * akp + c * akq;
                }
                for k in 0..n {
                    let (apk, aqk) = (a[p][k], a[q][k]);
                    a[p][k] = c * apk - s * aqk;
                    a[q][k] = s * apk + c * aqk;
                }
                for row in &mut v {
                    let (vp, vq) = (row[p], row[q]);
                    row[p] = c * vp - s * vq;
                    row[q] = s * vp + c * vq;
                }
            }
        }
    }
    let values = (0..n).map(|i| a[i][i]).collect();
    // Columns of v are the eigenvectors: return them as rows.
    let vectors = (0..n).map(|j| (0..n).map(|i| v[i][j]).collect()).collect();
    (values, vectors)
}

#[cfg(test)]
mod tests {
    use super::jacobi_eigen;

    #[test]
    fn jacobi_diagonalises_a_symmetric_matrix() {
        let a = vec![
            vec![4.0, 1.0, 0.5],
            vec![1.0, 3.0, 0.2],
            vec![0.5, 0.2, 1.0],
        ];
        let (values, vectors) = jacobi_eigen(a.clone());
        for (l, v) in values.iter().zip(&vectors) {
            for i in 0..3 {
                let av: f64 = (0..3).map(|j| a[i][j] * v[j]).sum();
                assert!((av - l * v[i]).abs() < 1e-10, "{av} vs {}", l * v[i]);
            }
            let norm: f64 = v.iter().map(|x| x * x).sum();
            assert!((norm - 1.0).abs() < 1e-12);
        }
        let trace: f64 = values.iter().sum();
        assert!((trace - 8.0).abs() < 1e-12);
    }
}
