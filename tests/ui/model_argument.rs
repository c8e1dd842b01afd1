// `#[model]` takes only `name = TypeName`.
use cardespot::prelude::*;

#[model(nme = CoinModel)]
fn coin() -> bool {
    let c = sample!(Bernoulli::new(0.5)?);
    c
}

fn main() {}
