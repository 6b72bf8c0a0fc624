//! The potential field's forces (paper eq. 2-5).
//!
//! `F = alpha * F_att + gamma * F_dir + sum_i beta_i * F_rep_i` where
//! - `F_att = s_G - s` (eq. 2), saturated beyond `attractive_saturation` metres so its
//!   magnitude stays comparable with the unit directive force far from the goal;
//! - `F_rep_i = (s - s_ob_i) / |s - s_ob_i|^4` (eq. 2), measured between the closest
//!   points of the vehicle footprint and obstacle i (so the whole car is pushed, not
//!   a point), with the distance floored at `min_distance` so the force stays finite
//!   at contact, and truncated beyond `cutoff` metres;
//! - `F_dir` the unit vector of the prior-path segment nearest to `s` under the
//!   elliptic distance of eq. 3, only that segment contributing (eq. 4-5).
//!
//! `s` is the centre of the footprint. Only the direction of `F` steers the vehicle
//! (see [`crate::vehicle::TransferFunction`]).

mod directive;
mod weights;

pub use directive::DirectiveForce;
pub use weights::Weights;

use crate::geometry::{Footprint, Pose, Vec2};
use crate::scenario::Scenario;
use crate::world::World;

/// Constants of the field that the optimiser does not tune.
#[derive(Clone, Debug, PartialEq)]
pub struct FieldConfig {
    /// Distance (m) beyond which the attractive force stops growing.
    pub attractive_saturation: f64,
    /// Obstacles farther than this from the footprint (m) exert no force.
    pub cutoff: f64,
    /// Floor on the footprint-obstacle distance (m) in the 1/d^3 magnitude.
    pub min_distance: f64,
    /// Prior paths are cut into pieces of at most this length (m) before eq. 3 is
    /// applied; see [`DirectiveForce::subdivided`].
    pub directive_max_segment: f64,
    /// The directive force is evaluated this far (m) ahead of the footprint centre
    /// along the heading, so a car that needs room to turn starts turning before a
    /// corner rather than after it. 0 evaluates it at `s` itself.
    pub directive_lookahead: f64,
    /// Lateral convergence length (m) of the directive force, see
    /// [`DirectiveForce::converging_at`]; 0 gives eq. 4 exactly.
    pub directive_lateral_length: f64,
}

impl Default for FieldConfig {
    /// With `cutoff = 10 m` a repulsive weight of 100 contributes at most
    /// 100 / 10^3 = 0.1 at the cut, 1 % of the saturated attraction (10 m x alpha = 1).
    fn default() -> Self {
        FieldConfig { attractive_saturation: 10.0, cutoff: 10.0, min_distance: 0.05, directive_max_segment: 5.0, directive_lookahead: 3.0, directive_lateral_length: 3.0 }
    }
}

/// The three force components at one state, before weighting by [`Weights`]
/// except for the repulsive sum (which needs per-obstacle weights).
#[derive(Clone, Copy, Debug, Default)]
pub struct ForceComponents {
    pub attractive: Vec2,
    pub directive: Vec2,
    /// Already weighted by each obstacle's beta_i.
    pub repulsive: Vec2,
    /// Signed footprint clearance to the nearest obstacle within the cutoff (cutoff if none).
    pub clearance: f64,
}

/// A potential field over a world, for one goal, one set of weights and an optional prior path.
#[derive(Clone, Debug)]
pub struct ForceField<'a> {
    world: &'a World,
    footprint: Footprint,
    goal: Vec2,
    weights: &'a Weights,
    directive: Option<&'a DirectiveForce>,
    config: FieldConfig,
}

impl<'a> ForceField<'a> {
    pub fn new(
        world: &'a World,
        footprint: Footprint,
        goal: Vec2,
        weights: &'a Weights,
        directive: Option<&'a DirectiveForce>,
        config: FieldConfig,
    ) -> Self {
        ForceField { world, footprint, goal, weights, directive, config }
    }

    pub fn footprint(&self) -> &Footprint {
        &self.footprint
    }

    /// Attractive force at point `s` (eq. 2, saturated).
    pub fn attractive_at(&self, s: Vec2) -> Vec2 {
        let d = self.goal - s;
        let len = d.length();
        if len > self.config.attractive_saturation && len > 0.0 {
            d * (self.config.attractive_saturation / len)
        } else {
            d
        }
    }

    /// Components at the vehicle pose.
    pub fn components(&self, pose: &Pose) -> ForceComponents {
        let s = self.footprint.center(pose);
        let mut rep = Vec2::ZERO;
        let mut clearance = self.config.cutoff;
        let min_d = self.config.min_distance;
        let weights = self.weights;
        self.world.for_each_near(&self.footprint, pose, self.config.cutoff, |p| {
            clearance = clearance.min(p.distance);
            let d = p.distance.max(min_d);
            // eq. 2: (s - s_ob) / |s - s_ob|^4 = unit * d^-3
            rep += p.away * (weights.repulsive(p.index) / (d * d * d));
        });
        for c in self.footprint.corners(pose) {
            clearance = clearance.min(self.world.bounds().inner_distance(c));
        }
        let ahead = s + pose.heading() * self.config.directive_lookahead;
        let directive = self.directive.map(|d| d.converging_at(ahead, self.config.directive_lateral_length)).unwrap_or(Vec2::ZERO);
        ForceComponents { attractive: self.attractive_at(s), directive, repulsive: rep, clearance }
    }

    /// Total weighted force and the clearance at `pose`.
    pub fn force(&self, pose: &Pose) -> (Vec2, f64) {
        let c = self.components(pose);
        let f = c.attractive * self.weights.attractive + c.directive * self.weights.directive + c.repulsive;
        (f, c.clearance)
    }
}

/// Samples of the force components on a regular grid, for drawing (Fig. 8a, 8b, 8e).
#[derive(Clone, Debug, Default)]
pub struct FieldSamples {
    pub xs: Vec<f64>,
    pub ys: Vec<f64>,
    /// Row-major over (y, x): index `iy * xs.len() + ix`.
    pub attractive: Vec<[f64; 2]>,
    pub repulsive: Vec<[f64; 2]>,
    pub directive: Vec<[f64; 2]>,
    /// False where the vehicle footprint (heading +x) collides.
    pub free: Vec<bool>,
}

/// Samples the field of `scenario` with `weights` (and the directive force of
/// `prior`, if given) on an `nx` x `ny` grid over the bounds, with the vehicle
/// heading along +x at every sample.
pub fn sample_field(scenario: &Scenario, weights: &Weights, prior: Option<&[Vec2]>, nx: usize, ny: usize) -> FieldSamples {
    let b = scenario.world.bounds();
    let nx = nx.max(2);
    let ny = ny.max(2);
    let xs: Vec<f64> = (0..nx).map(|i| b.min[0] + b.width() * (i as f64 + 0.5) / nx as f64).collect();
    let ys: Vec<f64> = (0..ny).map(|j| b.min[1] + b.height() * (j as f64 + 0.5) / ny as f64).collect();
    let config = FieldConfig::default();
    let dir = prior.and_then(|p| DirectiveForce::subdivided(p, config.directive_max_segment));
    let fp = scenario.vehicle.footprint();
    let field = ForceField::new(&scenario.world, fp, scenario.task.goal.position(), weights, dir.as_ref(), config);
    let mut out = FieldSamples { xs: xs.clone(), ys: ys.clone(), ..Default::default() };
    for &y in &ys {
        for &x in &xs {
            // Place the footprint centre at (x, y).
            let pose = Pose::new(x - fp.offset, y, 0.0);
            let c = field.components(&pose);
            out.attractive.push([c.attractive.x * weights.attractive, c.attractive.y * weights.attractive]);
            out.repulsive.push([c.repulsive.x, c.repulsive.y]);
            out.directive.push([c.directive.x * weights.directive, c.directive.y * weights.directive]);
            out.free.push(!scenario.world.collides(&fp, &pose));
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::Shape;
    use crate::world::{Bounds, Obstacle};

    #[test]
    fn repulsion_is_finite_at_contact_and_points_away() {
        let w = World::new(
            Bounds::new(0.0, 0.0, 50.0, 50.0),
            vec![Obstacle::new(0, Shape::Rectangle { center: [25.0, 30.0], size: [10.0, 4.0], angle: 0.0 })],
        )
        .unwrap();
        let weights = Weights::uniform(1.0, 0.0, 10.0, 1);
        let fp = Footprint::new(4.0, 2.0, 0.0);
        let f = ForceField::new(&w, fp, Vec2::new(45.0, 5.0), &weights, None, FieldConfig::default());
        for y in [20.0, 25.0, 26.9, 27.0, 27.5, 28.5] {
            let c = f.components(&Pose::new(25.0, y, 0.0));
            assert!(c.repulsive.is_finite(), "y={y}");
            assert!(c.repulsive.y <= 0.0, "pushes down, y={y}: {:?}", c.repulsive);
        }
        // Closer means stronger (1/d^3).
        let far = f.components(&Pose::new(25.0, 22.0, 0.0)).repulsive.length();
        let near = f.components(&Pose::new(25.0, 26.0, 0.0)).repulsive.length();
        assert!((near / far - 125.0).abs() < 1e-6, "d = 1 m vs 5 m: {near} / {far}");
        // Beyond the cutoff nothing.
        assert_eq!(f.components(&Pose::new(25.0, 10.0, 0.0)).repulsive, Vec2::ZERO);
    }

    #[test]
    fn attraction_saturates() {
        let w = World::new(Bounds::new(0.0, 0.0, 100.0, 100.0), vec![]).unwrap();
        let weights = Weights::uniform(1.0, 0.0, 0.0, 0);
        let f = ForceField::new(&w, Footprint::new(1.0, 1.0, 0.0), Vec2::new(90.0, 50.0), &weights, None, FieldConfig::default());
        assert!((f.attractive_at(Vec2::new(10.0, 50.0)).length() - 10.0).abs() < 1e-12);
        assert!((f.attractive_at(Vec2::new(85.0, 50.0)) - Vec2::new(5.0, 0.0)).length() < 1e-12);
    }
}
