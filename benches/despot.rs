//! AR-DESPOT throughput with the C++ examples' default bounds and settings (K = 500, D = 90,
//! ξ = 0.95; Tag: MODE-MDP lower bound, shortest-path upper bound, λ = 0.01; LaserTag: SHR
//! rollouts, shortest-path upper bound, λ = 0.01; RockSample(7, 8): EAST lower bound, MDP upper
//! bound, λ = 0).
//!
//! - `search/*`: one search of a fixed number of trials; criterion's throughput line is
//!   **trials per second** of the (single-threaded) search.
//! - `step/*`: the model's determinised step with a fresh scenario stream per call, as the
//!   planner calls it; the throughput line is **simulated steps per second**.
//!
//! ```sh
//! cargo bench --bench despot
//! ```

use std::hint::black_box;
use std::time::Duration;

use cardespot::models::rocksample::{RockSample, RockSampleEastBound};
use cardespot::models::tag::{LaserTag, Tag, TagState};
use cardespot::planner::{Budget, Despot, DespotConfig, MdpUpperBound};
use cardespot::pomdp::{ParticleBelief, Pomdp};
use cardespot::rng::stream;
use criterion::{Criterion, Throughput, criterion_group, criterion_main};

const TRIALS: u64 = 50;

fn config(lambda: f64) -> DespotConfig {
    DespotConfig::default()
        .lambda(lambda)
        .budget(Budget::Trials(TRIALS))
        .epsilon0(0.0)
}

fn search(c: &mut Criterion) {
    let mut g = c.benchmark_group("search");
    g.sample_size(10)
        .measurement_time(Duration::from_secs(8))
        .warm_up_time(Duration::from_secs(1));
    g.throughput(Throughput::Elements(TRIALS));

    let tag = Tag::new();
    let cfg = config(0.01);
    let b = tag.bounds().unwrap();
    let mut planner = Despot::new(cfg, b.lower.clone(), b.upper.clone()).unwrap();
    // The belief after the first observation: the robot's cell is known (cell 10), the
    // opponent anywhere else — the typical belief of an episode's first steps.
    let belief = ParticleBelief::from_weighted(
        (0..29u8)
            .filter(|&o| o != 10)
            .map(|opp| (TagState { rob: 10, opp }, 1.0))
            .collect(),
    )
    .unwrap();
    let mut seed = 0;
    g.bench_function("tag", |bch| {
        bch.iter(|| {
            seed += 1;
            black_box(planner.search(&tag, &belief, seed).unwrap())
        });
    });

    // LaserTag at its initial belief: both positions uniform.
    let lt = LaserTag::new();
    let b = lt.bounds().unwrap();
    let mut planner = Despot::new(cfg, b.lower.clone(), b.upper.clone()).unwrap();
    let belief = ParticleBelief::from_weighted(lt.initial_belief()).unwrap();
    g.bench_function("laser_tag", |bch| {
        bch.iter(|| {
            seed += 1;
            black_box(planner.search(&lt, &belief, seed).unwrap())
        });
    });

    let rs = RockSample::new(7, 8).unwrap();
    let cfg = config(0.0);
    let upper = MdpUpperBound::new(&rs).unwrap();
    let mut planner = Despot::new(cfg, RockSampleEastBound, upper).unwrap();
    let belief = ParticleBelief::from_weighted(rs.initial_belief()).unwrap();
    g.bench_function("rocksample_7_8", |bch| {
        bch.iter(|| {
            seed += 1;
            black_box(planner.search(&rs, &belief, seed).unwrap())
        });
    });
    g.finish();
}

fn step(c: &mut Criterion) {
    const N: u64 = 10_000;
    let mut g = c.benchmark_group("step");
    g.sample_size(20)
        .measurement_time(Duration::from_secs(3))
        .warm_up_time(Duration::from_secs(1));
    g.throughput(Throughput::Elements(N));
    let tag = Tag::new();
    let states: Vec<TagState> = tag.initial_belief().into_iter().map(|p| p.0).collect();
    g.bench_function("tag", |bch| {
        bch.iter(|| {
            let mut acc = 0.0;
            for i in 0..N {
                let s = &states[(i as usize * 7) % states.len()];
                // The whole step kept (`black_box`), not only its reward: Tag's reward does
                // not depend on the opponent's move, which could then be optimised away.
                let out = black_box(tag.step(s, (i % 5) as usize, &mut stream(1, i, 3)).unwrap());
                acc += out.reward;
            }
            black_box(acc)
        });
    });
    let lt = LaserTag::new();
    let states: Vec<TagState> = lt.initial_belief().into_iter().map(|p| p.0).collect();
    g.bench_function("laser_tag", |bch| {
        bch.iter(|| {
            let mut acc = 0.0;
            for i in 0..N {
                let s = &states[(i as usize * 7) % states.len()];
                // The whole step kept (`black_box`), as for Tag.
                let out = black_box(lt.step(s, (i % 5) as usize, &mut stream(1, i, 3)).unwrap());
                acc += out.reward;
            }
            black_box(acc)
        });
    });
    let rs = RockSample::new(7, 8).unwrap();
    let states: Vec<_> = rs.initial_belief().into_iter().map(|p| p.0).collect();
    g.bench_function("rocksample_7_8", |bch| {
        bch.iter(|| {
            let mut acc = 0.0;
            for i in 0..N {
                let s = &states[i as usize % states.len()];
                // The whole step kept (`black_box`), as for Tag.
                let out = black_box(rs.step(s, (i % 13) as usize, &mut stream(1, i, 3)).unwrap());
                acc += out.reward;
            }
            black_box(acc)
        });
    });
    g.finish();
}

criterion_group!(benches, search, step);
criterion_main!(benches);
