// A struct as a site's value: the error says how to make it one.
use cardespot::prelude::*;

#[derive(Clone, Copy, Debug, PartialEq)]
struct Pose {
    x: i32,
}

#[model]
fn pose_model() -> i32 {
    let p = sample!(Delta::new(Pose { x: 0 }));
    p.x
}

fn main() {
    let _ = pose_model();
}
