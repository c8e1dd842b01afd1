// Only the base runners may stop an execution as pruned (a weight of zero): a handler of a
// user's cannot forge the signal.
fn main() {
    let _forged = cardespot::Error::Pruned(Default::default());
}
