//! ROS map_server maps: a YAML metadata file plus a PGM image, read with ROS
//! semantics (nav2 `map_io`), into an [`OccupancyGrid`] with a bottom-left origin.
//!
//! Per pixel: `shade = value / maxval` (1 = white), `p = negate ? shade : 1 - shade`.
//! - `trinary` (default): occupied if `p > occupied_thresh`, free if `p < free_thresh`,
//!   otherwise unknown.
//! - `scale`: occupied if `p > occupied_thresh`, otherwise free. map_server publishes
//!   the in-between values as costs 1..99; nav2's static layer (with its default
//!   `trinary_costmap`) drives through them, and so do we. PGM has no alpha channel,
//!   so no pixel is unknown in this mode.
//! - `raw`: the pixel itself is the occupancy percentage, `v = round(shade * 255)`
//!   (`negate` ignored, as in nav2): `v > 100` is unknown, `v >= 100 * occupied_thresh`
//!   occupied, anything lower free.
//!
//! Image rows are flipped (the first image row is the top of the map) and `origin`
//! `[x, y, yaw]` places the bottom-left corner; a non-zero yaw rotates the grid about
//! it, so its cells become rotated rectangles.

use super::grid::{Cell, GridLimits, OccupancyGrid};
use super::pgm::{parse_pgm, GrayImage};
use crate::error::{require_finite, require_positive, Error, Result};
use crate::geometry::Pose;
use std::path::{Component, Path, PathBuf};
use yaml_rust2::{Yaml, YamlLoader};

/// How pixel values become occupancy (map_server's `mode`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum MapMode {
    #[default]
    Trinary,
    Scale,
    Raw,
}

/// The fields of a map_server YAML file.
#[derive(Clone, Debug, PartialEq)]
pub struct RosMapMetadata {
    /// The image path, resolved against the YAML file's folder.
    pub image: PathBuf,
    /// Metres per pixel.
    pub resolution: f64,
    /// Pose `[x, y, yaw]` of the bottom-left pixel's outer corner (m, m, rad).
    pub origin: [f64; 3],
    pub occupied_thresh: f64,
    pub free_thresh: f64,
    pub negate: bool,
    pub mode: MapMode,
}

fn key<'a>(doc: &'a Yaml, name: &str) -> Option<&'a Yaml> {
    doc.as_hash().and_then(|h| h.get(&Yaml::String(name.to_string()))).filter(|v| !v.is_null())
}

fn number(v: &Yaml, field: &str) -> Result<f64> {
    let x = match v {
        Yaml::Integer(i) => *i as f64,
        Yaml::Real(_) => v.as_f64().ok_or_else(|| Error::argument(field, "not a number"))?,
        other => return Err(Error::argument(field, format!("must be a number, got {}", describe(other)))),
    };
    require_finite(field, x)
}

fn describe(v: &Yaml) -> String {
    match v {
        Yaml::String(s) => format!("the text \"{s}\""),
        Yaml::Boolean(b) => format!("{b}"),
        Yaml::Array(_) => "a list".into(),
        Yaml::Hash(_) => "a mapping".into(),
        Yaml::Integer(i) => i.to_string(),
        Yaml::Real(r) => r.clone(),
        _ => "nothing".into(),
    }
}

fn required<'a>(doc: &'a Yaml, name: &str) -> Result<&'a Yaml> {
    key(doc, name).ok_or_else(|| Error::argument(name, "missing required field"))
}

/// Resolves `image` against `dir`, refusing absolute paths and `..` that would leave
/// the YAML file's folder (a map is a self-contained folder; reading elsewhere is a
/// surprise at best).
fn resolve_image(image: &str, dir: &Path) -> Result<PathBuf> {
    if image.trim().is_empty() {
        return Err(Error::argument("image", "is empty"));
    }
    let rel = Path::new(image);
    let mut depth = 0usize;
    for c in rel.components() {
        match c {
            Component::Normal(_) => depth += 1,
            Component::CurDir => {}
            Component::ParentDir => {
                if depth == 0 {
                    return Err(Error::argument(
                        "image",
                        format!("\"{image}\" points outside the folder of the YAML file (images must be inside it)"),
                    ));
                }
                depth -= 1;
            }
            Component::RootDir | Component::Prefix(_) => {
                return Err(Error::argument(
                    "image",
                    format!("\"{image}\" is an absolute path; give it relative to the YAML file's folder"),
                ))
            }
        }
    }
    if depth == 0 {
        return Err(Error::argument("image", format!("\"{image}\" names a folder, not an image file")));
    }
    Ok(dir.join(rel))
}

/// Parses map_server YAML text; `yaml_dir` is the folder `image` is relative to.
///
/// Required: `image`, `resolution`, `origin`, `occupied_thresh`, `free_thresh` (as in
/// map_server). Optional: `negate` (0/1 or false/true, default 0), `mode` (default
/// `trinary`). Other keys are ignored, as map_server does.
///
/// # Errors
/// [`Error::Invalid`] naming the field: YAML syntax, missing field, wrong type,
/// non-positive resolution, origin not three finite numbers, thresholds not
/// `0 <= free_thresh < occupied_thresh <= 1`, unknown mode, image outside the folder.
pub fn parse_ros_map_yaml(text: &str, yaml_dir: &Path) -> Result<RosMapMetadata> {
    let docs = YamlLoader::load_from_str(text).map_err(|e| {
        Error::argument(
            "",
            format!("YAML syntax error at line {}, column {}: {}", e.marker().line(), e.marker().col() + 1, e.info()),
        )
    })?;
    let doc = match docs.as_slice() {
        [d] if d.is_hash() => d,
        [] => {
            return Err(Error::argument("", "empty file: expected map_server fields (image, resolution, origin, ...)"))
        }
        _ => {
            return Err(Error::argument(
                "",
                "expected one YAML mapping of map_server fields (image, resolution, origin, ...)",
            ))
        }
    };
    let image = match required(doc, "image")? {
        Yaml::String(s) => s.clone(),
        other => return Err(Error::argument("image", format!("must be a file name, got {}", describe(other)))),
    };
    let image = resolve_image(&image, yaml_dir)?;
    let resolution = number(required(doc, "resolution")?, "resolution")?;
    require_positive("resolution", resolution)?;
    let origin = match required(doc, "origin")? {
        Yaml::Array(a) if a.len() == 3 => {
            [number(&a[0], "origin[0]")?, number(&a[1], "origin[1]")?, number(&a[2], "origin[2]")?]
        }
        Yaml::Array(a) => {
            return Err(Error::argument("origin", format!("must be 3 numbers [x, y, yaw], got {} values", a.len())))
        }
        other => return Err(Error::argument("origin", format!("must be [x, y, yaw], got {}", describe(other)))),
    };
    let occupied_thresh = number(required(doc, "occupied_thresh")?, "occupied_thresh")?;
    let free_thresh = number(required(doc, "free_thresh")?, "free_thresh")?;
    if !(0.0..=1.0).contains(&occupied_thresh) {
        return Err(Error::argument(
            "occupied_thresh",
            format!("must be in [0, 1], got {}", crate::error::Num(occupied_thresh)),
        ));
    }
    if !(0.0..=1.0).contains(&free_thresh) {
        return Err(Error::argument(
            "free_thresh",
            format!("must be in [0, 1], got {}", crate::error::Num(free_thresh)),
        ));
    }
    if free_thresh >= occupied_thresh {
        return Err(Error::argument(
            "free_thresh",
            format!("must be below occupied_thresh ({free_thresh} >= {occupied_thresh})"),
        ));
    }
    let negate = match key(doc, "negate") {
        None => false,
        Some(Yaml::Integer(0)) | Some(Yaml::Boolean(false)) => false,
        Some(Yaml::Integer(1)) | Some(Yaml::Boolean(true)) => true,
        Some(other) => {
            return Err(Error::argument("negate", format!("must be 0, 1, false or true, got {}", describe(other))))
        }
    };
    let mode = match key(doc, "mode") {
        None => MapMode::Trinary,
        Some(Yaml::String(s)) if s == "trinary" => MapMode::Trinary,
        Some(Yaml::String(s)) if s == "scale" => MapMode::Scale,
        Some(Yaml::String(s)) if s == "raw" => MapMode::Raw,
        Some(other) => {
            return Err(Error::argument("mode", format!("must be trinary, scale or raw, got {}", describe(other))))
        }
    };
    Ok(RosMapMetadata { image, resolution, origin, occupied_thresh, free_thresh, negate, mode })
}

/// Occupancy of one pixel value under `meta` (see the module docs).
pub fn classify_pixel(meta: &RosMapMetadata, value: u16, maxval: u16) -> Cell {
    let shade = value as f64 / maxval as f64;
    match meta.mode {
        MapMode::Raw => {
            let v = (shade * 255.0).round();
            if v > 100.0 {
                Cell::Unknown
            } else if v >= 100.0 * meta.occupied_thresh {
                Cell::Occupied
            } else {
                Cell::Free
            }
        }
        MapMode::Trinary | MapMode::Scale => {
            let p = if meta.negate { shade } else { 1.0 - shade };
            if p > meta.occupied_thresh {
                Cell::Occupied
            } else if p < meta.free_thresh || meta.mode == MapMode::Scale {
                Cell::Free
            } else {
                Cell::Unknown
            }
        }
    }
}

/// The grid of an image under `meta`: rows flipped so row 0 is the bottom.
pub fn ros_map_grid(meta: &RosMapMetadata, image: &GrayImage) -> Result<OccupancyGrid> {
    // A lookup table: at most 65536 distinct values, usually 256.
    let table: Vec<Cell> = (0..=image.maxval).map(|v| classify_pixel(meta, v, image.maxval)).collect();
    let (w, h) = (image.width, image.height);
    let mut cells = vec![Cell::Free; w * h];
    for y in 0..h {
        let src = &image.pixels[y * w..(y + 1) * w];
        let dst = &mut cells[(h - 1 - y) * w..(h - y) * w];
        for (d, &v) in dst.iter_mut().zip(src) {
            *d = table[v as usize];
        }
    }
    OccupancyGrid::new(w, h, meta.resolution, Pose::new(meta.origin[0], meta.origin[1], meta.origin[2]), cells)
}

/// Loads a map_server map (YAML + PGM) with the default size limit.
///
/// # Errors
/// [`Error::Invalid`] naming the YAML file and field for bad metadata (including an
/// image outside the YAML's folder or a missing image), or naming the image file for
/// a bad or truncated PGM; [`Error::Io`] if the YAML cannot be read.
///
/// # Example
/// ```no_run
/// use apapf::io::{grid_world, load_ros_map, GridConversion};
/// let grid = load_ros_map(std::path::Path::new("maps/warehouse.yaml"))?;
/// let world = grid_world(&grid, &GridConversion::default())?; // unknown cells blocked
/// # Ok::<(), apapf::Error>(())
/// ```
pub fn load_ros_map(yaml_path: &Path) -> Result<OccupancyGrid> {
    load_ros_map_with_limits(yaml_path, &GridLimits::default())
}

/// [`load_ros_map`] with explicit size limits.
pub fn load_ros_map_with_limits(yaml_path: &Path, limits: &GridLimits) -> Result<OccupancyGrid> {
    let yaml_name = yaml_path.display().to_string();
    let text = std::fs::read_to_string(yaml_path).map_err(|e| Error::io(yaml_path, e))?;
    let dir = yaml_path.parent().filter(|p| !p.as_os_str().is_empty()).unwrap_or(Path::new("."));
    let meta = parse_ros_map_yaml(&text, dir).map_err(|e| e.in_source(&yaml_name))?;
    let bytes = std::fs::read(&meta.image).map_err(|e| {
        let why = if e.kind() == std::io::ErrorKind::NotFound { "not found".to_string() } else { e.to_string() };
        Error::invalid(&yaml_name, "image", format!("cannot read the image {}: {why}", meta.image.display()))
    })?;
    let image_name = meta.image.display().to_string();
    let image = parse_pgm(&bytes, limits).map_err(|e| e.in_source(&image_name))?;
    ros_map_grid(&meta, &image).map_err(|e| e.in_source(&yaml_name))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn meta(mode: MapMode, negate: bool) -> RosMapMetadata {
        RosMapMetadata {
            image: "m.pgm".into(),
            resolution: 0.05,
            origin: [0.0, 0.0, 0.0],
            occupied_thresh: 0.65,
            free_thresh: 0.196,
            negate,
            mode,
        }
    }

    #[test]
    fn pixel_semantics_follow_map_server() {
        let t = meta(MapMode::Trinary, false);
        assert_eq!(classify_pixel(&t, 0, 255), Cell::Occupied, "black is occupied");
        assert_eq!(classify_pixel(&t, 254, 255), Cell::Free, "map_saver's free grey 254");
        assert_eq!(classify_pixel(&t, 205, 255), Cell::Unknown, "map_saver's unknown grey 205");
        let n = meta(MapMode::Trinary, true);
        assert_eq!(classify_pixel(&n, 0, 255), Cell::Free, "negate swaps black and white");
        assert_eq!(classify_pixel(&n, 255, 255), Cell::Occupied);
        let s = meta(MapMode::Scale, false);
        assert_eq!(classify_pixel(&s, 205, 255), Cell::Free, "scale: in-between is a cost, drivable");
        assert_eq!(classify_pixel(&s, 10, 255), Cell::Occupied);
        let r = meta(MapMode::Raw, false);
        assert_eq!(classify_pixel(&r, 0, 255), Cell::Free);
        assert_eq!(classify_pixel(&r, 65, 255), Cell::Occupied);
        assert_eq!(classify_pixel(&r, 64, 255), Cell::Free);
        assert_eq!(classify_pixel(&r, 100, 255), Cell::Occupied);
        assert_eq!(classify_pixel(&r, 101, 255), Cell::Unknown);
        // 16-bit images scale to the same thresholds.
        assert_eq!(classify_pixel(&t, 65535, 65535), Cell::Free);
    }

    #[test]
    fn yaml_fields_are_checked() {
        let dir = Path::new("/maps");
        let ok = "image: m.pgm\nresolution: 0.05\norigin: [-1, 2.5, 0.1]\nnegate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\n";
        let m = parse_ros_map_yaml(ok, dir).unwrap();
        assert_eq!(m.image, Path::new("/maps/m.pgm"));
        assert_eq!(m.origin, [-1.0, 2.5, 0.1]);
        assert_eq!(m.mode, MapMode::Trinary);
        let bad = |text: &str, field: &str, words: &str| {
            let e = parse_ros_map_yaml(text, dir).unwrap_err().to_string();
            assert!(e.starts_with(field) && e.contains(words), "{text:?} -> {e}");
        };
        bad(&ok.replace("0.05", "-0.05"), "resolution", "positive");
        bad(&ok.replace("m.pgm", "../m.pgm"), "image", "outside the folder");
        bad(&ok.replace("m.pgm", "/etc/m.pgm"), "image", "absolute");
        bad(&ok.replace("[-1, 2.5, 0.1]", "[-1, 2.5]"), "origin", "3");
        bad(&ok.replace("[-1, 2.5, 0.1]", "[-1, .nan, 0]"), "origin[1]", "finite");
        bad(&ok.replace("negate: 0", "negate: 2"), "negate", "0, 1");
        bad(&format!("{ok}mode: fancy\n"), "mode", "trinary");
        bad(&ok.replace("free_thresh: 0.196", "free_thresh: 0.9"), "free_thresh", "below occupied_thresh");
        bad(&ok.replace("resolution: 0.05\n", ""), "resolution", "missing");
        bad("image: [a\n", "YAML syntax error", "line");
        assert!(parse_ros_map_yaml(&ok.replace("m.pgm", "sub/../m.pgm"), dir).is_ok(), "stays inside");
    }

    #[test]
    fn rows_are_flipped_and_origin_applied() {
        let img = GrayImage { width: 2, height: 2, maxval: 255, pixels: vec![0, 254, 254, 254] };
        let mut m = meta(MapMode::Trinary, false);
        m.origin = [-1.0, -2.0, 0.0];
        let g = ros_map_grid(&m, &img).unwrap();
        assert_eq!(g.get(0, 1), Cell::Occupied, "top-left pixel is the top-left cell");
        assert_eq!(g.count(Cell::Occupied), 1);
        let c = g.cell_center(0, 1);
        assert!((c.x + 0.975).abs() < 1e-12 && (c.y + 1.925).abs() < 1e-12, "{c:?}");
    }
}
