use cardespot::prelude::*;

// An `impl Trait` argument is refused with one error naming it (no model type is emitted, as
// its field could not have that type).
#[model]
fn biased(p: impl Into<f64>) -> bool {
    let b = sample!(Bernoulli::new(0.5)?);
    b
}

fn main() {}
