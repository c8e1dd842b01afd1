use cardespot::prelude::*;

// The site in the loop has no index: that is the one error reported, and the model's uses
// below still type-check (the macro emits the model type even when its body has an error).
#[model]
fn looped(n: usize) -> usize {
    let mut k = 0;
    for _ in 0..n {
        let c = sample!(Bernoulli::new(0.5)?);
        k += usize::from(c);
    }
    k
}

fn main() {
    let m = looped(3);
    let _ = m.enumerate();
    let _: Looped = m;
}
