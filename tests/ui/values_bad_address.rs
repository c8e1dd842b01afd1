// A malformed address in `values!` is a compile error that says what is wrong, not a panic
// when the data are built.
use cardespot::prelude::*;

fn main() {
    let _ = values! { "x[1" => 0.5 };
    let _ = values! { "x[1,2,3,4]" => 0.5 };
}
