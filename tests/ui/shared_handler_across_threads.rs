// A conditioned model tracks which of its data a query visited. Two threads must not run
// queries through one shared value (each query's start would reset the other's tracking), so
// sharing it by reference across threads does not compile: clone it per thread instead.
use cardespot::prelude::*;

#[model]
fn coin() -> bool {
    let x = sample!(Bernoulli::new(0.5)?);
    x
}

fn main() {
    let conditioned = coin().condition(values! { "x" => true });
    std::thread::scope(|s| {
        s.spawn(|| conditioned.enumerate());
        s.spawn(|| conditioned.enumerate());
    });
}
