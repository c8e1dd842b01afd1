//! Narrow integers as site values, the way a user writes a sensor: a `u8` level read by a noisy
//! `u8` sensor, queried by enumeration and by importance sampling against the posterior worked
//! by hand, and a reading out of `u8`'s range refused naming the site, the type and the value.

use cardespot::prelude::*;

/// A level 0..4, uniform; the sensor reads it right with probability 0.7 and each other level
/// with probability 0.1.
#[model]
fn sensor() -> u8 {
    let level = sample!(Categorical::<u8>::new(&[0.25, 0.25, 0.25, 0.25])?);
    let mut probs = [0.1; 4];
    probs[usize::from(level)] = 0.7;
    let z = sample!(Categorical::<u8>::new(&probs)?);
    let _ = z;
    level
}

/// P(level = 2 | z = 2) = 0.25 · 0.7 / (0.25 · 0.7 + 3 · 0.25 · 0.1) = 0.7.
const POSTERIOR: f64 = 0.7;

#[test]
fn a_u8_reading_conditions_like_any_other_value() {
    let m = sensor().condition(values! { z => 2u8 });
    let exact = m.enumerate().unwrap();
    assert!((exact.probability(|l| *l == 2) - POSTERIOR).abs() < 1e-12);
    let marginal = exact.marginal_of::<u8>("level").unwrap();
    let p2 = marginal.iter().find(|(v, _)| *v == 2).map(|(_, p)| *p);
    assert!((p2.unwrap() - POSTERIOR).abs() < 1e-12);

    // An unsuffixed literal is an integer too, and fits.
    let exact = sensor().condition(values! { z => 2 }).enumerate().unwrap();
    assert!((exact.probability(|l| *l == 2) - POSTERIOR).abs() < 1e-12);

    // Sampled: within 4 standard errors of the exact posterior.
    let est = m.importance(20_000, 5).unwrap().probability(|l| *l == 2);
    assert!(
        (est.mean - POSTERIOR).abs() < 4.0 * est.std_error,
        "{} ± {}",
        est.mean,
        est.std_error
    );
}

#[test]
fn a_reading_out_of_range_is_an_error_naming_the_site_and_the_value() {
    let err = sensor()
        .condition(values! { z => 300 })
        .enumerate()
        .unwrap_err();
    match &err {
        Error::OutOfRange {
            site,
            expected,
            value,
            ..
        } => {
            assert_eq!(site, "z");
            assert_eq!(*expected, "u8");
            assert_eq!(value, "300");
        }
        other => panic!("expected OutOfRange, got {other}"),
    }
    // A value of another kind is still a wrong type.
    let err = sensor()
        .condition(values! { z => true })
        .enumerate()
        .unwrap_err();
    assert!(matches!(err, Error::WrongType { .. }), "{err}");
}

#[test]
fn a_u8_categorical_refuses_more_entries_than_u8_has_values() {
    let probs = vec![1.0 / 300.0; 300];
    assert!(Categorical::<u8>::new(&probs).is_err());
    assert!(Categorical::<u16>::new(&probs).is_ok());
}
