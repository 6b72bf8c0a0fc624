use serde::{Deserialize, Serialize};

/// Force weights: the genetic algorithm's chromosome (paper section IV):
/// the attractive coefficient alpha, the directive coefficient gamma and one
/// repulsive coefficient beta_i per obstacle (by index in the world).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Weights {
    pub attractive: f64,
    pub directive: f64,
    /// beta_i for obstacle index i; obstacles past the end use `default_repulsive`.
    pub repulsive: Vec<f64>,
    pub default_repulsive: f64,
}

/// Repulsive coefficient beta of every obstacle before optimisation (naive APF and
/// APA-APF alike).
pub const DEFAULT_REPULSIVE: f64 = 20.0;

/// APA-APF's directive coefficient gamma before optimisation: the directive force
/// (a unit vector) must dominate the saturated attraction (at most 10 alpha).
pub const DEFAULT_DIRECTIVE: f64 = 200.0;

impl Weights {
    /// Same beta for all `n` obstacles.
    pub fn uniform(attractive: f64, directive: f64, repulsive: f64, n: usize) -> Self {
        Weights { attractive, directive, repulsive: vec![repulsive; n], default_repulsive: repulsive }
    }

    /// Naive-APF defaults (no directive force): alpha 1, beta 20 for every obstacle.
    pub fn naive_default(n: usize) -> Self {
        Self::uniform(1.0, 0.0, DEFAULT_REPULSIVE, n)
    }

    /// APA-APF defaults: alpha 1, gamma 200, beta 20: the directive force (unit
    /// vector) dominates the saturated attraction (at most 10 alpha), so the vehicle
    /// follows the prior path rather than the straight line to the goal.
    pub fn apa_default(n: usize) -> Self {
        Self::uniform(1.0, DEFAULT_DIRECTIVE, DEFAULT_REPULSIVE, n)
    }

    #[inline]
    pub fn repulsive(&self, index: usize) -> f64 {
        self.repulsive.get(index).copied().unwrap_or(self.default_repulsive)
    }

    pub fn is_finite(&self) -> bool {
        self.attractive.is_finite()
            && self.directive.is_finite()
            && self.default_repulsive.is_finite()
            && self.repulsive.iter().all(|b| b.is_finite())
    }

    /// Checks all weights are finite and non-negative.
    pub fn validate(&self) -> crate::Result<()> {
        let check = |name: &str, v: f64| -> crate::Result<()> {
            if !v.is_finite() || v < 0.0 {
                return Err(crate::Error::argument(
                    name,
                    format!("must be a finite non-negative number, got {}", crate::error::Num(v)),
                ));
            }
            Ok(())
        };
        check("weights.attractive", self.attractive)?;
        check("weights.directive", self.directive)?;
        check("weights.default_repulsive", self.default_repulsive)?;
        for (i, b) in self.repulsive.iter().enumerate() {
            check(&format!("weights.repulsive[{i}]"), *b)?;
        }
        Ok(())
    }
}
