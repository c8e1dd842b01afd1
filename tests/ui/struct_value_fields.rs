// A struct site value whose fields cannot be packed: a vector field, and fields wider than the
// 128 bits a record holds.
use cardespot::prelude::*;

#[derive(SiteValue, Clone, Debug, PartialEq)]
struct Path {
    start: i32,
    steps: Vec<f64>,
}

#[derive(SiteValue, Clone, Copy, Debug, PartialEq)]
struct Pose3 {
    x: f64,
    y: f64,
    z: f64,
}

#[derive(SiteValue, Clone, Copy, Debug, PartialEq)]
enum Mode {
    Idle,
}

fn main() {}
