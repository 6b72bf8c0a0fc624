//! RRT family (paper section III): prior paths for the directive force.
//!
//! The vehicle is modelled by a disc of its half-width (plus a margin) swept along
//! straight edges (`World::segment_collides`), as the paper plans prior paths "for the
//! vehicle's width"; the APF rollout later makes them drivable.
//!
//! - [`RrtSearch`]: one RRT tree (goal bias, step size, budgets) over a grid-accelerated tree.
//! - [`EllipticRrt`]: RRT repeated with elliptic sampling limits `C_{k+1} = C_k ∩ E_k` (Fig. 3, 6, 7).
//! - [`simplify_path`]: shortcutting (Fig. 8d -> 8e).
//! - [`StarSearch`]: RRT* and Informed RRT*, the anytime baselines.
//! - Planners: [`RrtPlanner`] (`rrt`), [`RrtStarPlanner`] (`rrt-star`),
//!   [`InformedRrtStarPlanner`] (`informed-rrt-star`).
//! - [`EllipticRrtSource`]: the built-in [`crate::optimize::bank::PriorPathSource`].
//! - [`RrtConnectSource`]: bidirectional RRT ([`rrt_connect`]), a source for worlds too large for a grid.

mod basic;
mod connect;
mod sampling;
mod setup;
mod simplify;
mod source;
mod star;
mod tree;

pub use basic::{EllipticRrt, LimitLength, RrtConfig, RrtIteration, RrtPlanner, RrtSearch, RrtStep, SearchState};
pub use connect::{rrt_connect, ConnectResult, RrtConnectSource};
pub use sampling::{Ellipse, SamplingRegion};
pub use simplify::{line_of_sight_reduce, random_shortcuts, simplify_path, Simplified};
pub use source::{prior_path_radius, EllipticRrtSource};
pub use star::{InformedRrtStarPlanner, RrtStarConfig, RrtStarPlanner, StarSearch};
pub use tree::Tree;
