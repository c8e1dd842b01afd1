//! The MAP learner on the paper's 800,000 GridWorld records: data generation, grouping, and
//! learner steps with and without grouping identical records.
//!
//! Run with `cargo bench --bench learn`.

use std::hint::black_box;

use cardespot::learn::tape::Var;
use cardespot::learn::{Grouped, MapConfig, fit_map};
use cardespot::models::gridworld::Grid;
use cardespot::models::gridworld::learning::{generate, grid_learner};
use criterion::{Criterion, criterion_group, criterion_main};

fn bench(c: &mut Criterion) {
    let world = Grid::paper();
    let mut g = c.benchmark_group("gridworld_learning");
    g.sample_size(10);
    g.bench_function("generate_800k_records", |b| {
        b.iter(|| black_box(generate(&world, 800_000, 0.5, 1).unwrap()));
    });
    let data = generate(&world, 800_000, 0.5, 1).unwrap();
    g.bench_function("group_800k_records", |b| b.iter(|| black_box(data.group())));
    let grouped = data.group();
    let model = grid_learner::<Var>(&world, 0.5);
    let steps = |n| MapConfig::default().steps(n);
    g.bench_function("learner_step_grouped", |b| {
        b.iter(|| black_box(fit_map(&model, &grouped, &steps(1)).unwrap()));
    });
    g.bench_function("learner_5001_steps_grouped", |b| {
        b.iter(|| black_box(fit_map(&model, &grouped, &steps(5_001)).unwrap()));
    });
    // Without grouping every record is its own term: one step runs the model 800,000 times.
    let ungrouped = Grouped::ungrouped(&data);
    g.bench_function("learner_step_ungrouped", |b| {
        b.iter(|| black_box(fit_map(&model, &ungrouped, &steps(1)).unwrap()));
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
