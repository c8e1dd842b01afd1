//! The ward learned from its logs: 10,000 episodes logged under the robot's reflex in the true
//! ward, the flare never in them; the step SCM learned by the forward algorithm; what the log
//! identifies; and CAR / OAR planned with the learned model in the true ward, beside the same
//! planners with the true model. Then again with a survey that sees the flare in a share of
//! the episodes.
//!
//! Run with `cargo run --release --example ward_logs` (`-- --help` for the flags).

#[path = "../ward/model.rs"]
#[allow(dead_code)]
mod model;

mod compare;
mod learner;
mod report;

use std::time::Instant;

use cardespot::Result;
use cardespot::causal::CausalStep;
use cardespot::learn::episodes::{self, EpisodeLog, IdentifyConfig, LogConfig, LogFormat};
use cardespot::learn::tape::Var;
use cardespot::learn::{AdamConfig, MapConfig};
use cardespot::pomdp::{
    ExactUpdater, FinitePomdp, ParticleBelief, PlanInfo, Planner, Pomdp, SimConfig,
};
use clap::Parser;
use model::{Care, Patient, Reading, Ward, ward_problem};

/// Learning the ward from logs, then planning with what was learned.
#[derive(Parser, Debug, Clone)]
pub(crate) struct Args {
    /// Logged episodes.
    #[arg(long, default_value_t = 10_000)]
    episodes: u64,
    /// Fits from scattered starting points (the first from the priors' centre).
    #[arg(long, default_value_t = 8)]
    restarts: usize,
    /// Adam steps per fit.
    #[arg(long, default_value_t = 3_000)]
    steps: usize,
    /// Adam's learning rate.
    #[arg(long, default_value_t = 0.02)]
    lr: f64,
    /// The share of episodes the survey sees the flare in, for the second run.
    #[arg(long, default_value_t = 0.1)]
    survey: f64,
    /// Episodes per planner in the true ward.
    #[arg(long, default_value_t = 1_000)]
    runs: usize,
    /// Search trials per step.
    #[arg(long, default_value_t = 300)]
    trials: u64,
    /// The seed of the log.
    #[arg(long, default_value_t = 11)]
    seed: u64,
    /// Only log (with the survey's share), write the log, and fit once from the priors'
    /// centre, printing the CPU time and log-likelihood every 50 steps (for
    /// scripts/compare_pyro_episodes.sh).
    #[arg(long)]
    fit_only: bool,
}

fn main() -> Result<()> {
    let args = Args::parse();
    let w = Ward::new()?;
    let world = ward_problem(&w);
    if args.fit_only {
        let (log, path) = write_and_read(&world, args.survey, "compare", &args)?;
        println!("log {}", path.display());
        return compare::fit_only(&world, &log, &args);
    }
    let car = world.interventional().tabulate(Ward::states())?;
    let oar = world.observational().tabulate(Ward::states())?;
    println!(
        "The ward, learned from its logs: {} episodes logged in the true ward (actions, monitor \
         readings, rewards; the condition and the flare never logged), the step SCM learned by \
         the forward algorithm, {} fits of {} Adam steps (lr {}).",
        args.episodes, args.restarts, args.steps, args.lr
    );
    let truth = report::Truth::new(&w, &car, &oar, &args)?;
    for source in [
        Source::Reflex { share: 0.0 },
        Source::Reflex { share: args.survey },
        Source::Coin,
    ] {
        run(&w, &world, &car, source, &truth, &args)?;
    }
    Ok(())
}

/// Who chose the logged actions, and what else the log saw.
#[derive(Clone, Copy, Debug)]
enum Source {
    /// The robot's reflex (observational data), the flare seen by a survey in a share of the
    /// episodes.
    Reflex { share: f64 },
    /// A coin tossed every hour (a randomised trial: interventional data), the flare never
    /// seen.
    Coin,
}

/// A planner that tosses a coin every hour (the seed's bit): the randomised trial.
struct Coin;

impl<P: Pomdp> Planner<P> for Coin {
    fn plan(&mut self, _: &P, _: &ParticleBelief<P::State>, seed: u64) -> Result<PlanInfo> {
        Ok(PlanInfo::new(((seed >> 17) & 1) as usize))
    }
}

/// Logs, learns, identifies and plans with the episodes of `source`.
fn run<W>(
    w: &Ward,
    world: &impl CausalStep<State = Patient, Action = Care, Obs = Reading>,
    true_ward: &W,
    source: Source,
    truth: &report::Truth,
    args: &Args,
) -> Result<()>
where
    W: FinitePomdp<State = Patient, Obs = Reading>,
{
    println!(
        "\n== {} ==",
        match source {
            Source::Reflex { share: 0.0 } => "Under the reflex, the flare never logged".to_string(),
            Source::Reflex { share } => format!(
                "Under the reflex, the flare seen by a survey in {:.0}% of the episodes",
                share * 100.0
            ),
            Source::Coin =>
                "A randomised trial (the care chosen by a coin each hour), the flare never logged"
                    .to_string(),
        }
    );
    let t0 = Instant::now();
    let (log, path) = match source {
        Source::Reflex { share } => write_and_read(world, share, "episodes", args)?,
        Source::Coin => write_and_read_trial(world, true_ward, args)?,
    };
    let bytes = std::fs::metadata(&path).map(|m| m.len()).unwrap_or(0);
    println!(
        "Logged, wrote as JSON lines ({:.1} MB, {}) and read back {} episodes ({} steps) in \
         {:.2} s: {} distinct episodes, {} distinct steps.",
        bytes as f64 / 1e6,
        path.display(),
        log.len(),
        log.total_steps(),
        t0.elapsed().as_secs_f64(),
        log.distinct(),
        log.distinct_steps()
    );

    // Learn, from several starting points, and judge what the log identifies.
    let cfg = MapConfig::default()
        .steps(args.steps)
        .adam(AdamConfig::default().lr(args.lr))
        .seed(args.seed);
    let id_cfg = IdentifyConfig::default().restarts(args.restarts);
    let t2 = Instant::now();
    let id = episodes::identify(
        world,
        |s: &Patient| learner::ward_learner::<Var>(*s),
        &log,
        &cfg,
        &id_cfg,
        |p| report::quantities(w, p),
    )?;
    let t_fit = t2.elapsed();
    report::fits(&id, &log, t_fit, args);
    let at_truth: f64 = episodes::score_episodes(
        world,
        |s: &Patient| learner::ward_learner::<Var>(*s),
        &log,
        &report::true_params(w),
    )?
    .iter()
    .map(|(ll, n)| ll * *n as f64)
    .sum();
    println!(
        "  the true parameters' log-likelihood: {at_truth:.2} (the best fit's {:.2})",
        id.fits[id.best].log_likelihood
    );
    report::identification(&id);
    report::parameters(w, id.best_params());
    report::planning(w, id.best_params(), truth, args)?;
    Ok(())
}

/// Logs `args.episodes` episodes of the true ward with the flare seen in a share `share` of
/// them, writes them as JSON lines to target/ward_logs/`name`_`percent`.jsonl, and reads the
/// file back (streaming,
/// grouped as it reads).
fn write_and_read(
    world: &impl CausalStep<State = Patient, Action = Care, Obs = Reading>,
    share: f64,
    name: &str,
    args: &Args,
) -> Result<(EpisodeLog<Care, Reading>, std::path::PathBuf)> {
    let logging = LogConfig::default()
        .max_steps(model::WATCH as usize)
        .seen(vec!["flare".into()])
        .seen_share(share)
        .seed(args.seed);
    let format = LogFormat::of(world).column::<bool>("flare");
    let dir = std::path::Path::new("target/ward_logs");
    std::fs::create_dir_all(dir).map_err(|e| cardespot::Error::io("write", dir, e))?;
    let path = dir.join(format!("{name}_{:.0}.jsonl", share * 100.0));
    {
        let file =
            std::fs::File::create(&path).map_err(|e| cardespot::Error::io("write", &path, e))?;
        let mut out = std::io::BufWriter::new(file);
        for ep in episodes::log_episodes(world, args.episodes, &logging) {
            episodes::write_jsonl(&mut out, &format, &ep?)?;
        }
        std::io::Write::flush(&mut out).map_err(|e| cardespot::Error::io("write", &path, e))?;
    }
    let file = std::fs::File::open(&path).map_err(|e| cardespot::Error::io("read", &path, e))?;
    let log = episodes::read_jsonl(std::io::BufReader::new(file), &format)?;
    Ok((log, path))
}

/// Logs `args.episodes` episodes of a randomised trial in the true ward (a coin chooses the
/// care every hour: each action is do(A = a)), writes them as JSON lines to
/// target/ward_logs/trial.jsonl, and reads the file back.
fn write_and_read_trial<W: FinitePomdp<State = Patient, Obs = Reading>>(
    world: &impl CausalStep<State = Patient, Action = Care, Obs = Reading>,
    true_ward: &W,
    args: &Args,
) -> Result<(EpisodeLog<Care, Reading>, std::path::PathBuf)> {
    let format = LogFormat::of(world).column::<bool>("flare");
    let path = std::path::Path::new("target/ward_logs/trial.jsonl").to_path_buf();
    if let Some(dir) = path.parent() {
        std::fs::create_dir_all(dir).map_err(|e| cardespot::Error::io("write", dir, e))?;
    }
    {
        let file =
            std::fs::File::create(&path).map_err(|e| cardespot::Error::io("write", &path, e))?;
        let mut out = std::io::BufWriter::new(file);
        let sim = SimConfig::default().max_steps(model::WATCH as usize);
        for i in 0..args.episodes {
            let ep = episodes::log_planned_episode::<Care, _, _, _, _>(
                true_ward,
                true_ward,
                &mut Coin,
                &mut ExactUpdater::new(),
                cardespot::rng::derive_seed(args.seed, 0x5452_4941, i), // "TRIA"
                &sim,
            )?;
            episodes::write_jsonl(&mut out, &format, &ep)?;
        }
        std::io::Write::flush(&mut out).map_err(|e| cardespot::Error::io("write", &path, e))?;
    }
    let file = std::fs::File::open(&path).map_err(|e| cardespot::Error::io("read", &path, e))?;
    let log = episodes::read_jsonl(std::io::BufReader::new(file), &format)?;
    Ok((log, path))
}
