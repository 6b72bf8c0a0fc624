//! Reading and writing: scenario files (TOML / JSON), MovingAI maps, ROS map_server
//! maps, occupancy grids turned into obstacles, and atomic file writes.
//!
//! Formats are documented for users in `docs/scenario-format.md` and `docs/maps.md`.
//! Every reader rejects invalid input whole with one [`crate::Error::Invalid`]
//! naming the file, the field and the reason; every writer goes through
//! [`write_atomic`].

mod atomic;
mod grid;
mod movingai;
mod pgm;
mod rosmap;
mod scenario_file;
mod tree;

pub use atomic::write_atomic;
pub use grid::{
    grid_component_labels, grid_components, grid_to_obstacles, grid_world, outside_grid_shapes, Cell, CellRect,
    Connectivity, GridComponent, GridConversion, GridLimits, OccupancyGrid, UnknownCells, DEFAULT_MAX_GRID_CELLS,
};
pub use movingai::{
    choose_start_heading, load_movingai_map, load_movingai_map_with_limits, load_movingai_scen,
    movingai_goal_tolerance, movingai_scenario, movingai_task_scenario, parse_movingai_map, parse_movingai_scen,
    scen_cell_center, ScenTask, DEFAULT_MOVINGAI_RESOLUTION, START_HEADINGS,
};
pub use pgm::{parse_pgm, GrayImage};
pub use rosmap::{
    classify_pixel, load_ros_map, load_ros_map_with_limits, parse_ros_map_yaml, ros_map_grid, MapMode, RosMapMetadata,
};
pub use scenario_file::{
    load_scenario_file, load_scenario_file_with_events, load_vehicle, parse_scenario_file_str, parse_scenario_str,
    parse_vehicle_str, parse_world_update_str, save_scenario_file, save_scenario_file_with_events,
    scenario_file_to_json, scenario_file_to_toml, scenario_to_json, scenario_to_toml, Event, EventAction, MoveTarget,
    ScenarioFile, ScenarioFormat,
};
