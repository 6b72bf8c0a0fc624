//! Reading and writing: scenario files (TOML / JSON), MovingAI maps, ROS map_server
//! maps, occupancy grids turned into obstacles, and atomic file writes.
//!
//! Formats are documented for users in `docs/scenario-format.md` and `docs/maps.md`.
//! Every reader rejects invalid input whole with one [`crate::Error::Invalid`]
//! naming the file, the field and the reason; every writer goes through
//! [`write_atomic`].

mod atomic;
mod grid;
mod scenario_file;
mod tree;

pub use atomic::write_atomic;
pub use grid::{
    grid_components, grid_to_obstacles, grid_world, outside_grid_shapes, Cell, CellRect, Connectivity, GridComponent,
    GridConversion, GridLimits, OccupancyGrid, UnknownCells, DEFAULT_MAX_GRID_CELLS,
};
pub use scenario_file::{
    load_scenario_file, load_scenario_file_with_events, parse_scenario_file_str, parse_scenario_str, save_scenario_file,
    save_scenario_file_with_events, scenario_file_to_json, scenario_file_to_toml, scenario_to_json, scenario_to_toml, Event,
    EventAction, MoveTarget, ScenarioFile, ScenarioFormat,
};
