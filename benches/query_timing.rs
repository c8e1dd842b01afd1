//! The two 5,000-particle GridWorld queries of `cargo bench --bench inference`
//! (`importance_5000_do_up`, `importance_5000_see_up`: the distribution of the next cell from
//! (0,2) under do(a = UP) and given a = UP, with standard errors), timed in batches the way
//! `scripts/pyro_gridworld.py` times the same queries in Pyro, so that
//! `scripts/compare_pyro.sh` compares like with like: the same batches, the same statistic.
//!
//! ```text
//! cargo bench --bench query_timing -- [BATCHES] [QUERIES_PER_BATCH]
//! ```
//!
//! Prints a check of both queries against the exact answers (P(goal | do(UP)) = 0.73,
//! P(goal | UP) = 0.2119, within 4 standard errors), then one line per query kind:
//! `ours <kind> <median ms per query> <min> <max>` over the batches, after a warm-up batch.
//!
//! `query_timing --only do|see N` runs N queries of one kind and prints nothing: for counting
//! instructions, which repeat whatever else the machine does, where times do not. Per particle,
//! the difference of two counts over the difference of their particles (`BIN` is the binary
//! `cargo bench --bench query_timing --no-run` names):
//!
//! ```text
//! valgrind --tool=callgrind --callgrind-out-file=/dev/null $BIN --only see 11
//! valgrind --tool=callgrind --callgrind-out-file=/dev/null $BIN --only see 1
//! # (first total − second total) / 50,000
//! ```

use std::hint::black_box;
use std::process::ExitCode;
use std::time::Instant;

use cardespot::effects::Model;
use cardespot::infer::{ImportanceOptions, Record, importance_with};
use cardespot::models::gridworld::{Action, Grid, Pos, grid_step};
use cardespot::prelude::*;

const PARTICLES: usize = 5_000;

/// The bench's options: 5,000 particles, seed 7, nothing recorded but outputs and weights.
fn options() -> ImportanceOptions {
    ImportanceOptions::default()
        .particles(PARTICLES)
        .seed(7)
        .record(Record::Nothing)
}

/// One query: the weighted distribution of the next cell, with standard errors.
fn query(model: &impl Model<f64, Output = Pos>) -> cardespot::Result<Vec<(Pos, f64, f64)>> {
    Ok(importance_with(model, options())?.distribution())
}

/// Milliseconds per query over each of `batches` batches of `queries` queries.
fn time_batches(
    model: &impl Model<f64, Output = Pos>,
    batches: usize,
    queries: usize,
) -> cardespot::Result<Vec<f64>> {
    let mut ms = Vec::with_capacity(batches);
    for _ in 0..batches {
        let start = Instant::now();
        for _ in 0..queries {
            black_box(query(model)?);
        }
        ms.push(start.elapsed().as_secs_f64() * 1e3 / queries as f64);
    }
    Ok(ms)
}

/// What the command line asks for.
enum Mode {
    /// `BATCHES QUERIES_PER_BATCH`: the check, then the timed batches.
    Timed { batches: usize, queries: usize },
    /// `--only do|see N`: N queries of one kind, nothing printed.
    Only { see: bool, n: usize },
}

/// The mode, or what is wrong with the arguments.
fn mode(args: &[String]) -> Result<Mode, String> {
    let number = |a: Option<&String>, default: Option<usize>| match (a, default) {
        (None, Some(d)) => Ok(d),
        (None, None) => Err("expected a query count".to_string()),
        (Some(s), _) => s
            .parse::<usize>()
            .ok()
            .filter(|&n| n > 0)
            .ok_or_else(|| format!("expected a positive whole number, got `{s}`")),
    };
    if args.first().map(String::as_str) == Some("--only") {
        let see = match args.get(1).map(String::as_str) {
            Some("do") => false,
            Some("see") => true,
            other => return Err(format!("--only takes do or see, got {other:?}")),
        };
        return Ok(Mode::Only {
            see,
            n: number(args.get(2), None)?,
        });
    }
    Ok(Mode::Timed {
        batches: number(args.first(), Some(5))?,
        queries: number(args.get(1), Some(200))?,
    })
}

fn main() -> ExitCode {
    // `cargo bench` adds `--bench`; nothing else here takes it.
    let args: Vec<String> = std::env::args()
        .skip(1)
        .filter(|a| a != "--bench")
        .collect();
    let mode = match mode(&args) {
        Ok(m) => m,
        Err(e) => {
            eprintln!("query_timing [BATCHES] [QUERIES_PER_BATCH] | --only do|see N: {e}");
            return ExitCode::FAILURE;
        }
    };
    match run(mode) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("query_timing: {e}");
            ExitCode::FAILURE
        }
    }
}

/// A warm-up batch of a quarter of the queries, as the Pyro script does, then the batches.
fn timed(
    model: &impl Model<f64, Output = Pos>,
    batches: usize,
    queries: usize,
) -> cardespot::Result<Vec<f64>> {
    time_batches(model, 1, (queries / 4).max(1))?;
    time_batches(model, batches, queries)
}

fn run(mode: Mode) -> cardespot::Result<()> {
    let world = Grid::paper();
    let s = Pos::new(0, 2);
    let doing = grid_step(&world, s).intervene(values! { a => Action::Up });
    let seeing = grid_step(&world, s).condition(values! { a => Action::Up });
    let (batches, queries) = match mode {
        Mode::Only { see, n } => {
            for _ in 0..n {
                if see {
                    black_box(query(&seeing)?);
                } else {
                    black_box(query(&doing)?);
                }
            }
            return Ok(());
        }
        Mode::Timed { batches, queries } => (batches, queries),
    };
    let goal = world.goal();
    for (name, exact, dist) in [
        ("do", 0.73, query(&doing)?),
        ("see", 0.0445 / 0.21, query(&seeing)?),
    ] {
        let (p, se) = dist
            .iter()
            .find(|(o, _, _)| *o == goal)
            .map_or((0.0, 0.0), |&(_, p, se)| (p, se));
        if (p - exact).abs() > 4.0 * se {
            return Err(cardespot::Error::InvalidQuery(format!(
                "{name}: P(goal) = {p:.4} ± {se:.4}, exact {exact:.4}: not the same query"
            )));
        }
        println!("check {name} P(goal) {p:.4} se {se:.4} exact {exact:.4}");
    }
    let do_ms = timed(&doing, batches, queries)?;
    let see_ms = timed(&seeing, batches, queries)?;
    for (name, ms) in [("do", do_ms), ("see", see_ms)] {
        let (median, min, max) = summary(ms);
        println!("ours {name} {median:.4} {min:.4} {max:.4}");
    }
    Ok(())
}

/// (median, min, max); the median of an even count is the mean of the middle two, as Python's
/// `statistics.median` takes it.
fn summary(mut ms: Vec<f64>) -> (f64, f64, f64) {
    ms.sort_by(f64::total_cmp);
    let n = ms.len();
    let median = if n % 2 == 1 {
        ms[n / 2]
    } else {
        (ms[n / 2 - 1] + ms[n / 2]) / 2.0
    };
    (median, ms[0], ms[n - 1])
}
