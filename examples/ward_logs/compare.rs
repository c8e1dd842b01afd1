//! `--fit-only`: one fit from the priors' centre on one log, timed step by step in process CPU
//! time, printed as scripts/compare_pyro_episodes.sh reads it beside Pyro's.

use std::sync::Mutex;

use cardespot::Result;
use cardespot::causal::CausalStep;
use cardespot::learn::episodes::{self, EpisodeLog};
use cardespot::learn::tape::Var;
use cardespot::learn::{AdamConfig, MapConfig};
use cardespot::progress::Progress;

use crate::Args;
use crate::learner::ward_learner;
use crate::model::{Care, Patient, Reading};

/// This process's CPU time (user and system) in seconds, from /proc (Linux; 0 elsewhere).
fn cpu_seconds() -> f64 {
    let Ok(stat) = std::fs::read_to_string("/proc/self/stat") else {
        return 0.0;
    };
    // The fields after the command name (which may hold spaces) start after its ')'.
    let rest = stat.rsplit_once(')').map_or("", |(_, r)| r);
    let f: Vec<&str> = rest.split_whitespace().collect();
    let ticks = |i: usize| f.get(i).and_then(|x| x.parse::<f64>().ok()).unwrap_or(0.0);
    // utime and stime are fields 14 and 15 of the line, 12 and 13 after the name.
    (ticks(11) + ticks(12)) / 100.0
}

/// The CPU time at each reported step.
struct Clock {
    start: f64,
    steps: Mutex<(u64, Vec<(u64, f64)>)>,
}

impl Progress for Clock {
    fn advance(&self, n: u64, _note: &str) {
        let mut s = self.steps.lock().expect("one thread");
        s.0 += n;
        let at = s.0;
        s.1.push((at, cpu_seconds() - self.start));
    }
}

/// Fits `log` once and prints the trajectory and the parameters.
pub(crate) fn fit_only(
    world: &impl CausalStep<State = Patient, Action = Care, Obs = Reading>,
    log: &EpisodeLog<Care, Reading>,
    args: &Args,
) -> Result<()> {
    let cfg = MapConfig::default()
        .steps(args.steps)
        .adam(AdamConfig::default().lr(args.lr));
    let clock = Clock {
        start: cpu_seconds(),
        steps: Mutex::new((0, Vec::new())),
    };
    let fit = episodes::fit_episodes_with_progress(
        world,
        |s: &Patient| ward_learner::<Var>(*s),
        log,
        &cfg,
        &clock,
    )?;
    let total = cpu_seconds() - clock.start;
    let times = clock.steps.into_inner().expect("one thread").1;
    for (step, t) in times {
        let step = step as usize;
        let ll = fit
            .log_likelihoods
            .get(step)
            .copied()
            .unwrap_or(fit.log_likelihood);
        println!("ours {step} {t:.4} {ll:.4}");
    }
    println!("ours {} {total:.4} {:.4}", args.steps, fit.log_likelihood);
    for p in &fit.params.params {
        let v: Vec<String> = p.value.iter().map(|x| format!("{x:.4}")).collect();
        println!("param {} {}", p.site, v.join(" "));
    }
    Ok(())
}
