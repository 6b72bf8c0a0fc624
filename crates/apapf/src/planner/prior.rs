//! Which prior-path generator APA-APF uses (`--prior auto|grid|rrt|rrt-connect`).

use crate::error::{Error, Result};
use crate::optimize::bank::PriorPathSource;
use crate::planner::route::{GridRouteConfig, GridRouteSource};
use crate::planner::rrt::{EllipticRrtSource, RrtConfig, RrtConnectSource};
use crate::scenario::Scenario;
use crate::world::ClearanceMap;

/// The prior-path generator.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum PriorKind {
    /// `grid` when the clearance map keeps cells of at most [`MAX_GRID_CELL_PER_WIDTH`]
    /// vehicle widths within its memory budget, else `rrt-connect`.
    #[default]
    Auto,
    /// Routes on the clearance map ([`GridRouteSource`]).
    Grid,
    /// RRT with elliptic limits, the paper's generator ([`EllipticRrtSource`]).
    Rrt,
    /// Bidirectional RRT ([`RrtConnectSource`]), for worlds too large for a fine grid.
    RrtConnect,
}

/// Coarsest clearance-map cell (in vehicle widths) for which `auto` picks `grid`:
/// beyond it, off the grid, the map's rasterisation (conservative by up to a cell
/// diagonal) closes doors the car fits.
pub const MAX_GRID_CELL_PER_WIDTH: f64 = 0.5;

impl PriorKind {
    pub const NAMES: [&'static str; 4] = ["auto", "grid", "rrt", "rrt-connect"];

    pub fn as_str(&self) -> &'static str {
        match self {
            PriorKind::Auto => "auto",
            PriorKind::Grid => "grid",
            PriorKind::Rrt => "rrt",
            PriorKind::RrtConnect => "rrt-connect",
        }
    }

    /// `Auto` resolved for `scenario` (see [`PriorKind::Auto`]); other kinds unchanged.
    pub fn resolve(self, scenario: &Scenario) -> PriorKind {
        match self {
            PriorKind::Auto => {
                let cell = ClearanceMap::cell_size_for(&scenario.world, &scenario.problem.vehicle);
                if cell <= MAX_GRID_CELL_PER_WIDTH * scenario.problem.vehicle.width {
                    PriorKind::Grid
                } else {
                    PriorKind::RrtConnect
                }
            }
            other => other,
        }
    }
}

impl std::fmt::Display for PriorKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

impl std::str::FromStr for PriorKind {
    type Err = Error;

    fn from_str(s: &str) -> Result<Self> {
        match s {
            "auto" => Ok(PriorKind::Auto),
            "grid" => Ok(PriorKind::Grid),
            "rrt" => Ok(PriorKind::Rrt),
            "rrt-connect" => Ok(PriorKind::RrtConnect),
            other => Err(Error::argument(
                "prior",
                format!("unknown prior-path generator '{other}' (known: {})", PriorKind::NAMES.join(", ")),
            )),
        }
    }
}

/// The prior-path source of `kind` for `scenario`, seeded with `seed` (the grid
/// source is deterministic and ignores it). `rrt` configures both RRTs; its
/// `margin` is the grid source's margin too.
///
/// # Errors
/// When `rrt` is invalid, or the clearance map cannot be built.
pub fn prior_source(
    kind: PriorKind,
    scenario: &Scenario,
    seed: u64,
    rrt: &RrtConfig,
) -> Result<Box<dyn PriorPathSource>> {
    Ok(match kind.resolve(scenario) {
        PriorKind::Grid => {
            let config = GridRouteConfig { margin: rrt.margin, ..GridRouteConfig::default() };
            Box::new(GridRouteSource::for_scenario(scenario, config)?)
        }
        PriorKind::Rrt => Box::new(EllipticRrtSource::for_scenario(scenario, rrt.clone(), seed)?),
        PriorKind::RrtConnect | PriorKind::Auto => {
            Box::new(RrtConnectSource::for_scenario(scenario, rrt.clone(), seed)?)
        }
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scenario::builtin;

    #[test]
    fn names_round_trip_and_unknown_names_are_errors() {
        for name in PriorKind::NAMES {
            assert_eq!(name.parse::<PriorKind>().unwrap().as_str(), name);
        }
        let e = "bfs".parse::<PriorKind>().unwrap_err().to_string();
        assert!(e.contains("prior") && e.contains("rrt-connect"), "{e}");
    }

    #[test]
    fn auto_picks_the_grid_on_a_city_and_every_kind_builds() {
        let s = builtin::load("trap").unwrap();
        assert_eq!(PriorKind::Auto.resolve(&s), PriorKind::Grid);
        for kind in [PriorKind::Auto, PriorKind::Grid, PriorKind::Rrt, PriorKind::RrtConnect] {
            let mut source = prior_source(kind, &s, 7, &RrtConfig { margin: 1.0, ..RrtConfig::default() }).unwrap();
            let (a, b) = (s.problem.task.start.position(), s.problem.task.goal.position());
            let path = source.next_path(&s.world, a, b).unwrap_or_else(|| panic!("{kind}: no path on trap"));
            assert_eq!((path[0], *path.last().unwrap()), (a, b), "{kind}");
        }
    }
}
