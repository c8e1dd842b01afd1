//! A struct as a site's value, the way a user writes one: `#[derive(SiteValue)]` on a robot's
//! pose (a cell and a heading), a user-defined odometry distribution over poses, and queries
//! that condition on, intervene on and print poses — against the posterior worked by hand.

use cardespot::dist::Distribution;
use cardespot::effects::Assignment;
use cardespot::prelude::*;
use cardespot::rand::RngExt;

#[derive(Category, Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
enum Heading {
    North,
    South,
}

#[derive(SiteValue, Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
struct Pose {
    cell: i32,
    heading: Heading,
}

/// Another struct with the same field names and types: a different site value type.
#[derive(SiteValue, Clone, Copy, Debug, PartialEq)]
struct Goal {
    cell: i32,
    heading: Heading,
}

/// Odometry: the true pose with its cell off by one either way with probability 0.1 each, and
/// its heading flipped with probability 0.2. Finite support (three cells, two headings).
#[derive(Clone, Copy, Debug)]
struct Odometry {
    pose: Pose,
}

fn p_cell_offset(d: i32) -> f64 {
    match d {
        0 => 0.8,
        -1 | 1 => 0.1,
        _ => 0.0,
    }
}

fn p_heading(truth: Heading, read: Heading) -> f64 {
    if truth == read { 0.8 } else { 0.2 }
}

impl Distribution<f64> for Odometry {
    type Value = Pose;

    fn name(&self) -> &'static str {
        "Odometry"
    }

    fn sample<G: cardespot::rand::Rng + ?Sized>(&self, rng: &mut G) -> Pose {
        let u: f64 = rng.random();
        let d = if u < 0.1 {
            -1
        } else if u < 0.2 {
            1
        } else {
            0
        };
        let flip = rng.random::<f64>() < 0.2;
        let heading = match (self.pose.heading, flip) {
            (h, false) => h,
            (Heading::North, true) => Heading::South,
            (Heading::South, true) => Heading::North,
        };
        Pose {
            cell: self.pose.cell + d,
            heading,
        }
    }

    fn log_prob(&self, z: &Pose) -> f64 {
        (p_cell_offset(z.cell - self.pose.cell) * p_heading(self.pose.heading, z.heading)).ln()
    }

    fn support_size(&self) -> Option<usize> {
        Some(6)
    }

    fn support_point(&self, i: usize) -> Option<Pose> {
        (i < 6).then(|| Pose {
            cell: self.pose.cell + (i / 2) as i32 - 1,
            heading: Heading::ALL[i % 2],
        })
    }
}

const P_CELL: [f64; 3] = [0.5, 0.3, 0.2];
const P_HEADING: [f64; 2] = [0.6, 0.4];

#[model]
fn robot(reading: Pose) -> Pose {
    let cell = sample!(Categorical::<usize>::new(&P_CELL)?);
    let heading = sample!(Categorical::<Heading>::new(&P_HEADING)?);
    let pose = sample!(Delta::new(Pose {
        cell: cell as i32,
        heading,
    }));
    observe!("odo" => Odometry { pose }, reading);
    pose
}

/// P(pose, reading) by hand.
fn joint(pose: Pose, reading: Pose) -> f64 {
    let Ok(c) = usize::try_from(pose.cell) else {
        return 0.0;
    };
    if c >= 3 {
        return 0.0;
    }
    P_CELL[c]
        * P_HEADING[pose.heading.index()]
        * p_cell_offset(reading.cell - pose.cell)
        * p_heading(pose.heading, reading.heading)
}

fn all_poses() -> Vec<Pose> {
    (0..3)
        .flat_map(|cell| Heading::ALL.map(|heading| Pose { cell, heading }))
        .collect()
}

fn close(a: f64, b: f64) {
    assert!((a - b).abs() < 1e-12, "{a} != {b}");
}

const READING: Pose = Pose {
    cell: 1,
    heading: Heading::South,
};

#[test]
fn the_posterior_over_poses_is_the_hand_worked_one() {
    let post = robot(READING).enumerate().unwrap();
    let evidence: f64 = all_poses().iter().map(|&p| joint(p, READING)).sum();
    close(post.evidence(), evidence);
    let dist = post.distribution();
    assert_eq!(dist.len(), 6);
    for (pose, p) in dist {
        close(p, joint(pose, READING) / evidence);
    }
    // The pose site's marginal, typed and as a table printed through `Debug`, in field order
    // (cell first, then heading).
    for (pose, p) in post.marginal_of::<Pose>("pose").unwrap() {
        close(p, joint(pose, READING) / evidence);
    }
    let table = post.marginal("pose").unwrap();
    let labels: Vec<&str> = table.rows.iter().map(|r| r.label.as_str()).collect();
    assert_eq!(
        labels,
        [
            "Pose { cell: 0, heading: North }",
            "Pose { cell: 0, heading: South }",
            "Pose { cell: 1, heading: North }",
            "Pose { cell: 1, heading: South }",
            "Pose { cell: 2, heading: North }",
            "Pose { cell: 2, heading: South }",
        ]
    );
    let best = Pose {
        cell: 1,
        heading: Heading::South,
    };
    close(
        post.site_probability("pose", best).unwrap(),
        joint(best, READING) / evidence,
    );
}

#[test]
fn a_pose_can_be_conditioned_on_and_intervened_on() {
    let at = Pose {
        cell: 2,
        heading: Heading::North,
    };
    // Seeing the pose: evidence P(pose) P(reading | pose).
    let seen = robot(READING)
        .condition(values! { pose => at })
        .enumerate()
        .unwrap();
    close(seen.evidence(), joint(at, READING));
    // Setting it: the reading's probability under the set pose, whatever the prior said.
    let far = Pose {
        cell: 7,
        heading: Heading::North,
    };
    let done = robot(Pose {
        cell: 8,
        heading: Heading::South,
    })
    .intervene(values! { pose => far })
    .enumerate()
    .unwrap();
    close(done.evidence(), 0.1 * 0.2);
    assert_eq!(done.distribution(), [(far, 1.0)]);
}

#[test]
fn a_value_of_another_type_is_refused_by_name() {
    for wrong in [
        3i64.to_value(),
        Goal {
            cell: 1,
            heading: Heading::North,
        }
        .to_value(),
    ] {
        let err = robot(READING)
            .condition(Assignment::new().with("pose", wrong).unwrap())
            .enumerate()
            .unwrap_err();
        match &err {
            Error::WrongType {
                site,
                expected,
                got,
                ..
            } => {
                assert_eq!(site, "pose");
                assert_eq!(*expected, "Pose");
                assert!(*got == "integer" || *got == "Goal", "{got}");
            }
            e => panic!("{e}"),
        }
    }
}

#[test]
fn a_traced_pose_round_trips_and_sampling_agrees_with_enumeration() {
    let model = robot(READING);
    let (out, trace) = cardespot::infer::trace(&model, 7).unwrap();
    assert_eq!(trace.value::<Pose>("pose").unwrap(), out);
    // Importance sampling over the same posterior: every pose within 4 standard errors.
    let est = model.importance(20_000, 11).unwrap();
    let exact = model.enumerate().unwrap();
    for pose in all_poses() {
        let p = exact.probability(|o| *o == pose);
        let q = est.probability(|o| *o == pose);
        assert!(q.agrees_with(p, 4.0), "{pose:?}: {q:?} vs {p}");
    }
}

#[derive(SiteValue, Clone, Copy, Debug, PartialEq)]
struct Reading(f32, bool);

#[derive(SiteValue, Clone, Copy, Debug, PartialEq)]
struct Frame {
    pose: Pose,
    reading: Reading,
    stamp: u16,
}

#[derive(SiteValue, Clone, Copy, Debug, PartialEq)]
struct Tick;

#[test]
fn nested_tuple_and_unit_structs_round_trip_and_order_field_by_field() {
    let f = Frame {
        pose: Pose {
            cell: -2,
            heading: Heading::South,
        },
        reading: Reading(-0.5, true),
        stamp: 9,
    };
    let v = f.to_value();
    assert_eq!(Frame::from_value(&v), Some(f));
    assert_eq!(
        v.to_string(),
        "Frame { pose: Pose { cell: -2, heading: South }, reading: Reading(-0.5, true), stamp: 9 }"
    );
    // The first field decides, then the next.
    let later_cell = Frame {
        pose: Pose {
            cell: -1,
            heading: Heading::North,
        },
        ..f
    };
    assert!(v < later_cell.to_value());
    let lower_reading = Frame {
        reading: Reading(-0.75, true),
        ..f
    };
    assert!(lower_reading.to_value() < v);
    assert_eq!(Tick::from_value(&Tick.to_value()), Some(Tick));
    assert_eq!(Tick.to_value().to_string(), "Tick");
    // A record is not a pose of another type nor an integer.
    assert_eq!(Pose::from_value(&v), None);
    assert_eq!(i64::from_value(&v), None);
}
