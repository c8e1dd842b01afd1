//! `crate = "path"`: the generated code names the given path and never `::cardespot`.

use proc_macro2::TokenStream;
use quote::quote;

/// The expansion as text with whitespace removed (`quote` spaces its tokens).
fn squeezed(ts: &TokenStream) -> String {
    ts.to_string().split_whitespace().collect()
}

fn assert_uses_only(expanded: &TokenStream, path: &str) {
    let text = squeezed(expanded);
    assert!(!text.contains("compile_error"), "{text}");
    assert!(
        !text.contains("::cardespot::"),
        "the expansion still names ::cardespot: {text}"
    );
    assert!(
        text.contains(&format!("{path}::__private")) || text.contains(&format!("{path}::")),
        "the expansion does not name {path}: {text}"
    );
}

#[test]
fn a_model_names_the_given_crate_path() {
    let out = crate::model::expand(
        quote!(crate = "my_crate::cd"),
        quote! {
            fn walk(n: usize) -> usize {
                let mut x = 0usize;
                for i in 0..n {
                    let up = sample!("up"[i] => Bernoulli::new(0.5)?);
                    x += usize::from(up);
                }
                observe!("end" => Delta::new(x), x);
                x
            }
        },
    );
    assert_uses_only(&out, "my_crate::cd");
    // By default the absolute path.
    let out = crate::model::expand(
        quote!(),
        quote!(
            fn coin() -> bool {
                let c = sample!(Bernoulli::new(0.5)?);
                c
            }
        ),
    );
    assert!(squeezed(&out).contains("::cardespot::__private"));
}

#[test]
fn the_derives_name_the_given_crate_path() {
    let out = crate::category::expand(quote! {
        #[category(crate = "my_crate::cd")]
        enum Light { Red, Green }
    });
    assert_uses_only(&out, "my_crate::cd");
    let out = crate::site_value::expand(quote! {
        #[site_value(crate = "my_crate::cd")]
        struct Pose { x: f64, y: f64 }
    });
    assert_uses_only(&out, "my_crate::cd");
}

#[test]
fn a_crate_path_that_is_not_a_path_is_an_error() {
    let out = crate::model::expand(
        quote!(crate = "not a path"),
        quote!(
            fn coin() -> bool {
                true
            }
        ),
    );
    assert!(squeezed(&out).contains("takesapath"), "{out}");
}
