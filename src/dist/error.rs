//! [`ParamError`]: the one way a distribution's constructor fails.

/// A distribution was given a parameter outside its domain: what every constructor in
/// [`dist`](crate::dist) returns on bad input. It converts into the crate's
/// [`Error::InvalidParameter`](crate::Error::InvalidParameter) (`?` in a function returning
/// [`crate::Result`], and in every `#[model]`, where the site's address is added to `reason`).
///
/// ```
/// use cardespot::dist::{Normal, ParamError};
/// let e: ParamError = Normal::new(0.0, -1.0).unwrap_err();
/// assert_eq!((e.dist, e.param.as_str()), ("Normal", "scale"));
/// let general: cardespot::Error = e.into();
/// assert!(matches!(general, cardespot::Error::InvalidParameter { dist: "Normal", .. }));
/// ```
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("invalid parameter `{param}` of {dist}: {reason}")]
pub struct ParamError {
    /// The distribution, e.g. `Categorical`.
    pub dist: &'static str,
    /// The parameter, e.g. `probs[2]`.
    pub param: String,
    /// What is wrong and what is expected.
    pub reason: String,
}

impl From<ParamError> for crate::Error {
    fn from(e: ParamError) -> Self {
        crate::Error::InvalidParameter {
            dist: e.dist,
            param: e.param,
            reason: e.reason,
        }
    }
}
