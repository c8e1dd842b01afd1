//! `#[model]` used as a user would: loops with indices, early return, `?`, helpers, fallible
//! bodies, observe!, explicit names, generic scalars, and the static graph.

use cardespot::prelude::*;

fn helper_prob(k: usize) -> f64 {
    0.1 * k as f64
}

/// A random walk with indexed sites and an early return.
#[model]
fn walk(steps: usize, stop_at: i64) -> i64 {
    let mut pos = 0i64;
    for t in 0..steps {
        let right = sample!([t] => Bernoulli::new(0.5)?);
        pos += if right { 1 } else { -1 };
        if pos == stop_at {
            return pos * 100;
        }
    }
    pos
}

#[model]
fn fallible(k: usize) -> Result<usize> {
    let p = helper_prob(k);
    let x = sample!("coin" => Bernoulli::new(p)?);
    if k > 9 {
        return Err(Error::model(format!("k = {k} is too large")));
    }
    Ok(usize::from(x) + k)
}

#[model]
fn with_observe(y: bool) -> bool {
    let z = sample!(Bernoulli::new(0.5)?);
    let p = if z { 0.8 } else { 0.3 };
    observe!("y" => Bernoulli::new(p)?, y);
    z
}

#[model]
fn nested_index(n: usize) -> usize {
    let mut s = 0;
    for i in 0..n {
        for j in 0..n {
            let b = sample!("cell"[i, j] => UniformInt::new(2)?);
            s += b;
        }
    }
    s
}

#[model]
fn generic<R: Real>(loc: R) -> R {
    let x = sample!(Normal::with_params(loc, R::from_f64(1.0))?);
    x
}

#[model]
fn unit_model() {
    let _c = sample!(Bernoulli::new(0.5)?);
}

#[test]
fn loops_indices_and_early_return() {
    let q = walk(3, 2).enumerate().unwrap();
    // Paths reaching +2 at t=1 (prob 1/4) return 200; the rest end at ±1 or ±3.
    assert!((q.probability(|v| *v == 200) - 0.25).abs() < 1e-12);
    assert!((q.probability(|v| *v == -3) - 0.125).abs() < 1e-12);
    // Otherwise (RL, LR: pos 0; LL: pos −2) the last step gives ±1 or −1/−3.
    assert!((q.probability(|v| *v == 1) - 0.25).abs() < 1e-12);
    assert!((q.probability(|v| *v == -1) - 0.375).abs() < 1e-12);
    // Conditioning an indexed site.
    let q = walk(3, 2)
        .condition(values! { "right[0]" => false })
        .enumerate()
        .unwrap();
    assert!((q.evidence() - 0.5).abs() < 1e-12);
    assert!((q.probability(|v| *v == 200)).abs() < 1e-12);
    let t = q.marginal("right[2]").unwrap();
    assert!((t.prob("true") - 0.5).abs() < 1e-12);
}

#[test]
fn fallible_bodies_helpers_and_explicit_names() {
    let q = fallible(3).enumerate().unwrap();
    assert!((q.probability(|v| *v == 4) - 0.3).abs() < 1e-12);
    assert!((q.site_probability("coin", true).unwrap() - 0.3).abs() < 1e-12);
    let e = fallible(10).enumerate().unwrap_err();
    assert!(e.to_string().contains("too large"), "{e}");
}

#[test]
fn observe_scores_its_value() {
    let q = with_observe(true).enumerate().unwrap();
    // P(z | y) ∝ 0.5·0.8 : 0.5·0.3.
    assert!((q.probability(|z| *z) - 0.8 / 1.1).abs() < 1e-12);
    assert!((q.evidence() - 0.55).abs() < 1e-12);
    let g = with_observe(true).graph();
    assert_eq!(g.site("y").unwrap().parents, &["z"]);
    assert_eq!(
        g.site("y").unwrap().kind,
        cardespot::effects::SiteKind::Observe
    );
}

#[test]
fn nested_indices() {
    let q = nested_index(2).enumerate().unwrap();
    assert_eq!(q.len(), 16);
    assert!((q.probability(|s| *s == 2) - 6.0 / 16.0).abs() < 1e-12);
    let t = q.marginal("cell[1,0]").unwrap();
    assert_eq!(t.rows.len(), 2);
}

#[test]
fn generic_scalar_models_run_with_f64() {
    let (x, t) = generic(2.0f64).trace(5).unwrap();
    assert_eq!(t.value::<f64>("x").unwrap(), x);
    let lp = -0.5 * (x - 2.0) * (x - 2.0) - 0.5 * (2.0 * std::f64::consts::PI).ln();
    assert!((t.log_joint() - lp).abs() < 1e-12);
}

#[test]
fn unit_models_run() {
    let q = unit_model().enumerate().unwrap();
    assert_eq!(q.len(), 2);
}

#[test]
fn the_graph_follows_let_bindings_and_branch_conditions() {
    #[model]
    fn chain() -> bool {
        let a = sample!(Bernoulli::new(0.5)?);
        let b = sample!(Bernoulli::new(0.5)?);
        let through = if a { 0.9 } else { 0.1 };
        let c = sample!(Bernoulli::new(through)?);
        let mut d = false;
        if b {
            d = sample!(Bernoulli::new(0.5)?);
        }
        c && d
    }
    let g = chain().graph();
    assert_eq!(g.site("a").unwrap().parents, &[] as &[&str]);
    assert_eq!(g.site("c").unwrap().parents, &["a"]);
    // `d` exists only when `b` holds: a control dependence.
    assert_eq!(g.site("d").unwrap().parents, &["b"]);
    assert_eq!(g.output_parents, &["c", "d"]);
    let dot = g.to_dot();
    assert!(
        dot.contains("\"a\" -> \"c\"") && dot.contains("\"b\" -> \"d\""),
        "{dot}"
    );
}

/// U → A, U → Y, A → Y, written with ordinary Rust that used to hide the confounder from the
/// static graph: shadowing in an inner block, match-arm bindings named like sites, explicitly
/// named sites bound to variables, and element assignment.
#[model]
fn scoped() -> bool {
    let u = sample!(Bernoulli::new(0.3)?);
    {
        let u = 0u8;
        let _ = u;
    }
    let shadow = match Some(3u8) {
        Some(u) => u + 1,
        None => 0,
    };
    let first = sample!("action" => Bernoulli::new(if u { 0.9 } else { 0.2 })?);
    let mut probs = [0.0f64; 1];
    probs[0] = if u { 0.8 } else { 0.3 };
    let mut extra = Vec::with_capacity(1);
    if shadow > 0 {
        extra.push(first);
    }
    let y = sample!(Bernoulli::new(
        if extra[0] { probs[0] } else { 0.5 } + 0.0 * f64::from(shadow)
    )?);
    y
}

#[test]
fn the_graph_respects_scopes_and_mutation() {
    let g = scoped().graph();
    assert_eq!(g.site("action").unwrap().parents, &["u"]);
    assert_eq!(g.site("y").unwrap().parents, &["action", "u"]);
    assert_eq!(g.confounders("action"), vec!["u"]);
}

#[model]
fn flips_until_tails() -> usize {
    let mut n = 0;
    let mut t = 0usize;
    while sample!("flip"[t] => Bernoulli::new(0.5)?) {
        n += 1;
        t += 1;
        if n == 3 {
            break;
        }
    }
    n
}

#[test]
fn sites_in_loop_conditions_are_indexed() {
    let q = flips_until_tails().enumerate().unwrap();
    assert!((q.probability(|n| *n == 0) - 0.5).abs() < 1e-12);
    assert!((q.probability(|n| *n == 3) - 0.125).abs() < 1e-12);
    // The arity of an index is checked against the site.
    let e = flips_until_tails()
        .condition(values! { "flip[0,1]" => true })
        .enumerate()
        .unwrap_err();
    assert!(e.to_string().contains("1 index component"), "{e}");
}

/// A type named like the model's default type (`Pose` for `fn pose`).
#[derive(Clone, Copy, Debug, PartialEq)]
struct Pose {
    x: i64,
}

/// `#[model(name = …)]` names the model's type, so `fn pose` and `struct Pose` coexist.
#[model(name = PoseModel)]
fn pose(start: Pose) -> i64 {
    let step = sample!(UniformInt::new(3)?);
    start.x + step as i64
}

#[test]
fn a_model_type_can_be_named() {
    let m: PoseModel = pose(Pose { x: 10 });
    let q = m.enumerate().unwrap();
    assert!((q.probability(|x| *x == 11) - 1.0 / 3.0).abs() < 1e-12);
}

/// A derived category: its values in declaration order and their labels.
#[derive(Category, Clone, Copy, Debug, PartialEq)]
enum Weather {
    Sun,
    #[category(label = "light rain")]
    Drizzle,
    Storm,
}

#[test]
fn a_derived_category_lists_its_values_and_labels() {
    assert_eq!(
        Weather::ALL,
        [Weather::Sun, Weather::Drizzle, Weather::Storm]
    );
    let labels: Vec<&str> = Weather::ALL.iter().map(|w| w.label()).collect();
    assert_eq!(labels, ["Sun", "light rain", "Storm"]);
    for (i, w) in Weather::ALL.into_iter().enumerate() {
        assert_eq!(w.index(), i);
        assert_eq!(Weather::from_index(i), Some(w));
    }
    assert_eq!(Weather::from_index(3), None);
    assert_eq!(<Weather as Category>::COUNT, Some(3));
    // The label is the one a value shows in query results.
    let v = Weather::Drizzle.to_value();
    assert_eq!(v.to_string(), "light rain");
}

/// A crate that re-exports `cardespot` to its own users, as a robotics framework would.
mod framework {
    pub(super) use cardespot as causal;
}

/// The macro and derives used through a re-export and a renamed path (`crate = "..."`), with no
/// `cardespot` import in scope: the model runs and answers as the plain one does.
mod through_a_reexport {
    use super::framework::causal as cd;
    use cd::dist::{Bernoulli, Categorical};

    #[derive(cd::Category, Clone, Copy, Debug, PartialEq)]
    #[category(crate = "cd")]
    pub(super) enum Door {
        Left,
        Right,
    }

    #[derive(cd::SiteValue, Clone, Copy, Debug, PartialEq)]
    #[site_value(crate = "cd")]
    pub(super) struct Pick {
        pub(super) door: Door,
        pub(super) sure: bool,
    }

    #[cd::model(crate = "cd")]
    pub(super) fn guess() -> Pick {
        let door: usize = sample!("door" => Categorical::new(&[0.3, 0.7])?);
        let sure = sample!("sure" => Bernoulli::new(if door == 1 { 0.9 } else { 0.2 })?);
        let d = if door == 1 { Door::Right } else { Door::Left };
        Pick { door: d, sure }
    }
}

#[test]
fn the_macros_work_through_a_renamed_reexport() {
    use through_a_reexport::{Door, guess};
    let q = guess().enumerate().unwrap();
    // P(sure) = 0.3 · 0.2 + 0.7 · 0.9 = 0.69; P(Right | sure) = 0.63 / 0.69.
    assert!((q.probability(|g| g.sure) - 0.69).abs() < 1e-12);
    let right_and_sure = q.probability(|g| g.sure && g.door == Door::Right);
    assert!((right_and_sure / 0.69 - 0.63 / 0.69).abs() < 1e-12);
    let m = guess().condition(values! { sure => true });
    let post = m.enumerate().unwrap();
    assert!((post.probability(|g| g.door == Door::Right) - 0.63 / 0.69).abs() < 1e-12);
}
