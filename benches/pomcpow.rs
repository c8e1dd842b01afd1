//! POMCPOW throughput on a continuous-observation benchmark: one search of 10,000 simulations
//! on Light Dark at its initial belief (positions uniform on −30..=30), at the POMCPOW paper's
//! settings (c = 90, k = 5, α = 1/15, fully observed leaf values, depth 20). Criterion's
//! throughput line is **simulations per second** of the (single-threaded) search.
//!
//! ```sh
//! cargo bench --bench pomcpow
//! ```

use std::hint::black_box;
use std::time::Duration;

use cardespot::models::light_dark::LightDark;
use cardespot::planner::{Budget, Exploration, LeafValue, Pomcpow, PomcpowConfig, Widening};
use cardespot::pomdp::{ParticleBelief, Pomdp};
use criterion::{Criterion, Throughput, criterion_group, criterion_main};

const SIMULATIONS: u64 = 10_000;

fn search(c: &mut Criterion) {
    let mut g = c.benchmark_group("pomcpow");
    g.sample_size(10)
        .measurement_time(Duration::from_secs(8))
        .warm_up_time(Duration::from_secs(1));
    g.throughput(Throughput::Elements(SIMULATIONS));
    let model = LightDark::default();
    let config = PomcpowConfig::default()
        .budget(Budget::Trials(SIMULATIONS))
        .depth(20)
        .exploration(Exploration::Fixed(90.0))
        .observation_widening(Widening::new(5.0, 1.0 / 15.0))
        .merge_equal_observations(false)
        .leaf_value(LeafValue::FullyObserved);
    let mut planner = Pomcpow::for_model(&model, config).unwrap();
    let belief = ParticleBelief::from_weighted(model.initial_belief()).unwrap();
    let mut seed = 0;
    g.bench_function("light_dark", |bch| {
        bch.iter(|| {
            seed += 1;
            black_box(planner.search(&model, &belief, seed).unwrap())
        });
    });
    g.finish();
}

criterion_group!(benches, search);
criterion_main!(benches);
