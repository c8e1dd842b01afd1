//! The causal bridge's steps: a sampled interventional step of the windy crossing (the SCM run
//! under `do(A = a)` through the bridge's handlers) against a hand-written step of the same
//! dynamics drawing the same random numbers; the sampled observational step (rejection
//! sampling); and a tabulated step (one draw from a memoised row).
//!
//! Run with `cargo bench --bench causal`.

#[path = "../examples/crossing/model.rs"]
#[allow(dead_code)]
mod crossing;

use std::hint::black_box;

use cardespot::causal::CausalStep;
use cardespot::dist::Distribution;
use cardespot::models::gridworld::{Grid, Pos, grid_problem, grid_step};
use cardespot::pomdp::{Pomdp, Step};
use cardespot::rng::{Stream, stream};
use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use crossing::{Cell, Crossing, Move, Robot, crossing_problem};

const MOVES: [Move; 4] = [Move::East, Move::North, Move::South, Move::West];

/// The crossing's step written by hand: the same distributions, drawn in the SCM's order (the
/// gust, the motion noise, the GPS; the action is set, so the reflex is not drawn). Inlined
/// into the loop like the bridge's step is, so both are compiled alike; both loops keep the
/// whole step (`black_box`), so neither can skip computing what the other computes.
#[inline(always)]
fn hand_step(c: &Crossing, s: &Robot, a: Move, rng: &mut Stream) -> Step<Robot, Cell> {
    let gust = c.gust_given(s.gust).sample(rng);
    let dx = c.noise().sample(rng);
    let dy = c.noise().sample(rng);
    let next = c.moved(*s, a, gust, dx, dy);
    let obs = c.gps(&next).sample(rng);
    Step {
        next,
        reward: Crossing::reward(&next),
        obs,
        terminal: Crossing::ends(&next),
    }
}

fn bench(c: &mut Criterion) {
    let world = Crossing::new().unwrap();
    let problem = crossing_problem(&world, 1);
    let car = problem.interventional().sampled().unwrap();
    let oar = problem.observational().sampled().unwrap();
    let states: Vec<Robot> = (0..64)
        .map(|i| Robot {
            x: (i % 8) as f64 * 0.5,
            y: (i / 8) as f64 * 0.4 - 1.0,
            gust: i % 5 == 0,
        })
        .collect();
    // The two agree draw for draw.
    for (i, s) in states.iter().enumerate() {
        let a = i % 4;
        let x = car.step(s, a, &mut stream(1, i as u64, 0)).unwrap();
        let y = hand_step(&world, s, MOVES[a], &mut stream(1, i as u64, 0));
        assert_eq!(
            x, y,
            "the bridge's step and the hand-written one differ at {s:?}"
        );
    }
    let mut g = c.benchmark_group("crossing_step");
    g.throughput(Throughput::Elements(states.len() as u64));
    g.bench_function("hand_written", |b| {
        let mut k = 0u64;
        b.iter(|| {
            k += 1;
            let mut acc = 0.0;
            for (i, s) in states.iter().enumerate() {
                let mut rng = stream(k, i as u64, 0);
                acc += black_box(hand_step(&world, s, MOVES[i % 4], &mut rng)).reward;
            }
            black_box(acc)
        });
    });
    g.bench_function("sampled_interventional", |b| {
        let mut k = 0u64;
        b.iter(|| {
            k += 1;
            let mut acc = 0.0;
            for (i, s) in states.iter().enumerate() {
                let mut rng = stream(k, i as u64, 0);
                acc += black_box(car.step(s, i % 4, &mut rng).unwrap()).reward;
            }
            black_box(acc)
        });
    });
    g.bench_function("sampled_observational_rejection", |b| {
        let mut k = 0u64;
        b.iter(|| {
            k += 1;
            let mut acc = 0.0;
            for (i, s) in states.iter().enumerate() {
                let mut rng = stream(k, i as u64, 0);
                acc += black_box(oar.step(s, i % 4, &mut rng).unwrap()).reward;
            }
            black_box(acc)
        });
    });
    g.finish();

    let grid = Grid::paper();
    let car = grid_problem(&grid, |s: &Pos| grid_step(&grid, *s))
        .interventional()
        .tabulate(grid.cells())
        .unwrap();
    let cells: Vec<Pos> = grid.cells().collect();
    let mut g = c.benchmark_group("gridworld_step");
    g.throughput(Throughput::Elements(cells.len() as u64 * 4));
    g.bench_function("tabulated_interventional", |b| {
        let mut k = 0u64;
        b.iter(|| {
            k += 1;
            let mut acc = 0.0;
            for (i, s) in cells.iter().enumerate() {
                for a in 0..4 {
                    let mut rng = stream(k, i as u64, a);
                    acc += black_box(car.step(s, a as usize, &mut rng).unwrap()).reward;
                }
            }
            black_box(acc)
        });
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
