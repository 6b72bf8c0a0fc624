//! Optimisation: the one evaluator every planner is scored by, the prior-path bank,
//! and the genetic algorithm over force weights (paper section IV).

pub mod bank;
pub mod evaluator;
pub mod ga;
pub mod sweep;

pub use evaluator::{evaluate, evaluate_in, evaluate_known, resample, EvaluatorConfig, KnownClearances, Metrics};
