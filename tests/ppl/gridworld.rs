//! GridWorldConfounded's transition tables: exact values by enumeration, snapshots of the full
//! tables, and importance sampling within 4 standard errors of them.

use cardespot::infer::Table;
use cardespot::models::gridworld::{Action, Grid, Pos, Shift, grid_step};
use cardespot::prelude::*;

fn do_table(world: &Grid, s: Pos, a: Action) -> Table {
    grid_step(world, s)
        .intervene(values! { a => a })
        .enumerate()
        .unwrap()
        .marginal("delta")
        .unwrap()
}

fn see_table(world: &Grid, s: Pos, a: Action) -> Table {
    grid_step(world, s)
        .condition(values! { a => a })
        .enumerate()
        .unwrap()
        .marginal("delta")
        .unwrap()
}

#[test]
fn up_at_the_influence_cell_matches_the_paper() {
    let world = Grid::paper();
    let s = Pos::new(0, 2);
    let doing = grid_step(&world, s)
        .intervene(values! { a => Action::Up })
        .enumerate()
        .unwrap();
    // 0.8·0.9 (no error, straight) + 2·0.1·0.05 (±90° turns the heading sideways, drift back up).
    let p_do = doing.site_probability("delta", Shift::North).unwrap();
    assert!((p_do - 0.73).abs() < 1e-12, "{p_do}");
    let seeing = grid_step(&world, s)
        .condition(values! { a => Action::Up })
        .enumerate()
        .unwrap();
    // P(U=0, A=UP) = 0.8·0.05 = 0.04, P(U=±90°, A=UP) = 0.1·0.85 each:
    // (0.04·0.9 + 0.17·0.05) / 0.21 = 0.0445 / 0.21 ≈ 0.2119.
    let p_see = seeing.site_probability("delta", Shift::North).unwrap();
    assert!((p_see - 0.0445 / 0.21).abs() < 1e-12, "{p_see}");
    assert!((p_see - 0.2119).abs() < 5e-5);
    assert!((seeing.evidence() - 0.21).abs() < 1e-12);
}

#[test]
fn outside_the_influence_seeing_equals_doing() {
    let world = Grid::paper();
    for s in world.cells().filter(|c| !world.is_influenced(*c)) {
        for a in Action::ALL {
            assert_eq!(
                do_table(&world, s, a).rounded(12),
                see_table(&world, s, a).rounded(12)
            );
        }
    }
}

#[test]
fn snapshot_transition_tables() {
    let world = Grid::paper();
    for (tag, s) in [
        ("influence_0_2", Pos::new(0, 2)),
        ("free_0_1", Pos::new(0, 1)),
    ] {
        for a in Action::ALL {
            let name = a.label().to_lowercase();
            insta::assert_yaml_snapshot!(
                format!("do_{name}_{tag}"),
                do_table(&world, s, a)
                    .titled(format!("P(ΔS | S = {s}, do(A = {}))", a.label()))
                    .rounded(4)
            );
            insta::assert_yaml_snapshot!(
                format!("see_{name}_{tag}"),
                see_table(&world, s, a)
                    .titled(format!("P(ΔS | S = {s}, A = {})", a.label()))
                    .rounded(4)
            );
        }
    }
}

/// An importance-sampling table keeps its title and each row's standard error in a snapshot.
#[test]
fn snapshot_importance_table_with_standard_errors() {
    let world = Grid::paper();
    let q = grid_step(&world, Pos::new(0, 2))
        .condition(values! { a => Action::Up })
        .importance(5_000, 11)
        .unwrap();
    let table = q
        .marginal("delta")
        .unwrap()
        .titled("P(ΔS | S = (0,2), A = UP), 5,000 particles, seed 11");
    assert!(table.rows.iter().all(|r| r.std_error.is_some()));
    insta::assert_yaml_snapshot!("importance_see_up_influence_0_2", table.rounded(3));
}

#[test]
fn snapshot_successor_distribution_and_graph() {
    let world = Grid::paper();
    let q = grid_step(&world, Pos::new(0, 2))
        .intervene(values! { a => Action::Up })
        .enumerate()
        .unwrap();
    insta::assert_yaml_snapshot!(
        "do_up_successor_0_2",
        q.output_table()
            .titled("P(S′ | S = (0,2), do(A = UP))")
            .rounded(4)
    );
    insta::assert_snapshot!(
        "grid_step_graph",
        grid_step(&world, Pos::new(0, 0)).graph().to_dot()
    );
}

#[test]
fn importance_agrees_with_enumeration_within_4_se() {
    let world = Grid::paper();
    for (si, s) in [Pos::new(0, 2), Pos::new(0, 1)].into_iter().enumerate() {
        for a in Action::ALL {
            let seed = 100 + 10 * si as u64 + a as u64;
            // Interventional.
            let m = grid_step(&world, s).intervene(values! { a => a });
            let exact = m.enumerate().unwrap();
            let is = m.importance(5_000, seed).unwrap();
            check_tables(
                &exact.marginal("delta").unwrap(),
                &is.marginal("delta").unwrap(),
                is.ess(),
            );
            // Observational: conditioning on the reactive action.
            let m = grid_step(&world, s).condition(values! { a => a });
            let exact = m.enumerate().unwrap();
            let is = m.importance(5_000, seed + 1000).unwrap();
            check_tables(
                &exact.marginal("delta").unwrap(),
                &is.marginal("delta").unwrap(),
                is.ess(),
            );
            let se = is.log_evidence_se();
            assert!(
                (is.log_evidence() - exact.log_evidence()).abs() <= 4.0 * se + 1e-12,
                "log evidence {} vs {} (se {se}) at {s:?} {a:?}",
                is.log_evidence(),
                exact.log_evidence()
            );
        }
    }
}

fn check_tables(exact: &Table, is: &Table, ess: f64) {
    for row in &exact.rows {
        let est = is.row(&row.value);
        let (p, se) = est.map_or((0.0, 0.0), |r| (r.prob, r.std_error.unwrap()));
        // An outcome no particle drew has an estimated SE of 0; use the binomial SE at the
        // effective sample size instead.
        let se = if se > 0.0 {
            se
        } else {
            (row.prob * (1.0 - row.prob) / ess).sqrt()
        };
        assert!(
            (p - row.prob).abs() < 4.0 * se,
            "{}: IS {p} ± {se} vs exact {}",
            row.label,
            row.prob
        );
    }
    for row in &is.rows {
        assert!(
            exact.row(&row.value).is_some(),
            "IS found impossible {}",
            row.label
        );
    }
}

#[test]
fn the_graph_shows_the_confounding() {
    let world = Grid::paper();
    let g = grid_step(&world, Pos::new(0, 0)).graph();
    assert_eq!(g.site("a").unwrap().parents, &["u"]);
    assert_eq!(g.site("delta").unwrap().parents, &["a", "drift", "u"]);
    assert!(g.is_ancestor("u", "delta") && g.is_ancestor("u", "a"));
    assert_eq!(g.output_parents, &["delta"]);
}
