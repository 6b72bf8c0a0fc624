use super::super::rollout::RolloutConfig;
use crate::optimize::ga::GaConfig;
use crate::optimize::EvaluatorConfig;
use crate::planner::prior::PriorKind;
use crate::planner::rrt::RrtConfig;

/// Parameters of the APA-APF planner.
#[derive(Clone, Debug)]
pub struct ApaApfConfig {
    pub ga: GaConfig,
    pub rollout: RolloutConfig,
    /// Prior-path generator settings; `margin` keeps prior paths away from walls
    /// so a car, not just a disc of its width, can follow them (1 m by default, for
    /// the paper car; [`ApaApfConfig::for_vehicle`] scales it to another vehicle).
    pub rrt: RrtConfig,
    /// Which generator fills the bank (`rrt`, the paper's, by default).
    pub prior: PriorKind,
    pub bank_capacity: usize,
    /// Path-generator iterations run before each generation (Fig. 4 interleaving).
    pub rrt_iterations_per_generation: usize,
    /// Stop generating prior paths after this many iterations (the bank is full of
    /// near-shortest paths by then).
    pub max_rrt_iterations: usize,
    pub evaluator: EvaluatorConfig,
    /// Worker threads for evaluations (1: everything on the calling thread). The
    /// default is one per available core ([`default_threads`]); the plan does not
    /// depend on it (each individual has its own random stream).
    pub threads: usize,
}

impl Default for ApaApfConfig {
    fn default() -> Self {
        ApaApfConfig {
            ga: GaConfig::default(),
            rollout: RolloutConfig::default(),
            rrt: RrtConfig { margin: 1.0, ..RrtConfig::default() },
            prior: PriorKind::Rrt,
            bank_capacity: 100,
            rrt_iterations_per_generation: 1,
            max_rrt_iterations: 30,
            evaluator: EvaluatorConfig::default(),
            threads: default_threads(),
        }
    }
}

/// One worker per core the process may use (1 if that cannot be told).
pub fn default_threads() -> usize {
    std::thread::available_parallelism().map_or(1, |n| n.get())
}

/// Prior-path margin per metre of the vehicle's half-width: the defaults' 1 m for the
/// paper car's 1.25 m, so a 0.4 m wide robot keeps 0.16 m and still fits corridors
/// a car-sized margin would close.
pub const PRIOR_MARGIN_PER_HALF_WIDTH: f64 = 0.8;

impl ApaApfConfig {
    /// The defaults scaled to `vehicle`: the prior-path margin
    /// ([`PRIOR_MARGIN_PER_HALF_WIDTH`]), the field and roll-out lengths
    /// ([`RolloutConfig::for_vehicle`]) and the RRT's step and goal tolerance;
    /// `default()` is this for the paper car.
    pub fn for_vehicle(vehicle: &crate::vehicle::Vehicle) -> Self {
        let mut c = ApaApfConfig { rollout: RolloutConfig::for_vehicle(vehicle), ..ApaApfConfig::default() };
        c.rrt.margin = PRIOR_MARGIN_PER_HALF_WIDTH * 0.5 * vehicle.width;
        // The prior-path RRT's step and goal tolerance follow the field's length unit.
        let k = c.rollout.field.length_scale;
        c.rrt.step_size *= k;
        c.rrt.goal_tolerance *= k;
        c
    }
}
