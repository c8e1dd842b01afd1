// Only the base runners may stop an execution as pruned (a weight of zero): the signal's
// payload cannot be constructed outside the crate.
fn main() {
    let _forged = cardespot::Error::Pruned(cardespot::error::Pruning(()));
}
