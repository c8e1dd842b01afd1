//! The Adam optimiser (Kingma & Ba 2015).

use crate::error::{ConfigError, Result};

/// Adam's settings.
#[derive(Clone, Copy, Debug, PartialEq)]
#[non_exhaustive]
pub struct AdamConfig {
    /// Learning rate.
    pub lr: f64,
    /// Decay of the first moment.
    pub beta1: f64,
    /// Decay of the second moment.
    pub beta2: f64,
    /// Added to the root of the second moment.
    pub eps: f64,
}

setters!(AdamConfig {
    lr: f64,
    beta1: f64,
    beta2: f64,
    eps: f64
});

impl AdamConfig {
    /// Checks every setting.
    ///
    /// ```
    /// use cardespot::learn::AdamConfig;
    /// assert!(AdamConfig::default().validate().is_ok());
    /// let err = AdamConfig::default().beta1(2.0).validate().unwrap_err();
    /// assert!(err.to_string().contains("beta1"));
    /// ```
    ///
    /// # Errors
    /// [`ConfigError`] naming the first setting out of its domain: the learning rate must be
    /// positive and finite, β₁ and β₂ in [0, 1), ε positive and finite.
    pub fn validate(&self) -> Result<(), ConfigError> {
        let bad = |param: &'static str, reason: String| Err(ConfigError { param, reason });
        if !(self.lr.is_finite() && self.lr > 0.0) {
            return bad(
                "adam.lr",
                format!(
                    "the learning rate must be positive and finite, got {}",
                    self.lr
                ),
            );
        }
        for (param, b) in [("adam.beta1", self.beta1), ("adam.beta2", self.beta2)] {
            if !(0.0..1.0).contains(&b) {
                return bad(
                    param,
                    format!("a moment decay must lie in [0, 1) (default 0.9 / 0.999), got {b}"),
                );
            }
        }
        if !(self.eps.is_finite() && self.eps > 0.0) {
            return bad(
                "adam.eps",
                format!(
                    "ε must be positive and finite (default 1e-8), got {}",
                    self.eps
                ),
            );
        }
        Ok(())
    }
}

impl Default for AdamConfig {
    fn default() -> Self {
        AdamConfig {
            lr: 0.01,
            beta1: 0.9,
            beta2: 0.999,
            eps: 1e-8,
        }
    }
}

/// Adam's state for a vector of parameters.
#[derive(Clone, Debug, Default)]
pub struct Adam {
    m: Vec<f64>,
    v: Vec<f64>,
    t: i32,
}

impl Adam {
    /// A fresh optimiser.
    pub fn new() -> Self {
        Self::default()
    }

    /// One step of minimisation: `theta -= lr · m̂ / (√v̂ + ε)` for gradient `grad`.
    ///
    /// ```
    /// use cardespot::learn::{Adam, AdamConfig};
    /// // Minimise (x − 3)².
    /// let mut x = vec![0.0];
    /// let mut adam = Adam::new();
    /// let cfg = AdamConfig::default().lr(0.1);
    /// for _ in 0..2000 {
    ///     let g = vec![2.0 * (x[0] - 3.0)];
    ///     adam.step(&cfg, &mut x, &g);
    /// }
    /// assert!((x[0] - 3.0).abs() < 1e-3);
    /// ```
    pub fn step(&mut self, cfg: &AdamConfig, theta: &mut [f64], grad: &[f64]) {
        self.update(cfg, theta, grad, None);
    }

    /// [`Adam::step`] updating only the coordinates where `mask` is true (the others keep their
    /// value and moments, as PyTorch leaves parameters without a gradient).
    pub fn step_masked(
        &mut self,
        cfg: &AdamConfig,
        theta: &mut [f64],
        grad: &[f64],
        mask: &[bool],
    ) {
        self.update(cfg, theta, grad, Some(mask));
    }

    fn update(&mut self, cfg: &AdamConfig, theta: &mut [f64], grad: &[f64], mask: Option<&[bool]>) {
        if self.m.len() != theta.len() {
            self.m.resize(theta.len(), 0.0);
            self.v.resize(theta.len(), 0.0);
        }
        self.t += 1;
        let b1t = 1.0 - cfg.beta1.powi(self.t);
        let b2t = 1.0 - cfg.beta2.powi(self.t);
        for i in 0..theta.len() {
            if mask.is_some_and(|m| !m[i]) {
                continue;
            }
            let g = grad[i];
            self.m[i] = cfg.beta1 * self.m[i] + (1.0 - cfg.beta1) * g;
            self.v[i] = cfg.beta2 * self.v[i] + (1.0 - cfg.beta2) * g * g;
            let mh = self.m[i] / b1t;
            let vh = self.v[i] / b2t;
            theta[i] -= cfg.lr * mh / (vh.sqrt() + cfg.eps);
        }
    }
}
