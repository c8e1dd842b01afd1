//! A model run under a handler stack allocates nothing, nor does a DESPOT search once its arenas
//! have grown: counted with a global allocator.

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

use cardespot::effects::handlers::TraceHandler;
use cardespot::effects::{Enumerator, Model, Sampler, Trace};
use cardespot::models::gridworld::{Action, Grid, Pos, grid_step};
use cardespot::prelude::*;
use cardespot::rng::Stream;
use rand::SeedableRng;

struct Counting;

thread_local! {
    // Counted per thread, so the test harness's own threads do not disturb the count.
    static ALLOCS: Cell<usize> = const { Cell::new(0) };
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        let _ = ALLOCS.try_with(|c| c.set(c.get() + 1));
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

fn allocations(f: impl FnOnce()) -> usize {
    let before = ALLOCS.with(Cell::get);
    f();
    ALLOCS.with(Cell::get) - before
}

#[test]
fn model_runs_under_handler_stacks_do_not_allocate() {
    let world = Grid::paper();
    let step = grid_step(&world, Pos::new(0, 2));
    let seeing = step.condition(values! { a => Action::Up });
    let doing = step.intervene(values! { a => Action::Up });
    let both = step
        .intervene(values! { a => Action::Up })
        .condition(values! { a => Action::Left })
        .block(&["drift"])
        .scale(0.5);
    let mut sampler = Sampler::<Stream, f64>::new(Stream::seed_from_u64(1), true);
    let mut trace = Trace::with_capacity(8);

    // Warm up once (lazy statics, if any), then count.
    let _ = seeing.run(&mut sampler);
    let n = allocations(|| {
        for _ in 0..10_000 {
            sampler.reset();
            let _ = std::hint::black_box(seeing.run(&mut sampler));
            sampler.reset();
            let _ = std::hint::black_box(doing.run(&mut sampler));
            sampler.reset();
            let _ = std::hint::black_box(both.run(&mut sampler));
        }
    });
    assert_eq!(n, 0, "sampling runs allocated {n} times");

    let n = allocations(|| {
        let mut e = Enumerator::<f64>::new();
        loop {
            e.reset();
            let _ = std::hint::black_box(doing.run(&mut e));
            if !e.advance() {
                break;
            }
        }
    });
    assert_eq!(n, 0, "enumeration runs allocated {n} times");

    let n = allocations(|| {
        for _ in 0..1_000 {
            trace.clear();
            sampler.reset();
            let mut h = TraceHandler::new(&mut trace, &mut sampler);
            let _ = std::hint::black_box(doing.run(&mut h));
        }
    });
    assert_eq!(n, 0, "traced runs allocated {n} times");
}

#[test]
fn a_despot_search_allocates_nothing_once_its_arenas_have_grown() {
    use cardespot::models::tag::Tag;
    use cardespot::planner::{Budget, Despot, DespotConfig};
    use cardespot::pomdp::{ParticleBelief, Pomdp};

    let tag = Tag::new();
    let bounds = tag.bounds().unwrap();
    let belief = ParticleBelief::from_weighted(tag.initial_belief()).unwrap();
    let cfg = DespotConfig::default()
        .scenarios(200)
        .budget(Budget::Trials(100));
    let mut planner = Despot::new(cfg, bounds.lower, bounds.upper).unwrap();
    // The same searches again build the same trees: the arenas (nodes, particles, the lists of
    // rollout children's bounds, the rollouts' scratch) already have room for them.
    for seed in 0..3 {
        planner.search(&tag, &belief, seed).unwrap();
    }
    let n = allocations(|| {
        for seed in 0..3 {
            std::hint::black_box(planner.search(&tag, &belief, seed).unwrap());
        }
    });
    assert_eq!(n, 0, "repeated searches allocated {n} times");
}
