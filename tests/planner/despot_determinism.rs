//! Determinism: the same seed and trial budget give the same tree and action, and an
//! evaluation gives identical results on 1 or 2 threads.

use cardespot::models::rocksample::{RockSample, RockSampleEastBound};
use cardespot::models::tag::{Tag, TagLowerBound, TagShortestPathBound, TagState};
use cardespot::planner::{Budget, Despot, DespotConfig, MdpUpperBound, SearchStats};
use cardespot::pomdp::{EvalConfig, ExactUpdater, ParticleBelief, Pomdp, SimConfig, evaluate};

fn strip(mut s: SearchStats) -> SearchStats {
    s.elapsed = Default::default();
    s
}

type TagPlanner = Despot<Tag, TagLowerBound, TagShortestPathBound>;

/// Tag, its initial belief, and a fresh planner of 100 scenarios and 20 trials with its bounds.
fn tag_search() -> (Tag, ParticleBelief<TagState>, impl Fn() -> TagPlanner) {
    let tag = Tag::new();
    let cfg = DespotConfig::default()
        .scenarios(100)
        .budget(Budget::Trials(20));
    let b = tag.bounds().unwrap();
    let belief = ParticleBelief::from_weighted(tag.initial_belief()).unwrap();
    let planner = move || Despot::new(cfg, b.lower.clone(), b.upper.clone()).unwrap();
    (tag, belief, planner)
}

#[test]
fn same_seed_same_tree() {
    let (tag, belief, planner) = tag_search();
    let mut p = planner();
    let s1 = strip(p.search(&tag, &belief, 5).unwrap());
    let n1: Vec<_> = p.nodes().collect();
    // A fresh planner and a reused arena give the same result.
    let mut q = planner();
    q.search(&tag, &belief, 99).unwrap();
    let s2 = strip(q.search(&tag, &belief, 5).unwrap());
    let n2: Vec<_> = q.nodes().collect();
    assert_eq!(s1, s2);
    assert_eq!(n1, n2);
    assert_eq!(s1.trials, 20);
    // A different seed samples different scenarios.
    let s3 = strip(p.search(&tag, &belief, 6).unwrap());
    assert_ne!(s1.root_lower, s3.root_lower);
}

#[test]
fn a_clone_searches_as_the_planner_it_was_cloned_from() {
    let (tag, belief, planner) = tag_search();
    let fresh = planner();
    // A clone of an unused planner, and a clone of one that has searched: both search as the
    // original does.
    let mut p = fresh.clone();
    let s1 = strip(p.search(&tag, &belief, 5).unwrap());
    let n1: Vec<_> = p.nodes().collect();
    let mut used = fresh;
    used.search(&tag, &belief, 99).unwrap();
    let mut q = used.clone();
    let s2 = strip(q.search(&tag, &belief, 5).unwrap());
    let n2: Vec<_> = q.nodes().collect();
    assert_eq!(s1, s2);
    assert_eq!(n1, n2);
    assert_eq!(strip(used.search(&tag, &belief, 5).unwrap()), s1);
}

#[test]
fn evaluation_is_thread_count_independent() {
    let rs = RockSample::new(4, 4).unwrap();
    let cfg = DespotConfig::default()
        .scenarios(50)
        .lambda(0.0)
        .budget(Budget::Trials(15));
    let upper = MdpUpperBound::new(&rs).unwrap();
    let eval = EvalConfig::default()
        .episodes(6)
        .seed(3)
        .sim(SimConfig::default().max_steps(25))
        .progress(false)
        .histogram_bins(5);
    let run = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| {
            evaluate(
                &rs,
                || Despot::new(cfg, RockSampleEastBound, upper.clone()).unwrap(),
                ExactUpdater::new,
                &eval,
            )
        })
        .unwrap()
    };
    let one = run(1);
    let two = run(2);
    let key = |e: &cardespot::pomdp::Evaluation<_>| {
        e.episodes
            .iter()
            .map(|x| {
                (
                    x.seed,
                    x.discounted_return.to_bits(),
                    x.steps,
                    x.termination,
                    x.trials,
                )
            })
            .collect::<Vec<_>>()
    };
    assert_eq!(key(&one), key(&two));
    assert_eq!(one.mean.to_bits(), two.mean.to_bits());
    assert_eq!(one.histogram, two.histogram);
    assert_eq!(one.episodes.len(), 6);
    assert!(
        one.mean > 0.0,
        "RockSample(4,4) under DESPOT should exit with reward: {}",
        one.mean
    );
}

/// Counts what an observer hears, from any thread.
#[derive(Default)]
struct Counter {
    total: std::sync::atomic::AtomicU64,
    done: std::sync::atomic::AtomicU64,
    finished: std::sync::atomic::AtomicBool,
}

impl cardespot::progress::Progress for Counter {
    fn start(&self, total: u64, unit: &'static str) {
        assert_eq!(unit, "episodes");
        self.total
            .store(total, std::sync::atomic::Ordering::Relaxed);
    }
    fn advance(&self, n: u64, _note: &str) {
        self.done.fetch_add(n, std::sync::atomic::Ordering::Relaxed);
    }
    fn finish(&self) {
        self.finished
            .store(true, std::sync::atomic::Ordering::Relaxed);
    }
}

#[test]
fn an_evaluation_reports_every_episode_to_its_observer() {
    use std::sync::atomic::Ordering;
    let rs = RockSample::new(4, 4).unwrap();
    let cfg = DespotConfig::default()
        .scenarios(20)
        .lambda(0.0)
        .budget(Budget::Trials(5));
    let upper = MdpUpperBound::new(&rs).unwrap();
    let sim = SimConfig::default().max_steps(10);
    let seeds = [1, 2, 3, 4, 5];
    let counter = Counter::default();
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(2)
        .build()
        .unwrap();
    let episodes = pool
        .install(|| {
            cardespot::pomdp::evaluate_seeds(
                &rs,
                &rs,
                || Despot::new(cfg, RockSampleEastBound, upper.clone()).unwrap(),
                ExactUpdater::new,
                &seeds,
                &sim,
                &counter,
            )
        })
        .unwrap();
    assert_eq!(episodes.len(), 5);
    assert_eq!(counter.total.load(Ordering::Relaxed), 5);
    assert_eq!(counter.done.load(Ordering::Relaxed), 5);
    assert!(counter.finished.load(Ordering::Relaxed));
}
