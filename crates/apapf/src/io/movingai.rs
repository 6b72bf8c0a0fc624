//! MovingAI benchmark maps (`.map`) and scenario lists (`.scen`), Sturtevant 2012.
//!
//! A `.map` is a header (`type octile`, `height H`, `width W`, `map`) and H rows of W
//! characters, LF or CRLF: `.` and `G` free, `@ O T W` blocked, and `S` (swamp) treated
//! as free, since MovingAI makes swamp passable at a cost and we have no terrain cost.
//! Row 0 of the file is the *top* of the map; our frame has its origin at the
//! bottom-left corner, so cell (column c, file row r) covers
//! `x in [c*res, (c+1)*res)`, `y in [(H-1-r)*res, (H-r)*res)`.
//!
//! A `.scen` line gives a task in cell coordinates (x = column, y = file row); start
//! and goal become the centres of those cells.

use super::grid::{grid_world, Cell, GridConversion, GridLimits, OccupancyGrid};
use crate::error::{require_positive, Error, Result};
use crate::geometry::{angle_diff, Pose, Vec2};
use crate::scenario::{GoalRegion, Scenario, Task};
use crate::vehicle::Vehicle;
use crate::world::World;
use std::path::Path;

/// Default metres per cell for MovingAI maps: 2.0 m.
///
/// MovingAI street maps (256 x 256 cells) have corridors mostly 3 to 8 cells wide; at
/// 2 m per cell those are 6 to 16 m streets, which the paper's 2.5 x 5 m car (minimum
/// turning radius about 4.1 m) can drive and turn in, and a whole map is a 512 m city,
/// close to the paper's 300 m one. At 1 m per cell most streets would be narrower
/// than the car can turn in. Callers usually pass an explicit value anyway.
pub const DEFAULT_MOVINGAI_RESOLUTION: f64 = 2.0;

fn file_name(path: &Path) -> String {
    path.display().to_string()
}

/// Loads a `.map` file at `resolution` metres per cell, with the default size limit.
///
/// # Errors
/// [`Error::Io`] if unreadable; [`Error::Invalid`] naming the file, the header field or
/// line, and the reason for a bad header, a row of the wrong width, a missing row,
/// an unknown cell character or a map larger than [`GridLimits`].
pub fn load_movingai_map(path: &Path, resolution: f64) -> Result<OccupancyGrid> {
    load_movingai_map_with_limits(path, resolution, &GridLimits::default())
}

/// [`load_movingai_map`] with explicit size limits.
pub fn load_movingai_map_with_limits(path: &Path, resolution: f64, limits: &GridLimits) -> Result<OccupancyGrid> {
    let bytes = std::fs::read(path).map_err(|e| Error::io(path, e))?;
    parse_movingai_map(&bytes, resolution, limits).map_err(|e| e.in_source(file_name(path)))
}

fn lines(bytes: &[u8]) -> impl Iterator<Item = (usize, &[u8])> {
    // Line breaks at the end of the file do not start more (empty) rows.
    let end = bytes.iter().rposition(|&b| b != b'\n' && b != b'\r').map_or(0, |i| i + 1);
    bytes[..end].split(|&b| b == b'\n').map(|l| l.strip_suffix(b"\r").unwrap_or(l)).enumerate().map(|(i, l)| (i + 1, l))
}

fn header_value(line: &[u8], line_no: usize, key: &str) -> Result<u64> {
    let text = String::from_utf8_lossy(line);
    let mut parts = text.split_whitespace();
    parts.next();
    let value = parts.next().unwrap_or("");
    if parts.next().is_some() {
        return Err(Error::argument(key, format!("line {line_no}: expected `{key} N`, got `{}`", text.trim())));
    }
    value
        .parse::<u64>()
        .map_err(|_| Error::argument(key, format!("line {line_no}: must be a whole number of cells, got `{value}`")))
}

/// Parses a `.map` file's bytes. Errors carry no file name (see [`Error::in_source`]).
pub fn parse_movingai_map(bytes: &[u8], resolution: f64, limits: &GridLimits) -> Result<OccupancyGrid> {
    require_positive("resolution", resolution)?;
    let mut it = lines(bytes);
    let (mut height, mut width) = (None, None);
    let mut saw_type = false;
    loop {
        let Some((n, line)) = it.next() else {
            return Err(Error::argument(
                "header",
                "file ends before the `map` line (expected type, height, width, map)",
            ));
        };
        let text = String::from_utf8_lossy(line);
        let key = text.split_whitespace().next().unwrap_or("");
        match key {
            "" => continue,
            "type" => {
                let kind = text.split_whitespace().nth(1).unwrap_or("");
                if kind != "octile" {
                    return Err(Error::argument(
                        "type",
                        format!("line {n}: only `type octile` maps are supported, got `{kind}`"),
                    ));
                }
                saw_type = true;
            }
            "height" => height = Some(header_value(line, n, "height")?),
            "width" => width = Some(header_value(line, n, "width")?),
            "map" => break,
            _ => {
                return Err(Error::argument(
                    "header",
                    format!(
                        "line {n}: unexpected `{}` (not a MovingAI map header: expected type, height, width, map)",
                        text.trim()
                    ),
                ))
            }
        }
    }
    if !saw_type {
        return Err(Error::argument("type", "missing `type octile` header line"));
    }
    let h = height.ok_or_else(|| Error::argument("height", "missing `height N` header line"))?;
    let w = width.ok_or_else(|| Error::argument("width", "missing `width N` header line"))?;
    let n_cells = limits.check(w, h)?;
    let (w, h) = (w as usize, h as usize);
    let mut cells = vec![Cell::Free; n_cells];
    let mut file_row = 0usize;
    for (n, line) in it {
        if file_row == h {
            if line.iter().all(u8::is_ascii_whitespace) {
                continue;
            }
            return Err(Error::argument(format!("line {n}"), format!("more than the {h} rows the header announces")));
        }
        if line.len() != w {
            return Err(Error::argument(
                format!("line {n}"),
                format!("map row {file_row} has {} cells, expected width {w}", line.len()),
            ));
        }
        let row = h - 1 - file_row;
        for (c, &ch) in line.iter().enumerate() {
            cells[row * w + c] = match ch {
                b'.' | b'G' | b'S' => Cell::Free,
                b'@' | b'O' | b'T' | b'W' => Cell::Occupied,
                other => {
                    return Err(Error::argument(
                        format!("line {n}"),
                        format!(
                            "column {}: unknown cell character {:?} (expected one of . G S @ O T W)",
                            c + 1,
                            other as char
                        ),
                    ))
                }
            };
        }
        file_row += 1;
    }
    if file_row < h {
        return Err(Error::argument("map", format!("file ends after {file_row} of the {h} rows the header announces")));
    }
    OccupancyGrid::new(w, h, resolution, Pose::new(0.0, 0.0, 0.0), cells)
}

/// One line of a `.scen` file. Coordinates are MovingAI cells: x = column, y = row
/// counted from the top of the map file.
#[derive(Clone, Debug, PartialEq)]
pub struct ScenTask {
    pub bucket: u32,
    /// The map path as written in the file.
    pub map: String,
    pub map_width: usize,
    pub map_height: usize,
    pub start: [usize; 2],
    pub goal: [usize; 2],
    /// Octile-distance optimum on the grid (cells, for a point agent).
    pub optimal_length: f64,
}

/// Loads a `.scen` file (`version 1` header, then 9 tab-separated columns per task).
///
/// # Errors
/// [`Error::Io`] if unreadable; [`Error::Invalid`] naming the file and line for a
/// missing header, a wrong column count, a non-number, or a start/goal outside the
/// stated map size.
pub fn load_movingai_scen(path: &Path) -> Result<Vec<ScenTask>> {
    let text = std::fs::read(path).map_err(|e| Error::io(path, e))?;
    parse_movingai_scen(&String::from_utf8_lossy(&text)).map_err(|e| e.in_source(file_name(path)))
}

/// Parses the text of a `.scen` file.
pub fn parse_movingai_scen(text: &str) -> Result<Vec<ScenTask>> {
    let mut tasks = Vec::new();
    let mut saw_version = false;
    for (i, raw) in text.lines().enumerate() {
        let n = i + 1;
        let line = raw.trim_end_matches('\r');
        if line.trim().is_empty() {
            continue;
        }
        if !saw_version {
            let mut p = line.split_whitespace();
            match (p.next(), p.next()) {
                (Some("version"), Some(v)) if v == "1" || v == "1.0" => {
                    saw_version = true;
                    continue;
                }
                (Some("version"), v) => {
                    return Err(Error::argument(
                        "version",
                        format!("line {n}: unsupported version {}", v.unwrap_or("(none)")),
                    ))
                }
                _ => return Err(Error::argument("version", format!("line {n}: missing `version 1` header"))),
            }
        }
        let cols: Vec<&str> =
            if line.contains('\t') { line.split('\t').collect() } else { line.split_whitespace().collect() };
        if cols.len() != 9 {
            return Err(Error::argument(
                format!("line {n}"),
                format!(
                    "expected 9 columns (bucket, map, width, height, startx, starty, goalx, goaly, optimal_length), got {}",
                    cols.len()
                ),
            ));
        }
        let int = |k: usize, name: &str| -> Result<usize> {
            cols[k].trim().parse::<usize>().map_err(|_| {
                Error::argument(format!("line {n}"), format!("{name} must be a whole number, got `{}`", cols[k].trim()))
            })
        };
        let task = ScenTask {
            bucket: int(0, "bucket")? as u32,
            map: cols[1].trim().to_string(),
            map_width: int(2, "width")?,
            map_height: int(3, "height")?,
            start: [int(4, "startx")?, int(5, "starty")?],
            goal: [int(6, "goalx")?, int(7, "goaly")?],
            optimal_length: cols[8].trim().parse::<f64>().ok().filter(|v| v.is_finite() && *v >= 0.0).ok_or_else(
                || {
                    Error::argument(
                        format!("line {n}"),
                        format!("optimal_length must be a non-negative number, got `{}`", cols[8].trim()),
                    )
                },
            )?,
        };
        for (name, p) in [("start", task.start), ("goal", task.goal)] {
            if p[0] >= task.map_width || p[1] >= task.map_height {
                return Err(Error::argument(
                    format!("line {n}"),
                    format!("{name} ({}, {}) is outside the {} x {} map", p[0], p[1], task.map_width, task.map_height),
                ));
            }
        }
        tasks.push(task);
    }
    if !saw_version {
        return Err(Error::argument("version", "empty file: missing `version 1` header"));
    }
    Ok(tasks)
}

/// World position of the centre of MovingAI cell `(x, y)` (y counted from the top).
pub fn scen_cell_center(grid: &OccupancyGrid, x: usize, y: usize) -> Vec2 {
    grid.cell_center(x, grid.height() - 1 - y)
}

/// Goal tolerance for MovingAI tasks: `max(2 cells, vehicle length / 2)`, so the goal
/// region is larger than the cell quantisation and reachable by a car that cannot
/// stop on a point.
pub fn movingai_goal_tolerance(resolution: f64, vehicle: &Vehicle) -> f64 {
    (2.0 * resolution).max(0.5 * vehicle.length)
}

/// Number of candidate start headings tried (every 22.5 degrees).
pub const START_HEADINGS: usize = 16;

/// Chooses a collision-free start heading at `start` for `vehicle`.
///
/// Rule: of the [`START_HEADINGS`] headings whose footprint is collision-free, keep
/// those within 90 degrees of the bearing to the goal (all of them if none is); pick
/// the one along which the car can drive straight the longest (free run, sampled every
/// half cell up to two vehicle lengths, so a heading along a street beats one across
/// it); break ties by the smaller angle to the goal.
///
/// # Errors
/// When every heading collides ("start pose is not collision-free at any heading").
pub fn choose_start_heading(world: &World, vehicle: &Vehicle, start: Vec2, goal: Vec2, step: f64) -> Result<f64> {
    let fp = vehicle.footprint();
    let bearing = {
        let d = goal - start;
        if d.length_squared() > 0.0 {
            d.y.atan2(d.x)
        } else {
            0.0
        }
    };
    let max_run = 2.0 * vehicle.length;
    let step = step.max(1e-3);
    let mut candidates: Vec<(f64, f64, f64)> = Vec::new(); // (heading, free run, |angle to goal|)
    for k in 0..START_HEADINGS {
        let theta = crate::geometry::wrap_angle(k as f64 * std::f64::consts::TAU / START_HEADINGS as f64);
        let pose = Pose::new(start.x, start.y, theta);
        if world.collides(&fp, &pose) {
            continue;
        }
        let dir = pose.heading();
        let mut run = 0.0;
        while run < max_run {
            let next = run + step;
            let p = start + dir * next;
            if world.collides(&fp, &Pose::new(p.x, p.y, theta)) {
                break;
            }
            run = next;
        }
        candidates.push((theta, run.min(max_run), angle_diff(theta, bearing).abs()));
    }
    if candidates.is_empty() {
        return Err(Error::argument(
            "start",
            format!(
                "the vehicle ({} x {} m) does not fit at the start ({:.2}, {:.2}) at any of {START_HEADINGS} headings",
                vehicle.length, vehicle.width, start.x, start.y
            ),
        ));
    }
    let toward: Vec<_> = candidates.iter().copied().filter(|c| c.2 <= std::f64::consts::FRAC_PI_2 + 1e-9).collect();
    let pool = if toward.is_empty() { candidates } else { toward };
    let best =
        pool.into_iter().max_by(|a, b| a.1.total_cmp(&b.1).then(b.2.total_cmp(&a.2))).expect("pool is not empty");
    Ok(best.0)
}

/// A scenario for one `.scen` task on an already loaded map (reuse `grid` and
/// `world` across the tasks of one map: the world is cloned cheaply).
///
/// # Errors
/// When the task's map size differs from the grid's, start or goal is on a blocked
/// cell, or the vehicle fits at the start at no heading.
pub fn movingai_task_scenario(
    name: &str,
    grid: &OccupancyGrid,
    world: &World,
    task: &ScenTask,
    vehicle: &Vehicle,
) -> Result<Scenario> {
    if task.map_width != grid.width() || task.map_height != grid.height() {
        return Err(Error::argument(
            "map",
            format!(
                "task is for a {} x {} map but the map is {} x {}",
                task.map_width,
                task.map_height,
                grid.width(),
                grid.height()
            ),
        ));
    }
    for (field, p) in [("start", task.start), ("goal", task.goal)] {
        let (c, r) = (p[0], grid.height() - 1 - p[1]);
        if grid.get(c, r) != Cell::Free {
            return Err(Error::argument(field, format!("{field} cell ({}, {}) is blocked", p[0], p[1])));
        }
    }
    let start = scen_cell_center(grid, task.start[0], task.start[1]);
    let goal = scen_cell_center(grid, task.goal[0], task.goal[1]);
    let theta = choose_start_heading(world, vehicle, start, goal, 0.5 * grid.resolution())?;
    let task = Task {
        start: Pose::new(start.x, start.y, theta),
        goal: GoalRegion::point(goal.x, goal.y, movingai_goal_tolerance(grid.resolution(), vehicle)),
    };
    Scenario::new(name, world.clone(), vehicle.clone(), task)
}

/// Loads `map_path` at `resolution` m/cell and builds the scenario of `task` for
/// `vehicle` (start heading by [`choose_start_heading`], goal tolerance by
/// [`movingai_goal_tolerance`]). For many tasks on one map, load the map once and use
/// [`movingai_task_scenario`].
pub fn movingai_scenario(map_path: &Path, resolution: f64, task: &ScenTask, vehicle: &Vehicle) -> Result<Scenario> {
    let grid = load_movingai_map(map_path, resolution)?;
    let world = grid_world(&grid, &GridConversion::default()).map_err(|e| e.in_source(file_name(map_path)))?;
    let stem = map_path.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_else(|| "movingai".into());
    let name = format!(
        "{stem} bucket {} ({},{})->({},{})",
        task.bucket, task.start[0], task.start[1], task.goal[0], task.goal[1]
    );
    movingai_task_scenario(&name, &grid, &world, task, vehicle).map_err(|e| e.in_source(file_name(map_path)))
}

#[cfg(test)]
mod tests {
    use super::*;

    const MAP: &[u8] = b"type octile\r\nheight 3\r\nwidth 4\r\nmap\r\n@...\r\n.TS.\r\n...G\r\n";

    #[test]
    fn bottom_left_origin_and_cell_kinds() {
        let g = parse_movingai_map(MAP, 2.0, &GridLimits::default()).unwrap();
        assert_eq!((g.width(), g.height()), (4, 3));
        // '@' at file row 0, column 0 is the top-left cell: our row 2.
        assert_eq!(g.get(0, 2), Cell::Occupied);
        assert_eq!(g.get(1, 1), Cell::Occupied, "T is blocked");
        assert_eq!(g.get(2, 1), Cell::Free, "S (swamp) is free");
        assert_eq!(g.get(3, 0), Cell::Free, "G is free");
        assert_eq!(g.count(Cell::Occupied), 2);
        // The '@' cell covers x in [0, 2), y in [4, 6).
        assert_eq!(scen_cell_center(&g, 0, 0), crate::geometry::vec2(1.0, 5.0));
    }

    #[test]
    fn header_errors_are_named() {
        let lim = GridLimits::default();
        let e = parse_movingai_map(b"type octile\nheight 3\nwidth x\nmap\n", 1.0, &lim).unwrap_err().to_string();
        assert!(e.contains("width") && e.contains("whole number"), "{e}");
        let e =
            parse_movingai_map(b"type octile\nheight 2\nwidth 3\nmap\n...\n..\n", 1.0, &lim).unwrap_err().to_string();
        assert!(e.contains("line 6") && e.contains("expected width 3"), "{e}");
        let e = parse_movingai_map(b"type octile\nheight 3\nwidth 3\nmap\n...\n", 1.0, &lim).unwrap_err().to_string();
        assert!(e.contains("after 1 of the 3 rows"), "{e}");
        let e = parse_movingai_map(b"type octile\nheight 1\nwidth 3\nmap\n.x.\n", 1.0, &lim).unwrap_err().to_string();
        assert!(e.contains("unknown cell character 'x'"), "{e}");
        let e = parse_movingai_map(b"P5\n3 3\n255\n", 1.0, &lim).unwrap_err().to_string();
        assert!(e.contains("not a MovingAI map header"), "{e}");
        let e =
            parse_movingai_map(b"type octile\nheight 100000\nwidth 100000\nmap\n", 1.0, &lim).unwrap_err().to_string();
        assert!(e.contains("limit"), "{e}");
        assert!(parse_movingai_map(MAP, -1.0, &lim).unwrap_err().to_string().contains("resolution"));
    }

    #[test]
    fn scen_lines_parse_and_validate() {
        let t = parse_movingai_scen("version 1\n0\tm.map\t4\t3\t1\t2\t3\t0\t3.41421\n").unwrap();
        assert_eq!(t[0].start, [1, 2]);
        assert_eq!(t[0].goal, [3, 0]);
        assert!((t[0].optimal_length - 3.41421).abs() < 1e-12);
        let e = parse_movingai_scen("version 1\n0\tm.map\t4\t3\t9\t2\t3\t0\t1\n").unwrap_err().to_string();
        assert!(e.contains("line 2") && e.contains("outside"), "{e}");
        assert!(parse_movingai_scen("0\tm.map\t4\t3\t1\t2\t3\t0\t1\n").unwrap_err().to_string().contains("version"));
        assert!(parse_movingai_scen("version 1\n0\tm.map\t4\n").unwrap_err().to_string().contains("9 columns"));
    }

    #[test]
    fn heading_follows_the_corridor_toward_the_goal() {
        // A 40 x 9 cell corridor (1 m cells) running along x, 5 cells wide.
        let mut text = String::from("type octile\nheight 9\nwidth 40\nmap\n");
        for r in 0..9 {
            let row: String = (0..40).map(|_| if (2..7).contains(&r) { '.' } else { '@' }).collect();
            text.push_str(&row);
            text.push('\n');
        }
        let g = parse_movingai_map(text.as_bytes(), 1.0, &GridLimits::default()).unwrap();
        let w = grid_world(&g, &GridConversion::default()).unwrap();
        let v = Vehicle::small_robot();
        let task = ScenTask {
            bucket: 0,
            map: "c.map".into(),
            map_width: 40,
            map_height: 9,
            start: [5, 4],
            goal: [35, 4],
            optimal_length: 30.0,
        };
        let s = movingai_task_scenario("c", &g, &w, &task, &v).unwrap();
        assert_eq!(s.problem.task.start.theta, 0.0, "along the corridor, toward the goal");
        let back = ScenTask { start: [35, 4], goal: [5, 4], ..task.clone() };
        let s = movingai_task_scenario("c", &g, &w, &back, &v).unwrap();
        assert!((s.problem.task.start.theta.abs() - std::f64::consts::PI).abs() < 1e-12);
        // The paper car (5 x 2.5 m) does not fit a 5 m corridor at 22.5 degree steps
        // except along it; a 1-cell-wide gap fits it nowhere.
        let car = Vehicle::paper_car();
        let mut narrow = String::from("type octile\nheight 5\nwidth 20\nmap\n");
        for r in 0..5 {
            let row: String = (0..20).map(|_| if r == 2 { '.' } else { '@' }).collect();
            narrow.push_str(&row);
            narrow.push('\n');
        }
        let g2 = parse_movingai_map(narrow.as_bytes(), 1.0, &GridLimits::default()).unwrap();
        let w2 = grid_world(&g2, &GridConversion::default()).unwrap();
        let t2 = ScenTask {
            bucket: 0,
            map: "n.map".into(),
            map_width: 20,
            map_height: 5,
            start: [5, 2],
            goal: [15, 2],
            optimal_length: 10.0,
        };
        let e = movingai_task_scenario("n", &g2, &w2, &t2, &car).unwrap_err().to_string();
        assert!(e.contains("does not fit"), "{e}");
    }
}
