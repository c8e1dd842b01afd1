//! Inference on the GridWorld step at (0,2): one exact query, one 5,000-particle importance
//! query (and one of a model of four bare draws, the cost of a site apart from a model's own
//! code), and the memoisation sweep the paper does before planning (every cell × every action
//! × both semantics, 5,000 particles each); and one trace of a model with 100,000 indexed sites
//! (the duplicate-address check is linear in the sites of a run).
//!
//! Run with `cargo bench --bench inference`.

use std::hint::black_box;

use cardespot::causal::{CausalStep, Inference};
use cardespot::infer::{ImportanceOptions, Record, importance_with};
use cardespot::models::gridworld::{Action, Grid, Pos, grid_problem, grid_step};
use cardespot::prelude::*;
use criterion::{Criterion, Throughput, criterion_group, criterion_main};

const PARTICLES: usize = 5_000;

/// Four draws, no loop: the cost of a site under the sampler, apart from any model's own code.
#[model]
fn four_draws(d: &Categorical<usize>) -> usize {
    let a = sample!(d);
    let b = sample!(d);
    let c = sample!(d);
    let e = sample!(d);
    a + b + c + e
}

/// `n` indexed coin flips: one run records `n` sites.
#[model]
fn many_coins(n: usize) -> usize {
    let mut heads = 0;
    for i in 0..n {
        let x = sample!([i] => Bernoulli::new(0.5)?);
        heads += usize::from(x);
    }
    heads
}

fn opts(seed: u64) -> ImportanceOptions {
    ImportanceOptions::default()
        .particles(PARTICLES)
        .seed(seed)
        .record(Record::Nothing)
}

fn sweep(world: &Grid) -> f64 {
    let mut acc = 0.0;
    let mut seed = 0;
    for y in 0..world.height() {
        for x in 0..world.width() {
            let s = Pos::new(x, y);
            for a in Action::ALL {
                seed += 1;
                let m = grid_step(world, s).intervene(values! { a => a });
                acc += importance_with(&m, opts(seed))
                    .unwrap()
                    .distribution()
                    .len() as f64;
                let m = grid_step(world, s).condition(values! { a => a });
                acc += importance_with(&m, opts(seed))
                    .unwrap()
                    .distribution()
                    .len() as f64;
            }
        }
    }
    acc
}

fn bench(c: &mut Criterion) {
    let world = Grid::paper();
    let s = Pos::new(0, 2);
    let doing = grid_step(&world, s).intervene(values! { a => Action::Up });
    let seeing = grid_step(&world, s).condition(values! { a => Action::Up });

    let mut g = c.benchmark_group("gridworld_step_0_2");
    g.bench_function("enumerate_do_up", |b| {
        b.iter(|| black_box(doing.enumerate().unwrap().marginal("delta").unwrap()));
    });
    g.bench_function("enumerate_see_up", |b| {
        b.iter(|| black_box(seeing.enumerate().unwrap().marginal("delta").unwrap()));
    });
    g.throughput(Throughput::Elements(PARTICLES as u64));
    g.bench_function("importance_5000_do_up", |b| {
        b.iter(|| black_box(importance_with(&doing, opts(7)).unwrap().distribution()));
    });
    g.bench_function("importance_5000_see_up", |b| {
        b.iter(|| black_box(importance_with(&seeing, opts(7)).unwrap().distribution()));
    });
    let d = Categorical::<usize>::new(&[0.9, 0.1]).unwrap();
    let four = four_draws(&d);
    g.bench_function("importance_5000_four_draws", |b| {
        b.iter(|| black_box(importance_with(&four, opts(7)).unwrap().len()));
    });
    let only_delta = (opts(7)).record(Record::Only(vec!["delta".into()]));
    g.bench_function("importance_5000_see_up_marginal_delta", |b| {
        b.iter(|| {
            let p = importance_with(&seeing, only_delta.clone()).unwrap();
            black_box(p.marginal("delta").unwrap())
        });
    });
    g.bench_function("importance_5000_see_up_marginal_delta_recording_all", |b| {
        b.iter(|| {
            black_box(
                seeing
                    .importance(PARTICLES, 7)
                    .unwrap()
                    .marginal("delta")
                    .unwrap(),
            )
        });
    });
    g.finish();

    let mut g = c.benchmark_group("memoisation_sweep");
    g.sample_size(20);
    g.throughput(Throughput::Elements(96 * PARTICLES as u64));
    g.bench_function("96_queries_x_5000_particles", |b| {
        b.iter(|| black_box(sweep(&world)));
    });
    // The same memoisation through the causal bridge (its 10 free cells × 4 actions, both
    // semantics), as a planner builds it.
    let problem = grid_problem(&world, |s: &Pos| grid_step(&world, *s));
    let inference = Inference::Importance {
        particles: PARTICLES,
        seed: 3,
    };
    g.throughput(Throughput::Elements(80 * PARTICLES as u64));
    g.bench_function("causal_pomdp_tables_both_semantics_5000_particles", |b| {
        b.iter(|| {
            black_box(
                problem
                    .interventional()
                    .tabulate_with(world.cells(), inference)
                    .unwrap(),
            );
            black_box(
                problem
                    .observational()
                    .tabulate_with(world.cells(), inference)
                    .unwrap(),
            );
        });
    });
    g.finish();

    let mut g = c.benchmark_group("long_runs");
    g.sample_size(20);
    let coins = many_coins(100_000);
    g.throughput(Throughput::Elements(100_000));
    g.bench_function("trace_100000_indexed_sites", |b| {
        b.iter(|| black_box(coins.trace(7).unwrap().1.len()));
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
