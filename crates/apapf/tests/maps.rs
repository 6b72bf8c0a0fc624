//! MovingAI and ROS map import: the real maps in `APAPF_DATA` (skipped, saying why,
//! when absent), the project's own fixtures in tests/data, malformed maps, and large
//! generated grids (timed and printed, never asserted on time).

mod common;

use apapf::io::{
    grid_components, grid_world, load_movingai_map, load_movingai_map_with_limits, load_movingai_scen, load_ros_map,
    movingai_scenario, movingai_task_scenario, scen_cell_center, Cell, GridConversion, GridLimits, OccupancyGrid,
    UnknownCells,
};
use apapf::vehicle::Vehicle;
use common::data_dir;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::path::{Path, PathBuf};
use std::time::Instant;

fn fixture(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data").join(name)
}

fn scratch(tag: &str) -> PathBuf {
    let d = Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("maps-{tag}-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// MANIFEST.tsv rows: local path -> notes.
fn manifest(dir: &Path) -> Vec<(String, String)> {
    std::fs::read_to_string(dir.join("MANIFEST.tsv"))
        .unwrap()
        .lines()
        .skip(1)
        .filter_map(|l| {
            let cols: Vec<&str> = l.split('\t').collect();
            (cols.len() >= 7).then(|| (cols[0].to_string(), cols[6].to_string()))
        })
        .collect()
}

/// Counts like `cells '.'=47768, '@'=17768` from a MANIFEST note.
fn manifest_cell_counts(note: &str) -> Vec<(char, usize)> {
    let Some(start) = note.find("cells ") else { return vec![] };
    note[start + 6..]
        .split(';')
        .next()
        .unwrap()
        .split(", ")
        .filter_map(|kv| {
            let (k, v) = kv.split_once('=')?;
            Some((k.trim_matches('\'').chars().next()?, v.trim().parse().ok()?))
        })
        .collect()
}

fn percent(note: &str, word: &str) -> Option<f64> {
    let i = note.find(&format!("{word} "))?;
    let rest = &note[i + word.len() + 1..];
    rest.split('%').next()?.trim().parse().ok()
}

#[test]
fn every_real_movingai_map_loads_with_the_manifest_cell_counts() {
    let Some(dir) = data_dir() else { return };
    let rows = manifest(&dir);
    let mut seen = 0;
    for (path, note) in rows.iter().filter(|(p, _)| p.ends_with(".map")) {
        let file = dir.join(path);
        let t = Instant::now();
        let grid = load_movingai_map(&file, 2.0).unwrap_or_else(|e| panic!("{e}"));
        let t_load = t.elapsed();
        let counts = manifest_cell_counts(note);
        assert!(!counts.is_empty(), "manifest note for {path} lists cell counts");
        let blocked: usize = counts.iter().filter(|(c, _)| "@OTW".contains(*c)).map(|(_, n)| n).sum();
        let free: usize = counts.iter().filter(|(c, _)| ".GS".contains(*c)).map(|(_, n)| n).sum();
        assert_eq!(grid.count(Cell::Occupied), blocked, "{path}");
        assert_eq!(grid.count(Cell::Free), free, "{path}");
        let t = Instant::now();
        let world = grid_world(&grid, &GridConversion::default()).unwrap();
        println!(
            "{path}: {}x{} cells, load {:.1} ms, {} obstacles (8-connected) built into a world in {:.1} ms",
            grid.width(),
            grid.height(),
            t_load.as_secs_f64() * 1e3,
            world.obstacles().len(),
            t.elapsed().as_secs_f64() * 1e3
        );
        // The world is exactly the blocked cells: spot-check cell centres.
        let b = world.bounds();
        assert_eq!((b.max[0], b.max[1]), (grid.width() as f64 * 2.0, grid.height() as f64 * 2.0));
        for (c, r) in [(0, 0), (grid.width() / 2, grid.height() / 3), (grid.width() - 1, grid.height() - 1)] {
            let inside = world.point_clearance(grid.cell_center(c, r), 10.0) <= 0.0;
            assert_eq!(inside, grid.get(c, r) == Cell::Occupied, "{path} cell ({c}, {r})");
        }
        seen += 1;
    }
    assert!(seen >= 6, "expected the six MovingAI maps, found {seen}");
}

#[test]
fn real_scen_files_have_the_manifest_task_counts() {
    let Some(dir) = data_dir() else { return };
    let expected = [
        ("Boston_0_256.map.scen", 950),
        ("Paris_1_256.map.scen", 1090),
        ("den312d.map.scen", 290),
        ("arena.map.scen", 160),
        ("maze512-32-9.map.scen", 8010),
    ];
    for (name, count) in expected {
        let scen = dir.join("movingai").join(name);
        let tasks = load_movingai_scen(&scen).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(tasks.len(), count, "{name}");
        let map = load_movingai_map(&dir.join("movingai").join(name.trim_end_matches(".scen")), 1.0).unwrap();
        for t in &tasks {
            assert_eq!((t.map_width, t.map_height), (map.width(), map.height()), "{name}");
            // The manifest says every endpoint is on a passable cell; so does our flip.
            for p in [t.start, t.goal] {
                let c = scen_cell_center(&map, p[0], p[1]);
                let (col, row) = map.cell_at(c).unwrap();
                assert_eq!(map.get(col, row), Cell::Free, "{name}: ({}, {})", p[0], p[1]);
            }
        }
    }
}

#[test]
fn boston_tasks_become_scenarios_for_the_paper_car() {
    let Some(dir) = data_dir() else { return };
    let map = dir.join("movingai/Boston_0_256.map");
    let tasks = load_movingai_scen(&dir.join("movingai/Boston_0_256.map.scen")).unwrap();
    let car = Vehicle::paper_car();
    let grid = load_movingai_map(&map, 2.0).unwrap();
    let world = grid_world(&grid, &GridConversion::default()).unwrap();
    let t = Instant::now();
    let sample: Vec<_> = tasks.iter().step_by(10).collect();
    let mut ok = 0;
    let mut first_error = None;
    for task in &sample {
        match movingai_task_scenario("boston", &grid, &world, task, &car) {
            Ok(s) => {
                ok += 1;
                assert!(!s.world.collides(&car.footprint(), &s.problem.task.start));
                assert!(s.problem.task.goal.tolerance >= 4.0);
            }
            Err(e) => {
                let msg = e.to_string();
                assert!(msg.contains("does not fit"), "{msg}");
                first_error.get_or_insert(msg);
            }
        }
    }
    println!(
        "Boston at 2 m/cell: {ok}/{} sampled tasks give a collision-free start for the paper car ({:.1} ms); first failure: {:?}",
        sample.len(),
        t.elapsed().as_secs_f64() * 1e3,
        first_error
    );
    assert!(ok * 2 > sample.len(), "most street tasks must fit the car at 2 m/cell");
    // The one-call form gives the same scenario.
    let one = movingai_scenario(&map, 2.0, sample[0], &car);
    let two = movingai_task_scenario("boston", &grid, &world, sample[0], &car);
    assert_eq!(one.map(|s| s.problem.task).ok(), two.map(|s| s.problem.task).ok());
}

#[test]
fn every_real_ros_map_loads_with_the_manifest_fractions() {
    let Some(dir) = data_dir() else { return };
    let mut seen = 0;
    for (path, _) in manifest(&dir).iter().filter(|(p, _)| p.ends_with(".yaml")) {
        let yaml = dir.join(path);
        let pgm_row = manifest(&dir).into_iter().find(|(p, _)| *p == path.replace(".yaml", ".pgm")).unwrap();
        let t = Instant::now();
        let grid = load_ros_map(&yaml).unwrap_or_else(|e| panic!("{e}"));
        let t_load = t.elapsed();
        let n = (grid.width() * grid.height()) as f64;
        let size = format!("{}x{} px", grid.width(), grid.height());
        assert!(pgm_row.1.contains(&size), "{path}: {size} vs {}", pgm_row.1);
        for (word, state) in [("occupied", Cell::Occupied), ("free", Cell::Free), ("unknown", Cell::Unknown)] {
            let want = percent(&pgm_row.1, word).unwrap();
            let got = 100.0 * grid.count(state) as f64 / n;
            assert!((got - want).abs() <= 0.06, "{path}: {word} {got:.2}% vs manifest {want}%");
        }
        let t = Instant::now();
        let blocked = grid_world(&grid, &GridConversion::default()).unwrap();
        let t_blocked = t.elapsed();
        let t = Instant::now();
        let free = grid_world(&grid, &GridConversion { unknown: UnknownCells::Free, ..Default::default() }).unwrap();
        println!(
            "{path}: {size}, load {:.1} ms; world with unknown blocked: {} obstacles in {:.1} ms; unknown free: {} obstacles in {:.1} ms",
            t_load.as_secs_f64() * 1e3,
            blocked.obstacles().len(),
            t_blocked.as_secs_f64() * 1e3,
            free.obstacles().len(),
            t.elapsed().as_secs_f64() * 1e3
        );
        let origin = grid.origin();
        assert_eq!(blocked.bounds().min, [origin.x, origin.y]);
        seen += 1;
    }
    assert_eq!(seen, 3);
}

#[test]
fn fixtures_load_with_bottom_left_origin() {
    // tests/data/tiny.map: 6 x 4, CRLF, a building at the top-left and a tree.
    let g = load_movingai_map(&fixture("tiny.map"), 1.5).unwrap();
    assert_eq!((g.width(), g.height()), (6, 4));
    assert_eq!(g.get(0, 3), Cell::Occupied, "top-left of the file is the top-left cell");
    assert_eq!(g.get(0, 0), Cell::Free);
    let comps = grid_components(&g, &GridConversion::default());
    assert_eq!(comps.len(), 2);
    let tasks = load_movingai_scen(&fixture("tiny.map.scen")).unwrap();
    assert_eq!(tasks.len(), 2);
    let c = scen_cell_center(&g, tasks[0].start[0], tasks[0].start[1]);
    assert_eq!((c.x, c.y), (0.75, 0.75), "scen (0, 3) is the bottom-left cell centre");

    // tests/data/tiny_ros.yaml + tiny_ros.pgm (plain P2): origin [-1, -1, 0], 0.5 m.
    let r = load_ros_map(&fixture("tiny_ros.yaml")).unwrap();
    assert_eq!((r.width(), r.height()), (4, 3));
    assert_eq!(r.get(0, 2), Cell::Occupied, "first pixel row is the top row");
    assert_eq!(r.get(3, 0), Cell::Unknown);
    assert_eq!(r.count(Cell::Free), 9);
    let w = grid_world(&r, &GridConversion::default()).unwrap();
    assert_eq!(w.bounds().min, [-1.0, -1.0]);
    assert_eq!(w.bounds().max, [1.0, 0.5]);
}

fn write(dir: &Path, name: &str, bytes: &[u8]) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, bytes).unwrap();
    p
}

/// Each malformed map gives one message naming the file, the field and the reason.
#[test]
fn malformed_maps_are_explained() {
    let d = scratch("malformed");
    let yaml = |image: &str, res: &str| {
        format!("image: {image}\nresolution: {res}\norigin: [0, 0, 0]\nnegate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\n")
    };
    let check = |e: apapf::Error, file: &str, field: &str, reason: &str| {
        let m = e.to_string();
        assert!(
            m.contains(file) && m.contains(field) && m.contains(reason),
            "expected {file} / {field} / {reason} in: {m}"
        );
    };

    let mut pgm = b"P5\n4 4\n255\n".to_vec();
    pgm.extend_from_slice(&[254; 10]);
    write(&d, "short.pgm", &pgm);
    let y = write(&d, "truncated.yaml", yaml("short.pgm", "0.05").as_bytes());
    check(load_ros_map(&y).unwrap_err(), "short.pgm", "pixels", "truncated");

    write(&d, "wrong.pgm", b"P7\n4 4\n255\n");
    let y = write(&d, "wrong_header.yaml", yaml("wrong.pgm", "0.05").as_bytes());
    check(load_ros_map(&y).unwrap_err(), "wrong.pgm", "header", "not a PGM");

    let m = write(&d, "wrong_header.map", b"type hexagonal\nheight 2\nwidth 2\nmap\n..\n..\n");
    check(load_movingai_map(&m, 1.0).unwrap_err(), "wrong_header.map", "type", "octile");

    let m = write(&d, "width_mismatch.map", b"type octile\nheight 2\nwidth 3\nmap\n...\n....\n");
    check(load_movingai_map(&m, 1.0).unwrap_err(), "width_mismatch.map", "line 6", "expected width 3");

    write(&d, "ok.pgm", b"P2\n1 1\n255\n254\n");
    let y = write(&d, "negative.yaml", yaml("ok.pgm", "-0.05").as_bytes());
    check(load_ros_map(&y).unwrap_err(), "negative.yaml", "resolution", "must be positive");
    check(load_movingai_map(&m, -2.0).unwrap_err(), "width_mismatch.map", "resolution", "must be positive");

    let y = write(&d, "missing_image.yaml", yaml("nowhere.pgm", "0.05").as_bytes());
    check(load_ros_map(&y).unwrap_err(), "missing_image.yaml", "image", "not found");

    std::fs::create_dir_all(d.join("inner")).unwrap();
    let y = write(&d.join("inner"), "escape.yaml", yaml("../ok.pgm", "0.05").as_bytes());
    check(load_ros_map(&y).unwrap_err(), "escape.yaml", "image", "outside the folder");

    // Huge headers are refused before allocating 10^10 cells.
    write(&d, "huge.pgm", b"P5\n100000 100000\n255\n");
    let y = write(&d, "huge.yaml", yaml("huge.pgm", "0.05").as_bytes());
    check(load_ros_map(&y).unwrap_err(), "huge.pgm", "width x height", "limit");
    let m = write(&d, "huge.map", b"type octile\nheight 100000\nwidth 100000\nmap\n");
    check(load_movingai_map(&m, 1.0).unwrap_err(), "huge.map", "width x height", "10000000000 cells");
    // ... unless the caller raises the limit (then the missing rows are the problem).
    let big = GridLimits { max_cells: 20_000_000_000 };
    let m = write(&d, "bigger.map", b"type octile\nheight 3\nwidth 2\nmap\n..\n");
    check(load_movingai_map_with_limits(&m, 1.0, &big).unwrap_err(), "bigger.map", "map", "after 1 of the 3 rows");

    let s = write(&d, "bad.scen", b"version 1\n0\tm.map\t4\t4\t1\t1\t2\n");
    check(load_movingai_scen(&s).unwrap_err(), "bad.scen", "line 2", "9 columns");
    std::fs::remove_dir_all(&d).unwrap();
}

fn random_blocks(width: usize, height: usize, seed: u64) -> Vec<bool> {
    // City-like: random rectangular buildings plus 2 % single-cell noise.
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut blocked = vec![false; width * height];
    for _ in 0..(width * height / 400) {
        let (w, h) = (rng.random_range(2..20usize), rng.random_range(2..20usize));
        let (x, y) = (rng.random_range(0..width - w), rng.random_range(0..height - h));
        for r in y..y + h {
            blocked[r * width + x..r * width + x + w].fill(true);
        }
    }
    for b in blocked.iter_mut() {
        if rng.random_bool(0.02) {
            *b = true;
        }
    }
    blocked
}

fn write_map(path: &Path, width: usize, height: usize, blocked: &[bool]) {
    let mut text = format!("type octile\nheight {height}\nwidth {width}\nmap\n").into_bytes();
    for r in 0..height {
        text.extend(blocked[r * width..(r + 1) * width].iter().map(|&b| if b { b'@' } else { b'.' }));
        text.push(b'\n');
    }
    std::fs::write(path, text).unwrap();
}

/// 1024^2 and 2000^2 grids load and become worlds in seconds (printed, not asserted).
#[test]
fn large_generated_grids_load() {
    let d = scratch("large");
    for (n, seed) in [(1024usize, 1u64), (2000, 2)] {
        let blocked = random_blocks(n, n, seed);
        let map = d.join(format!("random{n}.map"));
        write_map(&map, n, n, &blocked);
        let mut pgm = format!("P5\n{n} {n}\n255\n").into_bytes();
        pgm.extend(blocked.iter().map(|&b| if b { 0u8 } else { 254 }));
        std::fs::write(d.join(format!("random{n}.pgm")), pgm).unwrap();
        let yaml = d.join(format!("random{n}.yaml"));
        std::fs::write(
            &yaml,
            format!("image: random{n}.pgm\nresolution: 0.5\norigin: [0, 0, 0]\nnegate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\n"),
        )
        .unwrap();

        let t = Instant::now();
        let g = load_movingai_map(&map, 1.0).unwrap();
        let t_map = t.elapsed();
        let t = Instant::now();
        let r = load_ros_map(&yaml).unwrap();
        let t_ros = t.elapsed();
        let expected_blocked = blocked.iter().filter(|&&b| b).count();
        assert_eq!(g.count(Cell::Occupied), expected_blocked);
        assert_eq!(r.count(Cell::Occupied), expected_blocked);
        let t = Instant::now();
        let comps = grid_components(&g, &GridConversion::default());
        let t_comp = t.elapsed();
        assert_eq!(comps.iter().map(|c| c.cells).sum::<usize>(), expected_blocked);
        let rects: usize = comps.iter().map(|c| c.rects.len()).sum();
        let t = Instant::now();
        let world = grid_world(&g, &GridConversion::default()).unwrap();
        let t_world = t.elapsed();
        println!(
            "random {n}x{n}: .map load {:.0} ms, PGM load {:.0} ms, {} components / {rects} rectangles in {:.0} ms, world built in {:.0} ms",
            t_map.as_secs_f64() * 1e3,
            t_ros.as_secs_f64() * 1e3,
            comps.len(),
            t_comp.as_secs_f64() * 1e3,
            t_world.as_secs_f64() * 1e3
        );
        assert_eq!(world.obstacles().len(), comps.len());
        // Row flip agrees between the two formats.
        assert_eq!(flip_check(&g), flip_check(&r));
    }
    std::fs::remove_dir_all(&d).unwrap();
}

fn flip_check(g: &OccupancyGrid) -> Vec<bool> {
    (0..g.width()).map(|c| g.get(c, g.height() - 1) == Cell::Occupied).collect()
}

mod fuzz {
    use apapf::io::{parse_movingai_map, parse_movingai_scen, parse_pgm, parse_ros_map_yaml, GridLimits};
    use proptest::prelude::*;

    fn small() -> GridLimits {
        GridLimits { max_cells: 1 << 16 }
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(256))]
        /// Parsers return errors, never panic, on arbitrary bytes after a plausible header.
        #[test]
        fn map_parsers_never_panic(
            header in prop::sample::select(vec!["", "type octile\nheight 3\nwidth 4\nmap\n", "P5\n3 2\n255\n", "P2\n2 2\n65535\n", "P5 2 1 300\n"]),
            body in prop::collection::vec(any::<u8>(), 0..64),
        ) {
            let mut bytes = header.as_bytes().to_vec();
            bytes.extend(&body);
            let _ = parse_movingai_map(&bytes, 1.0, &small());
            let _ = parse_pgm(&bytes, &small());
            let text = String::from_utf8_lossy(&bytes);
            let _ = parse_movingai_scen(&text);
            let _ = parse_ros_map_yaml(&text, std::path::Path::new("."));
        }

        #[test]
        fn valid_movingai_maps_keep_every_cell(rows in prop::collection::vec(prop::collection::vec(prop::sample::select(vec!['.', '@', 'T', 'S', 'G']), 5), 1..6)) {
            let h = rows.len();
            let mut text = format!("type octile\r\nheight {h}\r\nwidth 5\r\nmap\r\n");
            for r in &rows {
                text.extend(r.iter());
                text.push_str("\r\n");
            }
            let g = parse_movingai_map(text.as_bytes(), 1.0, &small()).unwrap();
            for (fr, r) in rows.iter().enumerate() {
                for (c, ch) in r.iter().enumerate() {
                    let blocked = g.get(c, h - 1 - fr) == apapf::io::Cell::Occupied;
                    prop_assert_eq!(blocked, "@T".contains(*ch));
                }
            }
        }
    }
}
