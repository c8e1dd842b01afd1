//! Bad input gets a clear, typed error naming the site or parameter at fault.

use cardespot::effects::Assignment;
use cardespot::prelude::*;

#[model]
fn branchy(flag: bool) -> f64 {
    let c = sample!(Categorical::<usize>::new(&[0.2, 0.8])?);
    if flag {
        let extra = sample!(Bernoulli::new(0.5)?);
        if extra {
            return 1.0;
        }
    }
    c as f64
}

#[model]
fn continuous() -> f64 {
    let x = sample!(Normal::new(0.0, 1.0)?);
    x
}

#[model]
fn repeated(n: usize) -> usize {
    let mut total = 0;
    for _t in 0..n {
        // Every iteration uses the same index: a duplicate address at run time.
        let x = sample!([0] => UniformInt::new(2)?);
        total += x;
    }
    total
}

#[model]
fn observed(v: f64) -> f64 {
    let m = sample!(Categorical::<usize>::new(&[0.5, 0.5])?);
    let y = observe!(Uniform::new(m as f64, m as f64 + 1.0)?, v);
    y
}

#[test]
fn invalid_distribution_parameters_name_the_parameter() {
    let e = Categorical::<usize>::new(&[0.5, -0.1, 0.6]).unwrap_err();
    assert!(e.to_string().contains("probs[1]"), "{e}");
    let e = Normal::new(0.0, 0.0).unwrap_err();
    assert!(e.to_string().contains("scale"), "{e}");
    let e = Categorical::<usize>::new(&[0.5, 0.6]).unwrap_err();
    assert!(e.to_string().contains("from_weights"), "{e}");
}

#[test]
fn an_error_in_the_model_body_propagates_with_its_message() {
    #[model]
    fn bad_param(p: f64) -> bool {
        let b = sample!(Bernoulli::new(p)?);
        b
    }
    let e = bad_param(1.5).enumerate().unwrap_err();
    assert!(matches!(e, Error::InvalidParameter { .. }), "{e}");
    assert!(e.to_string().contains("Bernoulli"), "{e}");
}

#[test]
fn a_misspelt_site_is_an_error_with_a_suggestion() {
    let e = branchy(false)
        .condition(values! { cc => 1usize })
        .enumerate()
        .unwrap_err();
    assert!(matches!(e, Error::UnknownSite { .. }), "{e}");
    let msg = e.to_string();
    assert!(
        msg.contains("`cc`") && msg.contains("did you mean `c`"),
        "{msg}"
    );
    let e = branchy(false)
        .intervene(values! { "c[2]" => 1usize })
        .enumerate()
        .unwrap_err();
    assert!(e.to_string().contains("has no index"), "{e}");
}

#[test]
fn a_site_never_visited_is_an_error_after_the_run() {
    // `extra` exists, but only when `flag` is true.
    let e = branchy(false)
        .condition(values! { extra => true })
        .enumerate()
        .unwrap_err();
    assert!(matches!(e, Error::SiteNotVisited { .. }), "{e}");
    assert!(e.to_string().contains("`extra`"), "{e}");
    // With the flag on it is visited and fine.
    let q = branchy(true)
        .condition(values! { extra => true })
        .enumerate()
        .unwrap();
    assert!((q.probability(|v| *v == 1.0) - 1.0).abs() < 1e-12);
    // An index the loop never reaches.
    let e = repeated(0)
        .condition(values! { "x[0]" => 1usize })
        .importance(10, 1)
        .unwrap_err();
    assert!(e.to_string().contains("x[0]"), "{e}");
}

#[test]
fn a_value_of_the_wrong_type_is_an_error_naming_the_site() {
    let e = branchy(false)
        .condition(values! { c => 0.5 })
        .enumerate()
        .unwrap_err();
    assert!(matches!(e, Error::WrongType { .. }), "{e}");
    let msg = e.to_string();
    assert!(
        msg.contains("`c`") && msg.contains("usize") && msg.contains("f64"),
        "{msg}"
    );
}

#[test]
fn evidence_of_probability_zero_is_an_error_naming_the_site() {
    // y = 5 is outside both Uniform(0,1) and Uniform(1,2).
    let e = observed(5.0).enumerate().unwrap_err();
    assert!(matches!(e, Error::ZeroEvidence { .. }), "{e}");
    assert!(e.to_string().contains("`y`"), "{e}");
    let e = observed(5.0).importance(100, 3).unwrap_err();
    assert!(e.to_string().contains("`y`"), "{e}");
    let e = branchy(false)
        .condition(values! { c => 7usize })
        .enumerate()
        .unwrap_err();
    assert!(e.to_string().contains("`c`"), "{e}");
    // Positive evidence is fine and exact: p(y = 0.5) = 0.5 · 1.
    let q = observed(0.5).enumerate().unwrap();
    assert!((q.evidence() - 0.5).abs() < 1e-12);
}

#[test]
fn enumerating_an_infinite_support_is_an_error_naming_the_site() {
    let e = continuous().enumerate().unwrap_err();
    assert!(matches!(e, Error::InfiniteSupport { .. }), "{e}");
    assert!(
        e.to_string().contains("`x`") && e.to_string().contains("Normal"),
        "{e}"
    );
    // Conditioned, it no longer needs enumerating.
    let q = continuous()
        .condition(values! { x => 0.0 })
        .enumerate()
        .unwrap();
    let expected = -0.5 * (2.0 * std::f64::consts::PI).ln();
    assert!((q.log_evidence() - expected).abs() < 1e-12);
}

#[test]
fn a_duplicate_address_at_run_time_is_an_error() {
    let e = repeated(2).enumerate().unwrap_err();
    assert!(matches!(e, Error::DuplicateAddress { .. }), "{e}");
    assert!(e.to_string().contains("x[0]"), "{e}");
}

#[test]
fn a_conditioned_address_visited_twice_is_an_error_without_recording() {
    // Recording nothing, no trace sees the repeat; the condition does, where it would
    // otherwise weigh the evidence twice. Lenient or strict, by enumeration or by sampling.
    let none =
        cardespot::infer::EnumerateOptions::default().record(cardespot::infer::Record::Nothing);
    for lenient in [false, true] {
        let c = repeated(2).condition(values! { "x[0]" => 1usize });
        let c = if lenient { c.lenient() } else { c };
        let e = cardespot::infer::enumerate_with(&c, none.clone()).unwrap_err();
        assert!(
            matches!(&e, Error::DuplicateAddress { site } if site == "x[0]"),
            "{e}"
        );
        let opts = cardespot::infer::ImportanceOptions::default()
            .particles(10)
            .seed(1)
            .record(cardespot::infer::Record::Nothing);
        let e = cardespot::infer::importance_with(&c, opts).unwrap_err();
        assert!(matches!(e, Error::DuplicateAddress { .. }), "{e}");
    }
    let e = repeated(2)
        .intervene(values! { "x[0]" => 1usize })
        .enumerate()
        .unwrap_err();
    assert!(matches!(e, Error::DuplicateAddress { .. }), "{e}");
    // Visited once per execution, over many executions, is fine.
    let q = repeated(1)
        .condition(values! { "x[0]" => 1usize })
        .enumerate()
        .unwrap();
    assert!((q.evidence() - 0.5).abs() < 1e-12);
}

#[test]
fn a_malformed_address_is_an_error() {
    let e = Assignment::new().with("x[a]", 1usize).unwrap_err();
    assert!(matches!(e, Error::BadAddress { .. }), "{e}");
    let e = cardespot::infer::importance(&continuous(), 0, 1).unwrap_err();
    assert!(e.to_string().contains("at least one particle"), "{e}");
}

#[test]
fn a_marginal_of_an_unknown_site_is_an_error() {
    let q = branchy(false).enumerate().unwrap();
    let e = q.marginal("nope").unwrap_err();
    assert!(e.to_string().contains("`nope`"), "{e}");
    let e = q.marginal("extra").unwrap_err();
    assert!(matches!(e, Error::SiteNotVisited { .. }), "{e}");
}

#[test]
fn lenient_handlers_allow_sites_that_are_not_visited() {
    let q = branchy(false)
        .condition(values! { extra => true })
        .lenient()
        .enumerate()
        .unwrap();
    assert!((q.evidence() - 1.0).abs() < 1e-12);
    // Misspelt names are still errors.
    let e = branchy(false)
        .condition(values! { extr => true })
        .lenient()
        .enumerate()
        .unwrap_err();
    assert!(matches!(e, Error::UnknownSite { .. }), "{e}");
}
