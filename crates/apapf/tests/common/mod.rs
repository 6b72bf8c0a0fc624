//! Helpers shared by the integration tests (`mod common;` in each file that uses them).

use apapf::geometry::Shape;
use apapf::scenario::Scenario;
use std::path::{Path, PathBuf};

/// The real-data folder (`APAPF_DATA`, default `../shared/data`), or `None`, saying
/// why on stderr, when it is absent.
#[allow(dead_code)] // not every test file uses every helper
pub fn data_dir() -> Option<PathBuf> {
    let dir = match std::env::var_os("APAPF_DATA") {
        Some(d) => PathBuf::from(d),
        None => Path::new(env!("CARGO_MANIFEST_DIR")).join("../../../shared/data"),
    };
    if dir.join("MANIFEST.tsv").is_file() {
        Some(dir)
    } else {
        eprintln!("skipping: no real data at {} (set APAPF_DATA to the shared data folder)", dir.display());
        None
    }
}

/// Centres of the first `n` buildings larger than 4 m on both sides: a small post
/// there changes no street, so plans stay possible while the world changes.
#[allow(dead_code)] // not every test file uses every helper
pub fn building_centres(s: &Scenario, n: usize) -> Vec<[f64; 2]> {
    s.world
        .obstacles()
        .iter()
        .filter_map(|o| match &o.shape {
            Shape::Rectangle { center, size, .. } if size[0] > 4.0 && size[1] > 4.0 => Some(*center),
            _ => None,
        })
        .take(n)
        .collect()
}
