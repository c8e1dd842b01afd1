//! Procedural macros of `cardespot`: `#[model]`, `#[derive(Category)]` and
//! `#[derive(SiteValue)]`.
//!
//! Use them through the `cardespot` crate, which re-exports them.

#![warn(missing_docs)]

mod category;
mod deps;
mod derive;
mod krate;
mod model;
mod site;
mod site_value;

use proc_macro::TokenStream;

/// Turns a function with `sample!` and `observe!` sites into a model that any handler stack
/// can run. See the `cardespot` crate documentation.
///
/// The function then returns the model, a `Copy` struct holding the arguments, whose type is
/// the function's name in CamelCase (`grid_step` → `GridStep`); `#[model(name = StepModel)]`
/// names it otherwise, for a module that already has a type of the default name.
/// `#[model(crate = "path")]` says where `cardespot` is when it is not `::cardespot` (a renamed
/// dependency, or a crate that re-exports it); the derives take `#[category(crate = "path")]`
/// and `#[site_value(crate = "path")]` on the type.
#[proc_macro_attribute]
pub fn model(attr: TokenStream, item: TokenStream) -> TokenStream {
    model::expand(attr.into(), item.into()).into()
}

/// Implements `SiteValue` and `Category` for a fieldless enum, so categorical sites can hold it,
/// and adds two inherent items with the enum's visibility: `ALL`, every value in declaration
/// (index) order, and `label(self)`, the variant's name or the text given with
/// `#[category(label = "...")]` (what query results print).
///
/// ```ignore
/// #[derive(Category, Clone, Copy, Debug, PartialEq)]
/// enum Weather { Sun, #[category(label = "light rain")] Drizzle }
/// assert_eq!(Weather::ALL, [Weather::Sun, Weather::Drizzle]);
/// assert_eq!(Weather::Drizzle.label(), "light rain");
/// ```
#[proc_macro_derive(Category, attributes(category))]
pub fn derive_category(input: TokenStream) -> TokenStream {
    category::expand(input.into()).into()
}

/// Implements `Packed` and `SiteValue` for a struct whose fields are all `Packed` (booleans,
/// integers up to 64 bits, `f32`/`f64`, `Category` enums, other derived structs), at most 128
/// bits together: its values become `Value::Record`s, one `u128` code with no allocation,
/// ordered field by field and printed through the struct's `Debug`.
///
/// ```ignore
/// #[derive(SiteValue, Clone, Copy, Debug, PartialEq)]
/// struct Cell { x: i32, y: i32 }
/// let c = sample!(Delta::new(Cell { x: 1, y: 2 }));
/// ```
#[proc_macro_derive(SiteValue, attributes(site_value))]
pub fn derive_site_value(input: TokenStream) -> TokenStream {
    site_value::expand(input.into()).into()
}

#[cfg(test)]
mod crate_path_tests;
