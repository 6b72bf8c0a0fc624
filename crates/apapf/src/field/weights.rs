use crate::geometry::Vec2;
use crate::world::{ObstacleId, World};
use serde::{Deserialize, Serialize};
use std::collections::HashMap;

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

/// The field a plan was rolled out in: its weights with each repulsive weight tied to
/// its obstacle's id (indices shift as obstacles come and go, ids do not) and the prior
/// path of its directive force (empty: none). A viewer draws the field of the plan it
/// shows with it, not the default weights.
#[derive(Clone, Debug, PartialEq)]
pub struct PlanField {
    pub attractive: f64,
    pub directive: f64,
    /// beta of every obstacle the plan knew, by id.
    pub repulsive: Vec<(ObstacleId, f64)>,
    /// beta of any obstacle the plan did not know.
    pub default_repulsive: f64,
    pub prior: Vec<Vec2>,
}

impl PlanField {
    /// The field of `weights` (indexed like `world`'s obstacles) and `prior`.
    pub fn new(weights: &Weights, world: &World, prior: Vec<Vec2>) -> Self {
        let repulsive = world.obstacles().iter().enumerate().map(|(i, o)| (o.id, weights.repulsive(i))).collect();
        PlanField {
            attractive: weights.attractive,
            directive: weights.directive,
            repulsive,
            default_repulsive: weights.default_repulsive,
            prior,
        }
    }

    /// The weights for `world`'s obstacles: each keeps its beta by id, obstacles the
    /// plan did not know get `default_repulsive`.
    pub fn weights_in(&self, world: &World) -> Weights {
        let by_id: HashMap<ObstacleId, f64> = self.repulsive.iter().copied().collect();
        let repulsive =
            world.obstacles().iter().map(|o| by_id.get(&o.id).copied().unwrap_or(self.default_repulsive)).collect();
        Weights {
            attractive: self.attractive,
            directive: self.directive,
            repulsive,
            default_repulsive: self.default_repulsive,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::Shape;
    use crate::world::{Bounds, Obstacle};

    fn world(ids: &[u64]) -> World {
        let obstacles = ids
            .iter()
            .map(|&i| Obstacle::new(i, Shape::Circle { center: [10.0 * i as f64, 50.0], radius: 2.0 }))
            .collect();
        World::new(Bounds::new(0.0, 0.0, 100.0, 100.0), obstacles).unwrap()
    }

    #[test]
    fn a_plan_field_keeps_each_beta_with_its_obstacle() {
        let weights =
            Weights { attractive: 1.0, directive: 14.0, repulsive: vec![5.0, 7.0, 9.0], default_repulsive: 7.0 };
        let field = PlanField::new(&weights, &world(&[1, 2, 3]), Vec::new());
        // Obstacle 1 removed, 4 added: the others keep their betas by id, not by index.
        let later = field.weights_in(&world(&[2, 3, 4]));
        assert_eq!(later.repulsive, vec![7.0, 9.0, 7.0]);
        assert_eq!((later.attractive, later.directive, later.default_repulsive), (1.0, 14.0, 7.0));
        assert_eq!(field.weights_in(&world(&[1, 2, 3])), weights);
    }
}
