use crate::error::{require_finite, Error, Num, Result};
use serde::{Deserialize, Serialize};

/// The one cost of a plan: a weighted sum of the three objectives of paper section IV
/// (length, safety, smoothness terms; formulas in docs/metrics.md). The GA's fitness,
/// the choice of the best plan and the reported `cost` are all this number.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Objective {
    /// Weights of the length, safety and smoothness terms.
    pub weights: [f64; 3],
}

impl Default for Objective {
    /// The paper's fitness: the plain sum of the three objectives.
    fn default() -> Self {
        Objective { weights: [1.0, 1.0, 1.0] }
    }
}

impl Objective {
    /// The cost of a plan with these objectives (lower is better).
    pub fn cost(&self, objectives: &[f64; 3]) -> f64 {
        let w = self.weights;
        w[0] * objectives[0] + w[1] * objectives[1] + w[2] * objectives[2]
    }

    /// Weights must be finite and non-negative, and not all zero (a cost that ranks
    /// nothing).
    pub fn validate(&self) -> Result<()> {
        for (name, w) in ["length", "safety", "smoothness"].iter().zip(self.weights) {
            require_finite(name, w)?;
            if w < 0.0 {
                return Err(Error::argument(*name, format!("weight must not be negative, got {}", Num(w))));
            }
        }
        if self.weights.iter().all(|w| *w == 0.0) {
            return Err(Error::argument("weights", "at least one objective weight must be positive"));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_default_is_the_papers_plain_sum() {
        let o = [1.25, 0.5, 0.125];
        assert_eq!(Objective::default().cost(&o), o.iter().sum::<f64>());
    }

    #[test]
    fn bad_weights_are_refused_with_the_term_named() {
        let e = Objective { weights: [1.0, -1.0, 0.0] }.validate().unwrap_err().to_string();
        assert!(e.contains("safety"), "{e}");
        assert!(Objective { weights: [0.0; 3] }.validate().is_err());
        assert!(Objective { weights: [f64::NAN, 1.0, 1.0] }.validate().is_err());
    }
}
