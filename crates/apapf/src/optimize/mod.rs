//! Optimisation: the one evaluator every planner is scored by, the prior-path bank,
//! and the genetic algorithm over force weights (paper section IV).

pub mod bank;
