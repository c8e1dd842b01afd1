//! Tables of distributions: a conditional probability table as a fixed-size array, built from
//! one fallible constructor per entry.

use crate::error::{Error, Result};

/// The array `[f(0), f(1), …, f(N − 1)]`, or the first entry's error with its position: a
/// conditional probability table (one distribution per parent value) built in one line, and
/// nested for several parents. An [`Error::InvalidParameter`] gets the entry's index in front
/// of its parameter (`[1][3].probs`, for entry 3 of row 1), so the culprit is named.
///
/// ```
/// use cardespot::dist::{Categorical, try_array};
///
/// // P(sensor | moisture): centred on the true level, 2 levels × 3 readings.
/// let sensor: [Categorical; 2] = try_array(|m| {
///     Categorical::new(if m == 0 { &[0.8, 0.2, 0.0] } else { &[0.1, 0.8, 0.1] })
/// })?;
/// assert_eq!(sensor[1].probs()[1], 0.8);
///
/// // Two parents; a bad row is named by its place in the table.
/// let bad: cardespot::Result<[[Categorical; 3]; 2]> = try_array(|w| {
///     try_array(|m| Categorical::new(&[0.5, if (w, m) == (1, 2) { 0.6 } else { 0.5 }]))
/// });
/// let e = bad.unwrap_err().to_string();
/// assert!(e.contains("[1][2].probs"), "{e}");
/// # Ok::<(), cardespot::Error>(())
/// ```
///
/// # Errors
/// The first error of `f`, converted into [`Error`] (a [`ParamError`](crate::dist::ParamError)
/// becomes [`Error::InvalidParameter`] naming the entry).
pub fn try_array<T, E, const N: usize>(mut f: impl FnMut(usize) -> Result<T, E>) -> Result<[T; N]>
where
    E: Into<Error>,
{
    let mut entries = Vec::with_capacity(N);
    for i in 0..N {
        match f(i) {
            Ok(v) => entries.push(v),
            Err(e) => return Err(at_entry(i, e.into())),
        }
    }
    <[T; N]>::try_from(entries).map_err(|v| Error::InvalidConfig {
        param: "try_array",
        reason: format!("built {} entries for an array of {N}", v.len()),
    })
}

/// `e` with entry `i`'s index in front of its parameter, when it names one.
fn at_entry(i: usize, e: Error) -> Error {
    e.edit_parameter(|param, _| {
        *param = if param.starts_with('[') {
            format!("[{i}]{param}")
        } else {
            format!("[{i}].{param}")
        };
    })
}

#[cfg(test)]
mod tests {
    use super::try_array;
    use crate::dist::{Bernoulli, Categorical};
    use crate::error::Error;

    #[test]
    fn builds_every_entry_in_order_and_names_the_first_bad_one() {
        let table: [[Bernoulli; 3]; 2] =
            try_array(|a| try_array(|b| Bernoulli::new(0.1 * (3 * a + b) as f64))).unwrap();
        for (a, row) in table.iter().enumerate() {
            for (b, d) in row.iter().enumerate() {
                assert!((d.prob() - 0.1 * (3 * a + b) as f64).abs() < 1e-15);
            }
        }
        // Entries 2 and 3 are bad: the first is reported, and f is not called past it.
        let mut calls = 0;
        let e = try_array::<_, _, 5>(|i| {
            calls += 1;
            Categorical::<usize>::new(&[0.5, if i >= 2 { -0.5 } else { 0.5 }])
        })
        .unwrap_err();
        assert_eq!(calls, 3);
        match e {
            Error::InvalidParameter { dist, param, .. } => {
                assert_eq!(dist, "Categorical");
                assert_eq!(param, "[2].probs[1]");
            }
            other => panic!("{other:?}"),
        }
        // Other errors pass as they are.
        let e = try_array::<u8, _, 2>(|_| Err(Error::InvalidQuery("no".into()))).unwrap_err();
        assert_eq!(e, Error::InvalidQuery("no".into()));
    }
}
