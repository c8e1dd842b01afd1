//! The ward's step SCM with its dynamics unknown: the same sites and causal structure as the
//! true `ward_step`, every probability a parameter under a uniform prior.

use cardespot::causal::{CausalProblem, CausalStep};
use cardespot::learn::{Params, WithParams};
use cardespot::prelude::*;

use crate::model::{Care, Condition, Patient, Reading, Ward};

/// The ward's hour with unknown dynamics: P(flare | last hour's flare), the reflex
/// P(treat | flare), P(condition′ | condition, care, flare) and P(alarm | condition′, flare).
#[model]
pub(crate) fn ward_learner<R: Real>(s: Patient) -> Patient {
    let flat = || Beta::with_params(R::from_f64(1.0), R::from_f64(1.0));
    let p_flare = param!("p_flare"[usize::from(s.flare)] => prior = flat()?);
    let flare = sample!(Bernoulli::with_prob(p_flare)?);
    let p_treat = param!("p_treat"[usize::from(flare)] => prior = flat()?);
    let a = sample!(Categorical::<Care, R>::with_probs(&[
        R::one() - p_treat,
        p_treat
    ])?);
    let from = usize::from(s.condition == Condition::Unstable);
    let row = param!(
        "p_next"[from, a as usize, usize::from(flare)] => prior = Dirichlet::<R>::symmetric(4, 1.0)?
    );
    let condition = sample!(Categorical::<Condition, R>::with_probs(row.as_slice())?);
    // The monitor reads a stable patient apart from every other condition, as the truth does.
    let sick = usize::from(condition != Condition::Stable);
    let p_alarm = param!("p_alarm"[sick, usize::from(flare)] => prior = flat()?);
    let z = sample!(Categorical::<Reading, R>::with_probs(&[
        R::one() - p_alarm,
        p_alarm
    ])?);
    Patient {
        hour: s.hour + 1,
        condition,
        flare,
    }
}

/// The ward's problem with the learned dynamics: everything but the step is the true
/// problem's (the same sites, reward, watch and admission).
pub(crate) fn learned_problem<'a>(
    w: &'a Ward,
    params: &'a Params,
) -> impl CausalStep<State = Patient, Action = Care, Obs = Reading> + 'a {
    CausalProblem::new(move |s: &Patient| {
        WithParams::new(ward_learner::<f64>(*s), params).expect("checked by `check`")
    })
    .action::<Care>("a")
    .observation::<Reading>("z")
    .reward(move |_: &Patient, a: Care, next: &Patient| w.reward(a, next))
    .terminal(Ward::ends)
    .initial_belief(crate::model::admission())
    .discount(0.95)
    .reward_range(-32.0, 19.0)
}

/// Checks that `params` fit the learner (so that `learned_problem` cannot fail later).
pub(crate) fn check(params: &Params) -> Result<()> {
    WithParams::new(
        ward_learner::<f64>(Patient {
            hour: 0,
            condition: Condition::Stable,
            flare: false,
        }),
        params,
    )
    .map(|_| ())
}

/// The true values of the learner's parameters, read from the true ward; with `swap`, the
/// flare's two labels exchanged (the relabelling a log without flares may prefer).
pub(crate) fn truth(w: &Ward, swap: bool) -> Vec<(String, Vec<f64>)> {
    let f = |x: bool| x != swap;
    let mut out = Vec::new();
    for before in [false, true] {
        let p = w.flare_given(f(before)).probs()[1];
        out.push((
            format!("p_flare[{}]", usize::from(before)),
            vec![if swap { 1.0 - p } else { p }],
        ));
    }
    for flare in [false, true] {
        out.push((
            format!("p_treat[{}]", usize::from(flare)),
            vec![w.reflex(f(flare)).probs()[1]],
        ));
    }
    for (i, c) in [Condition::Stable, Condition::Unstable]
        .into_iter()
        .enumerate()
    {
        for a in [Care::Wait, Care::Treat] {
            for flare in [false, true] {
                out.push((
                    format!("p_next[{i},{},{}]", a as usize, usize::from(flare)),
                    w.progress(c, a, f(flare)).probs().to_vec(),
                ));
            }
        }
    }
    for (i, c) in [Condition::Stable, Condition::Unstable]
        .into_iter()
        .enumerate()
    {
        for flare in [false, true] {
            out.push((
                format!("p_alarm[{i},{}]", usize::from(flare)),
                vec![w.monitor(c, f(flare)).probs()[1]],
            ));
        }
    }
    out
}
