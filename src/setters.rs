//! `setters!`: chainable setters for the settings structs, which are `#[non_exhaustive]` (a
//! new setting is not a breaking change) and so cannot be built by a struct expression outside
//! this crate. `DespotConfig::default().scenarios(100).depth(30)` reads as the literal did.

/// Implements `pub fn field(self, value) -> Self` for each listed field of a settings struct.
macro_rules! setters {
    ($ty:ident { $($field:ident: $t:ty),* $(,)? }) => {
        impl $ty {
            $(
                #[doc = concat!("Sets `", stringify!($field), "` (see the field) and returns the settings.")]
                #[must_use]
                #[inline]
                pub fn $field(mut self, $field: $t) -> Self {
                    self.$field = $field;
                    self
                }
            )*
        }
    };
}
