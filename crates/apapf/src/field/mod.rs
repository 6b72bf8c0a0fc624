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
pub use weights::{PlanField, Weights, DEFAULT_DIRECTIVE, DEFAULT_REPULSIVE};

use crate::geometry::{Footprint, Pose, Vec2};
use crate::scenario::Scenario;
use crate::world::{Neighbourhood, World};
use std::cell::{Cell, RefCell};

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
    /// Metres per field length unit. Eq. 2 is not scale invariant (attraction grows
    /// with distance, repulsion falls with its cube), so distances enter the forces
    /// divided by this: a vehicle `k` times smaller in a world `k` times smaller sees
    /// the same force directions with the same weights. 1 for the paper car.
    pub length_scale: f64,
}

/// Floor (field length units) on the distance in a moving obstacle's repulsion, see
/// [`ForceField::moving_repulsion`].
pub const MOVING_MIN_DISTANCE: f64 = 1.0;

/// The paper car's length (m): the vehicle size the default constants are for.
pub const REFERENCE_VEHICLE_LENGTH: f64 = 5.0;

impl Default for FieldConfig {
    /// With `cutoff = 10 m` a repulsive weight of 100 contributes at most
    /// 100 / 10^3 = 0.1 at the cut, 1 % of the saturated attraction (10 m x alpha = 1).
    fn default() -> Self {
        FieldConfig {
            attractive_saturation: 10.0,
            cutoff: 10.0,
            min_distance: 0.05,
            directive_max_segment: 5.0,
            directive_lookahead: 3.0,
            directive_lateral_length: 3.0,
            length_scale: 1.0,
        }
    }
}

impl FieldConfig {
    /// The defaults scaled to `vehicle`: every length times `vehicle.length / 5 m`
    /// (the paper car gets the defaults exactly), so a 0.5 m robot on a 5 cm grid
    /// feels obstacles within 1 m, not 10 m, and plans like the car does at its scale.
    pub fn for_vehicle(vehicle: &crate::vehicle::Vehicle) -> Self {
        let d = FieldConfig::default();
        let k = vehicle.length / REFERENCE_VEHICLE_LENGTH;
        if !(k.is_finite() && k > 0.0) {
            return d;
        }
        FieldConfig {
            attractive_saturation: d.attractive_saturation * k,
            cutoff: d.cutoff * k,
            min_distance: d.min_distance * k,
            directive_max_segment: d.directive_max_segment * k,
            directive_lookahead: d.directive_lookahead * k,
            directive_lateral_length: d.directive_lateral_length * k,
            length_scale: k,
        }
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
    /// The obstacles near the last query, shared by the next ones (a rollout's
    /// consecutive poses are 0.5 m apart); does not change any force.
    hood: RefCell<Neighbourhood>,
    /// The prior-path segment nearest the last query's look-ahead point: where the
    /// next query's search starts ([`DirectiveForce::converging_from`], whose result
    /// does not depend on it).
    segment_hint: Cell<usize>,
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
        ForceField {
            world,
            footprint,
            goal,
            weights,
            directive,
            config,
            hood: RefCell::default(),
            segment_hint: Cell::new(usize::MAX),
        }
    }

    pub fn footprint(&self) -> &Footprint {
        &self.footprint
    }

    /// Attractive force at point `s` (eq. 2, saturated), in field length units.
    pub fn attractive_at(&self, s: Vec2) -> Vec2 {
        let d = self.goal - s;
        let len = d.length();
        let a = if len > self.config.attractive_saturation && len > 0.0 {
            d * (self.config.attractive_saturation / len)
        } else {
            d
        };
        // Dividing by a length scale of 1 is exact, so the paper car's forces are unchanged.
        a / self.config.length_scale
    }

    /// Components at the vehicle pose.
    pub fn components(&self, pose: &Pose) -> ForceComponents {
        self.components_heading(pose, pose.heading())
    }

    /// As [`ForceField::components`], given the pose's heading vector
    /// `heading = pose.heading()` (a rollout has it from the transfer function).
    pub fn components_heading(&self, pose: &Pose, heading: Vec2) -> ForceComponents {
        // The footprint at the pose, with its heading's cosine and sine computed once.
        let rect = self.footprint.oriented_box_heading(pose, heading);
        let s = rect.center;
        let mut rep = Vec2::ZERO;
        let mut clearance = self.config.cutoff;
        let min_d = self.config.min_distance;
        let unit = self.config.length_scale;
        let weights = self.weights;
        let mut hood = self.hood.borrow_mut();
        self.world.for_each_separation_box(&mut hood, &rect, self.config.cutoff, |index, distance, away| {
            clearance = clearance.min(distance);
            let d = distance.max(min_d) / unit;
            // eq. 2: (s - s_ob) / |s - s_ob|^4 = unit * d^-3
            rep += away * (weights.repulsive(index) / (d * d * d));
        });
        for c in rect.corners() {
            clearance = clearance.min(self.world.bounds().inner_distance(c));
        }
        let ahead = s + rect.axis * self.config.directive_lookahead;
        let directive = match self.directive {
            Some(d) => {
                let (v, i) = d.converging_from(ahead, self.config.directive_lateral_length, self.segment_hint.get());
                self.segment_hint.set(i);
                v
            }
            None => Vec2::ZERO,
        };
        ForceComponents { attractive: self.attractive_at(s), directive, repulsive: rep, clearance }
    }

    /// Total weighted force and the clearance at `pose`.
    pub fn force(&self, pose: &Pose) -> (Vec2, f64) {
        self.force_heading(pose, pose.heading())
    }

    /// As [`ForceField::force`], given `heading = pose.heading()`.
    pub fn force_heading(&self, pose: &Pose, heading: Vec2) -> (Vec2, f64) {
        let c = self.components_heading(pose, heading);
        let f = c.attractive * self.weights.attractive + c.directive * self.weights.directive + c.repulsive;
        (f, c.clearance)
    }

    /// As [`ForceField::force`] for a vehicle that reaches `pose` at time `t`: the
    /// moving obstacles repel too, from where they will be then
    /// ([`ForceField::moving_repulsion`]). The clearance stays the static one: whether
    /// the car meets a moving obstacle depends on its speed, which the speed profile
    /// chooses afterwards.
    pub fn force_at(&self, pose: &Pose, t: f64) -> (Vec2, f64) {
        let (f, clearance) = self.force(pose);
        (f + self.moving_repulsion(pose, t), clearance)
    }

    /// Eq. 2's repulsion of each moving obstacle at its predicted position at time
    /// `t`, weighted by its beta (moving obstacle `j` has weight index `m + j` after the
    /// world's `m` static obstacles), and pointing straight across the vehicle's
    /// heading, away from the side the obstacle's centre is on (to the right when it is
    /// dead ahead, as traffic keeps right). Across, it moves the path aside (around an
    /// oncoming or a parked car); along, it would turn the car round in front of a car
    /// it can simply wait for, and waiting and following are the speed profile's job.
    /// A prediction is only as good as the assumed speed, so the distance is floored
    /// at [`MOVING_MIN_DISTANCE`] (field units) and the push saturates there, also
    /// where the car would drive through the obstacle at cruise speed.
    pub fn moving_repulsion(&self, pose: &Pose, t: f64) -> Vec2 {
        let moving = self.world.moving();
        if moving.is_empty() {
            return Vec2::ZERO;
        }
        let first = self.world.obstacles().len();
        let unit = self.config.length_scale;
        let heading = pose.heading();
        let left = Vec2::new(-heading.y, heading.x);
        let centre = self.footprint.center(pose);
        let mut rep = Vec2::ZERO;
        for (j, m) in moving.iter().enumerate() {
            let Some((distance, _)) = m.separation(&self.footprint, pose, t, self.config.cutoff) else {
                continue;
            };
            let Some(at) = m.position_at(t) else { continue };
            let side = (at - centre).dot(left);
            let across = if side >= 0.0 { -left } else { left };
            let d = (distance / unit).max(MOVING_MIN_DISTANCE);
            rep += across * (self.weights.repulsive(first + j) / (d * d * d));
        }
        rep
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
pub fn sample_field(
    scenario: &Scenario,
    weights: &Weights,
    prior: Option<&[Vec2]>,
    nx: usize,
    ny: usize,
) -> FieldSamples {
    let b = scenario.world.bounds();
    let nx = nx.max(2);
    let ny = ny.max(2);
    let xs: Vec<f64> = (0..nx).map(|i| b.min[0] + b.width() * (i as f64 + 0.5) / nx as f64).collect();
    let ys: Vec<f64> = (0..ny).map(|j| b.min[1] + b.height() * (j as f64 + 0.5) / ny as f64).collect();
    let config = FieldConfig::for_vehicle(&scenario.problem.vehicle);
    let dir = prior.and_then(|p| DirectiveForce::subdivided(p, config.directive_max_segment));
    let fp = scenario.problem.vehicle.footprint();
    let field =
        ForceField::new(&scenario.world, fp, scenario.problem.task.goal.position(), weights, dir.as_ref(), config);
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
    fn a_moving_obstacle_repels_across_the_heading_from_where_it_will_be() {
        use crate::world::{MovingObstacle, Trajectory};
        let mut w = World::new(Bounds::new(0.0, 0.0, 100.0, 40.0), vec![]).unwrap();
        // A car driving toward us along y = 23, 3 m left of our line.
        let car = Shape::Rectangle { center: [0.0, 0.0], size: [4.0, 2.0], angle: 0.0 };
        let traj = Trajectory::ConstantVelocity { start: [90.0, 23.0, std::f64::consts::PI], velocity: [-5.0, 0.0] };
        w.set_moving(vec![MovingObstacle::new(7, car, traj).unwrap()]).unwrap();
        let weights = Weights::uniform(1.0, 0.0, 20.0, 0);
        let f = ForceField::new(
            &w,
            Footprint::new(4.0, 2.0, 0.0),
            Vec2::new(95.0, 20.0),
            &weights,
            None,
            FieldConfig::default(),
        );
        let ego = Pose::new(50.0, 20.0, 0.0);
        assert_eq!(f.moving_repulsion(&ego, 0.0), Vec2::ZERO, "40 m away at t = 0");
        // At t = 7 s their nearest corners are 1 m apart along x and 1 m across: pushed
        // right, and not backwards.
        let r = f.moving_repulsion(&ego, 7.0);
        assert!(r.y < 0.0 && r.x.abs() < 1e-12, "{r:?}");
        assert!((r.length() - 20.0 / 2f64.sqrt().powi(3)).abs() < 1e-9, "eq. 2 at the corners' sqrt(2) m");
        // Driving through where it will be: saturated, still across.
        let inside = f.moving_repulsion(&Pose::new(55.0, 22.0, 0.0), 7.0);
        assert!((inside - Vec2::new(0.0, -20.0)).length() < 1e-9, "{inside:?}");
        let (with, _) = f.force_at(&ego, 7.0);
        let (without, _) = f.force(&ego);
        assert!((with - without - r).length() < 1e-12);
    }

    #[test]
    fn attraction_saturates() {
        let w = World::new(Bounds::new(0.0, 0.0, 100.0, 100.0), vec![]).unwrap();
        let weights = Weights::uniform(1.0, 0.0, 0.0, 0);
        let f = ForceField::new(
            &w,
            Footprint::new(1.0, 1.0, 0.0),
            Vec2::new(90.0, 50.0),
            &weights,
            None,
            FieldConfig::default(),
        );
        assert!((f.attractive_at(Vec2::new(10.0, 50.0)).length() - 10.0).abs() < 1e-12);
        assert!((f.attractive_at(Vec2::new(85.0, 50.0)) - Vec2::new(5.0, 0.0)).length() < 1e-12);
    }

    #[test]
    fn a_scaled_vehicle_in_a_scaled_world_feels_the_same_force_directions() {
        use crate::vehicle::Vehicle;
        let car = Vehicle::paper_car();
        let k = 0.1;
        let robot = Vehicle {
            length: car.length * k,
            width: car.width * k,
            wheelbase: car.wheelbase * k,
            rear_overhang: car.rear_overhang * k,
            ..car.clone()
        };
        let world = |k: f64| {
            World::new(
                Bounds::new(0.0, 0.0, 100.0 * k, 60.0 * k),
                vec![
                    Obstacle::new(
                        0,
                        Shape::Rectangle { center: [50.0 * k, 38.0 * k], size: [12.0 * k, 8.0 * k], angle: 0.3 },
                    ),
                    Obstacle::new(1, Shape::Circle { center: [70.0 * k, 22.0 * k], radius: 4.0 * k }),
                ],
            )
            .unwrap()
        };
        let (big, small) = (world(1.0), world(k));
        let prior = [Vec2::new(5.0, 30.0), Vec2::new(45.0, 25.0), Vec2::new(95.0, 30.0)];
        let small_prior: Vec<Vec2> = prior.iter().map(|p| *p * k).collect();
        let (cb, cs) = (FieldConfig::for_vehicle(&car), FieldConfig::for_vehicle(&robot));
        assert_eq!(cb, FieldConfig::default(), "the paper car gets the defaults");
        let db = DirectiveForce::subdivided(&prior, cb.directive_max_segment).unwrap();
        let ds = DirectiveForce::subdivided(&small_prior, cs.directive_max_segment).unwrap();
        let weights = Weights::uniform(1.0, 2.0, 30.0, 2);
        let fb = ForceField::new(&big, car.footprint(), Vec2::new(95.0, 30.0), &weights, Some(&db), cb);
        let fs = ForceField::new(&small, robot.footprint(), Vec2::new(95.0, 30.0) * k, &weights, Some(&ds), cs);
        for (x, y, th) in
            [(10.0, 30.0, 0.0), (40.0, 27.0, 0.2), (55.0, 30.0, -0.1), (66.0, 24.0, 0.5), (85.0, 31.0, 0.0)]
        {
            let (a, _) = fb.force(&Pose::new(x, y, th));
            let (b, _) = fs.force(&Pose::new(x * k, y * k, th));
            assert!(
                a.length() > 0.0 && (a.normalize() - b.normalize()).length() < 1e-9,
                "at ({x}, {y}): {a:?} vs {b:?}"
            );
            assert!((a.length() - b.length()).abs() < 1e-9 * a.length(), "same magnitude in field units");
        }
    }
}
