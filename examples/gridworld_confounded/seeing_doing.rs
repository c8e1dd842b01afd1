//! Section 1: seeing versus doing at the influence cell, exactly and by importance sampling.

use std::time::Instant;

use cardespot::infer::{ImportanceOptions, Record, importance_with};
use cardespot::models::gridworld::{Action, Grid, Pos, Shift, grid_step};
use cardespot::prelude::*;

use crate::Args;

/// Prints P(ΔS | S, do(A = a)) and P(ΔS | S, A = a) at `s`, exactly and (for UP) by importance
/// sampling.
pub(crate) fn run(world: &Grid, s: Pos, args: &Args) -> Result<()> {
    let mut doing = [[0.0; 4]; 4];
    let mut seeing = [[0.0; 4]; 4];
    for a in Action::ALL {
        let d = grid_step(world, s)
            .intervene(values! { a => a })
            .enumerate()?;
        let o = grid_step(world, s)
            .condition(values! { a => a })
            .enumerate()?;
        for (shift, p) in d.marginal_of::<Shift>("delta")? {
            doing[a as usize][shift as usize] = p;
        }
        for (shift, p) in o.marginal_of::<Shift>("delta")? {
            seeing[a as usize][shift as usize] = p;
        }
    }
    print_tables(
        "Relative transition probabilities at (0,2), exact (enumeration):",
        &[("do(A = a)", doing), ("A = a (observed)", seeing)],
    );
    println!(
        "\nUP at (0,2): P(ΔS = (0,+1) | do(A = UP)) = {:.4}, but P(ΔS = (0,+1) | A = UP) = {:.4}:\n\
         when the robot reflexively chooses UP it is usually because the magnet has turned its \
         heading by ±90°,\nso a planner that learns from observed behaviour undervalues UP here.",
        doing[1][1], seeing[1][1]
    );

    println!(
        "\nThe same two tables for UP by importance sampling ({} particles, seed {}):",
        args.particles, args.seed
    );
    for intervene in [true, false] {
        let opts = ImportanceOptions::default()
            .particles(args.particles)
            .seed(args.seed)
            .record(Record::Only(vec!["delta".into()]));
        let t0 = Instant::now();
        let step = grid_step(world, s);
        let p = if intervene {
            importance_with(&step.intervene(values! { a => Action::Up }), opts)?
        } else {
            importance_with(&step.condition(values! { a => Action::Up }), opts)?
        };
        let table = p.marginal("delta")?;
        let dt = t0.elapsed();
        let label = if intervene {
            "P(ΔS | do(A = UP))"
        } else {
            "P(ΔS | A = UP)"
        };
        println!(
            "{label}   (ESS {:.0}, log evidence {:.4} ± {:.4}, {:.2} ms)",
            p.ess(),
            p.log_evidence(),
            p.log_evidence_se(),
            dt.as_secs_f64() * 1e3
        );
        print!("{table:.4}");
    }
    Ok(())
}

/// Prints relative-transition tables, one row per action and table.
pub(crate) fn print_tables(title: &str, rows: &[(&str, [[f64; 4]; 4])]) {
    println!("{title}");
    print!("  {:<7}{:<20}", "action", "");
    for d in Shift::ALL {
        print!("{:>9}", d.to_value().to_string());
    }
    println!();
    for a in Action::ALL {
        for (label, t) in rows {
            print!("  {:<7}{:<20}", a.label(), label);
            for p in t[a as usize] {
                print!("{p:>9.4}");
            }
            println!();
        }
    }
}
