//! The table POMDP alone: Tiger tabulated gives Tiger's exact values, beliefs and step
//! frequencies; a hand-written model gives the values worked out by hand; bad tables are
//! refused naming the row.

use super::TablePomdp;
use crate::models::tiger::{Tiger, TigerState};
use crate::planner::{Budget, Despot, DespotConfig};
use crate::pomdp::{
    BeliefUpdater, ExactUpdater, FinitePomdp, JointOutcome, ParticleBelief, Pomdp, exact, solve_mdp,
};
use crate::rng::stream;

fn outcome(
    next: &'static str,
    obs: bool,
    prob: f64,
    reward: f64,
) -> JointOutcome<&'static str, bool> {
    JointOutcome {
        next,
        obs,
        prob,
        reward,
        terminal: false,
    }
}

/// A machine that is fine or worn: inspecting (0) shows its state with 0.9 (`true`: looks
/// worn) and costs 1, running it worn costs 10 more; replacing (1) costs 5 and makes it fine.
fn machine() -> TablePomdp<&'static str, bool> {
    let mut b = TablePomdp::builder(2, 0.9);
    for s in ["fine", "worn"] {
        let cost = if s == "worn" { -10.0 } else { 0.0 };
        let worn = s == "worn";
        b.row(
            s,
            0,
            [
                outcome(s, worn, 0.9, cost - 1.0),
                outcome(s, !worn, 0.1, cost - 1.0),
            ],
        );
        b.row(s, 1, [outcome("fine", false, 1.0, -5.0)]);
    }
    b.initial_belief([("fine", 0.5), ("worn", 0.5)])
        .build()
        .unwrap()
}

#[test]
fn tiger_tabulated_has_tigers_exact_values_and_beliefs() {
    let tiger = Tiger::default();
    let table = TablePomdp::from_explicit(&tiger).unwrap();
    assert_eq!(table.num_states(), tiger.num_states());
    for horizon in [1, 3, 6] {
        let a = exact::solve_pomdp(&tiger, horizon, 1_000_000)
            .unwrap()
            .value;
        let b = exact::solve_pomdp(&table, horizon, 1_000_000)
            .unwrap()
            .value;
        assert_eq!(
            a.to_bits(),
            b.to_bits(),
            "horizon {horizon}: {a} against {b}"
        );
    }
    let (a, b) = (
        solve_mdp(&tiger, 1e-9, 10_000).unwrap(),
        solve_mdp(&table, 1e-9, 10_000).unwrap(),
    );
    assert_eq!(a.values, b.values);
    // Two growls on the left: the same posterior, 0.85² / (0.85² + 0.15²).
    let mut bt = ParticleBelief::from_weighted(tiger.initial_belief()).unwrap();
    let mut bb = ParticleBelief::from_weighted(table.initial_belief()).unwrap();
    let mut u = ExactUpdater::new();
    for _ in 0..2 {
        u.update(
            &tiger,
            &mut bt,
            Tiger::LISTEN,
            true,
            0,
            &mut stream(0, 0, 0),
        )
        .unwrap();
        u.update(
            &table,
            &mut bb,
            Tiger::LISTEN,
            true,
            0,
            &mut stream(0, 0, 0),
        )
        .unwrap();
    }
    assert_eq!(bt, bb);
    let left = bb
        .states()
        .iter()
        .position(|s| *s == TigerState::Left)
        .unwrap();
    let want = 0.85f64.powi(2) / (0.85f64.powi(2) + 0.15f64.powi(2));
    assert!((bb.weights()[left] - want).abs() < 1e-12);
}

#[test]
fn a_tables_steps_follow_its_rows() {
    // Listening with the tiger on the left: heard left with 0.85, within 4 standard errors.
    let table = TablePomdp::from_explicit(&Tiger::default()).unwrap();
    let n = 40_000;
    let heard = (0..n)
        .filter(|&i| {
            table
                .step(&TigerState::Left, Tiger::LISTEN, &mut stream(9, i, 0))
                .unwrap()
                .obs
        })
        .count();
    let se = (0.85f64 * 0.15 / n as f64).sqrt();
    assert!((heard as f64 / n as f64 - 0.85).abs() < 4.0 * se, "{heard}");
    // Opening a door ends the episode.
    let open = table
        .step(&TigerState::Left, Tiger::OPEN_RIGHT, &mut stream(1, 0, 0))
        .unwrap();
    assert!(open.terminal && open.reward == 10.0);
}

#[test]
fn a_planner_plans_on_a_table() {
    let table = TablePomdp::from_explicit(&Tiger::default()).unwrap();
    let cfg = DespotConfig {
        budget: Budget::Trials(200),
        ..DespotConfig::default()
    };
    let mut planner = Despot::with_default_bounds(&table, cfg).unwrap();
    let belief = ParticleBelief::from_weighted(table.initial_belief()).unwrap();
    assert_eq!(
        planner.search(&table, &belief, 7).unwrap().action,
        Tiger::LISTEN
    );
}

#[test]
fn a_hand_written_table_has_the_values_worked_out_by_hand() {
    let m = machine();
    // One step: replace (−5) beats inspect (−1 − 0.5·10 = −6).
    let v1 = exact::solve_pomdp(&m, 1, 1_000).unwrap().value;
    assert!((v1 + 5.0).abs() < 1e-12, "{v1}");
    // Two steps: replace, −5 + 0.9·max(−1, −5) = −5.9; inspect, −6 + 0.9·(0.5·V₁(worn 0.9) +
    // 0.5·V₁(worn 0.1)) = −6 + 0.9·(0.5·−5 + 0.5·−2) = −9.15.
    let v2 = exact::solve_pomdp(&m, 2, 1_000).unwrap().value;
    assert!((v2 + 5.9).abs() < 1e-12, "{v2}");
    assert_eq!(
        m.outcomes_of(&"worn", 1).unwrap(),
        vec![outcome("fine", false, 1.0, -5.0)]
    );
    assert!(m.outcomes_of(&"broken", 1).is_err());
    assert!(m.outcomes_of(&"worn", 2).is_err());
}

#[test]
fn bad_tables_are_refused_naming_the_row() {
    type Builder = super::TableBuilder<&'static str, bool>;
    let refused = |edit: &dyn Fn(&mut Builder), says: &str| {
        let mut b = TablePomdp::builder(2, 0.9);
        b.row("a", 0, [outcome("a", true, 1.0, 0.0)]);
        b.row(
            "a",
            1,
            [outcome("a", true, 0.5, 0.0), outcome("a", false, 0.5, 1.0)],
        );
        b.initial_belief([("a", 1.0)]);
        edit(&mut b);
        let e = b.build().unwrap_err().to_string();
        assert!(e.contains(says), "{e}");
    };
    refused(
        &|b| {
            b.row("b", 0, [outcome("a", true, 1.0, 0.0)]);
        },
        "no row for \"b\" and action 1",
    );
    refused(
        &|b| {
            b.row("a", 0, [outcome("a", true, 1.0, 0.0)]);
        },
        "given twice",
    );
    refused(
        &|b| {
            b.row("a", 2, [outcome("a", true, 1.0, 0.0)]);
        },
        "names action 2",
    );
    refused(
        &|b| {
            b.rows[1].2[0].prob = 0.4;
        },
        "sum to 0.9",
    );
    refused(
        &|b| {
            b.rows[1].2[0].prob = -0.5;
        },
        "probability -0.5",
    );
    refused(
        &|b| {
            b.rows[1].2[1].reward = f64::NAN;
        },
        "reward NaN",
    );
    refused(
        &|b| {
            b.rows[0].2[0].next = "z";
        },
        "leads to \"z\"",
    );
    refused(
        &|b| {
            b.initial_belief([("q", 1.0)]);
        },
        "start state \"q\"",
    );
    refused(
        &|b| {
            b.initial_belief([]);
        },
        "empty",
    );
    refused(
        &|b| {
            b.initial_belief([("a", 0.0)]);
        },
        "sum to 0",
    );
    refused(
        &|b| {
            b.discount = 1.0;
        },
        "γ must lie",
    );
    refused(
        &|b| {
            b.rows[1].2[1].terminal = true;
        },
        "both as a terminal successor and as one that goes on",
    );
    // A terminal successor needs no row of its own.
    let mut b = TablePomdp::builder(1, 0.9);
    let mut end = outcome("end", false, 1.0, 1.0);
    end.terminal = true;
    b.row("a", 0, [end]).initial_belief([("a", 1.0)]);
    let t = b.build().unwrap();
    assert!(t.step(&"a", 0, &mut stream(0, 0, 0)).unwrap().terminal);
}

#[test]
fn a_model_that_observes_its_start_is_not_tabulated() {
    // A counterfactual planner feels its first reflex: a table would drop that observation.
    use crate::causal::CausalStep;
    use crate::models::gridworld::{Grid, grid_problem, grid_step};
    let world = Grid::paper();
    let problem = grid_problem(&world, |s: &crate::models::gridworld::Pos| {
        grid_step(&world, *s)
    });
    let cf = problem.counterfactual().tabulate(world.cells()).unwrap();
    let e = TablePomdp::from_explicit(&cf).unwrap_err().to_string();
    assert!(e.contains("observes its start state"), "{e}");
    let car = problem.interventional().tabulate(world.cells()).unwrap();
    let table = TablePomdp::from_explicit(&car).unwrap();
    let a = exact::solve_pomdp(&car, 4, 1_000_000).unwrap().value;
    let b = exact::solve_pomdp(&table, 4, 1_000_000).unwrap().value;
    assert_eq!(a.to_bits(), b.to_bits());
}
