//! Grid routes as a prior-path source: the best route first, then alternatives of
//! other homotopy, so the bank holds paths around different obstacles.

use super::simplify::overlap;
use super::{find_route, Penalty, Route, RouteCost, RouteSearch};
use crate::error::{require_finite, Error, Num, Result};
use crate::geometry::Vec2;
use crate::optimize::bank::PriorPathSource;
use crate::planner::rrt::prior_path_radius;
use crate::scenario::Scenario;
use crate::vehicle::Vehicle;
use crate::world::{ClearanceMap, World};

/// Settings of [`GridRouteSource`]. Distances in metres.
#[derive(Clone, Debug, PartialEq)]
pub struct GridRouteConfig {
    /// Added to the vehicle's half-width for the preferred disc (as the RRT's margin).
    pub margin: f64,
    /// Extra cost per metre next to walls (see [`RouteCost::weight`]).
    pub clearance_weight: f64,
    /// Alternatives offered after the best route.
    pub alternatives: usize,
    /// Weight added to cells within `penalty_width` of an earlier route.
    pub penalty: f64,
    /// Half-width of the band around earlier routes that costs `penalty` (0: twice
    /// the disc radius plus the turning radius).
    pub penalty_width: f64,
    /// A route is a near duplicate (and not offered) when at least this fraction of
    /// it lies within `penalty_width` of an earlier one.
    pub duplicate_overlap: f64,
}

impl Default for GridRouteConfig {
    fn default() -> Self {
        GridRouteConfig {
            margin: 1.0,
            clearance_weight: 1.0,
            alternatives: 8,
            penalty: 4.0,
            penalty_width: 0.0,
            duplicate_overlap: 0.7,
        }
    }
}

impl GridRouteConfig {
    /// Checks every field; errors name it.
    pub fn validate(&self) -> Result<()> {
        for (name, v) in [
            ("margin", self.margin),
            ("clearance_weight", self.clearance_weight),
            ("penalty", self.penalty),
            ("penalty_width", self.penalty_width),
        ] {
            require_finite(name, v)?;
            if v < 0.0 {
                return Err(Error::argument(name, format!("must not be negative, got {}", Num(v))));
            }
        }
        if !(0.0..=1.0).contains(&self.duplicate_overlap) {
            return Err(Error::argument(
                "duplicate_overlap",
                format!("must be in [0, 1], got {}", Num(self.duplicate_overlap)),
            ));
        }
        Ok(())
    }
}

/// [`PriorPathSource`] of routes on the vehicle's clearance map.
///
/// The first call builds the map; later calls update it locally when the world
/// changed ([`ClearanceMap::update`]), which also restarts the sequence of routes.
/// Call 1 returns the cheapest route for the preferred disc (half-width + margin),
/// or, when that disc fits nowhere, for the bare half-width (the car fits, if
/// narrowly); both first with half a cell diagonal of room ([`RouteCost::room`]),
/// then the bare half-width with none, where only centimetres are left on each
/// side. Each later call raises the cost of the cells near every earlier route
/// by `penalty` and searches again; a near duplicate raises it once more and tries
/// again, and after `alternatives` routes or a failed search the source answers
/// `None` (cheaply) until the world, start or goal changes.
#[derive(Clone, Debug)]
pub struct GridRouteSource {
    vehicle: Vehicle,
    radius: f64,
    config: GridRouteConfig,
    map: Option<ClearanceMap>,
    search: RouteSearch,
    penalty: Penalty,
    routes: Vec<Route>,
    ends: Option<(Vec2, Vec2)>,
    /// The disc radius the routes keep (the preferred one or the bare half-width).
    used_radius: Option<f64>,
    /// The room their cells keep beyond it ([`RouteCost::room`]).
    room: f64,
    /// The goal region's radius: a route may end within it where the disc does not
    /// fit at the goal point.
    goal_tolerance: f64,
    exhausted: bool,
}

impl GridRouteSource {
    /// A source for `vehicle` preferring a disc of `radius` (at least its half-width).
    ///
    /// # Errors
    /// When `radius` is below the half-width or not finite, or the config is invalid.
    pub fn new(vehicle: &Vehicle, radius: f64, config: GridRouteConfig) -> Result<Self> {
        config.validate()?;
        vehicle.validate()?;
        require_finite("radius", radius)?;
        if radius < 0.5 * vehicle.width {
            return Err(Error::argument(
                "radius",
                format!("must be at least the half-width {}, got {}", Num(0.5 * vehicle.width), Num(radius)),
            ));
        }
        Ok(GridRouteSource {
            vehicle: vehicle.clone(),
            radius,
            config,
            map: None,
            search: RouteSearch::default(),
            penalty: Penalty::default(),
            routes: Vec::new(),
            ends: None,
            used_radius: None,
            room: 0.0,
            goal_tolerance: 0.0,
            exhausted: false,
        })
    }

    /// A source for the scenario's vehicle with the preferred radius of
    /// [`prior_path_radius`] (the margin shrinks to what fits at start and goal),
    /// and the clearance map built now.
    ///
    /// # Errors
    /// As [`Self::new`] and [`ClearanceMap::for_vehicle`].
    pub fn for_scenario(scenario: &Scenario, config: GridRouteConfig) -> Result<Self> {
        let radius = prior_path_radius(&scenario.world, &scenario.problem, config.margin)
            .max(0.5 * scenario.problem.vehicle.width);
        let mut source = Self::new(&scenario.problem.vehicle, radius, config)?;
        source.goal_tolerance = scenario.problem.task.goal.tolerance;
        source.map = Some(ClearanceMap::for_vehicle(&scenario.world, &scenario.problem.vehicle)?);
        Ok(source)
    }

    /// The clearance map, once built.
    pub fn map(&self) -> Option<&ClearanceMap> {
        self.map.as_ref()
    }

    /// Routes offered since the world, start or goal last changed.
    pub fn routes(&self) -> &[Route] {
        &self.routes
    }

    /// The disc radius the offered routes keep free, once one was found.
    pub fn radius(&self) -> Option<f64> {
        self.used_radius
    }

    fn cost(&self, radius: f64, room: f64) -> RouteCost {
        RouteCost {
            radius,
            preferred: radius + self.vehicle.min_turning_radius(),
            weight: self.config.clearance_weight,
            turning_radius: self.vehicle.min_turning_radius(),
            goal_reach: self.goal_tolerance,
            room,
        }
    }

    fn band(&self, radius: f64) -> f64 {
        if self.config.penalty_width > 0.0 {
            self.config.penalty_width
        } else {
            2.0 * radius + self.vehicle.min_turning_radius()
        }
    }

    /// Brings the map up to date; true if anything the routes depend on changed.
    fn sync(&mut self, world: &World, start: Vec2, goal: Vec2) -> bool {
        let changed = match self.map.as_mut() {
            None => match ClearanceMap::for_vehicle(world, &self.vehicle) {
                Ok(m) => {
                    self.map = Some(m);
                    true
                }
                Err(_) => return true,
            },
            Some(m) => match m.update(world) {
                Ok(u) => u.changed_obstacles > 0,
                Err(_) => {
                    self.map = None;
                    true
                }
            },
        };
        let moved = self.ends != Some((start, goal));
        if changed || moved {
            self.ends = Some((start, goal));
            self.routes.clear();
            self.used_radius = None;
            self.exhausted = false;
            if let Some(m) = &self.map {
                self.penalty = Penalty::new(m);
            }
        }
        changed || moved
    }

    /// Adds `penalty` to every cell within about `band` of `points` (once per route):
    /// the cells under the polyline, dilated by `band / s` rings of 8-neighbours. The
    /// band only steers later searches away, so its square corners do no harm, and
    /// the work is proportional to the band's area, not to the route's bounding box.
    fn penalise(&mut self, points: &[Vec2], band: f64) {
        let Some(map) = &self.map else { return };
        let (cols, rows) = (map.cols(), map.rows());
        let mut mark = vec![false; cols * rows];
        let mut frontier = Vec::new();
        for seg in points.windows(2) {
            let n = ((seg[1] - seg[0]).length() / (0.5 * map.cell())).ceil().max(1.0) as usize;
            for k in 0..=n {
                let (c, r) = map.nearest_cell(seg[0] + (seg[1] - seg[0]) * (k as f64 / n as f64));
                let i = r * cols + c;
                if !mark[i] {
                    mark[i] = true;
                    frontier.push(i);
                }
            }
        }
        let mut band_cells = frontier.clone();
        for _ in 0..(band / map.cell()).ceil() as usize {
            let mut next = Vec::new();
            for &i in &frontier {
                let (c, r) = (i % cols, i / cols);
                for nr in r.saturating_sub(1)..=(r + 1).min(rows - 1) {
                    for nc in c.saturating_sub(1)..=(c + 1).min(cols - 1) {
                        let j = nr * cols + nc;
                        if !mark[j] {
                            mark[j] = true;
                            next.push(j);
                        }
                    }
                }
            }
            band_cells.extend_from_slice(&next);
            frontier = next;
        }
        self.penalty.add(map, &band_cells, self.config.penalty as f32);
    }

    fn search(&mut self, world: &World, start: Vec2, goal: Vec2, radius: f64) -> Option<Route> {
        let map = self.map.as_ref()?;
        let cost = self.cost(radius, self.room);
        find_route(map, world, start, goal, &cost, &self.penalty, &mut self.search)
    }
}

impl PriorPathSource for GridRouteSource {
    fn next_path(&mut self, world: &World, start: Vec2, goal: Vec2) -> Option<Vec<Vec2>> {
        self.sync(world, start, goal);
        if self.exhausted || self.map.is_none() || self.routes.len() > self.config.alternatives {
            return None;
        }
        let radius = match self.used_radius {
            Some(r) => r,
            None => {
                let bare = (0.5 * self.vehicle.width + 1e-3).min(self.radius);
                let cell = self.map.as_ref().map_or(0.0, |m| m.cell());
                let slack = 0.5 * std::f64::consts::SQRT_2 * cell;
                // Corridors with some room first (their searches take fewer detours),
                // then those the car just fits.
                let found = [(self.radius, slack), (bare, slack), (bare, 0.0)].into_iter().find_map(|(r, room)| {
                    self.room = room;
                    self.search(world, start, goal, r).map(|route| (r, route))
                });
                let Some((r, route)) = found else {
                    self.exhausted = true;
                    return None;
                };
                self.used_radius = Some(r);
                let band = self.band(r);
                self.penalise(&route.points, band);
                let points = route.points.clone();
                self.routes.push(route);
                return Some(points);
            }
        };
        let band = self.band(radius);
        // A near duplicate raises the penalty around itself and the search runs again.
        for _ in 0..3 {
            let Some(route) = self.search(world, start, goal, radius) else { break };
            self.penalise(&route.points, band);
            let step = 0.5 * band;
            let duplicate = self
                .routes
                .iter()
                .any(|r| overlap(&route.points, &r.points, band, step) >= self.config.duplicate_overlap);
            if !duplicate {
                let points = route.points.clone();
                self.routes.push(route);
                return Some(points);
            }
        }
        self.exhausted = true;
        None
    }
}
