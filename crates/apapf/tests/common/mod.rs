//! Helpers shared by the integration tests (`mod common;` in each file that uses them).

use apapf::geometry::Shape;
use apapf::scenario::Scenario;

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
