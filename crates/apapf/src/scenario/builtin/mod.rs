//! Built-in scenarios: `trap` (paper Fig. 8c), `open` (a baseline naive APF solves)
//! and `paper-city` (section V).
//!
//! A built-in is named by a *spec*: the name, optionally followed by
//! `:key=value[,key=value]` parameters, e.g. `trap`, `paper-city`,
//! `paper-city:seed=7`. The loaded scenario's name is the canonical spec
//! (`paper-city:seed=7`), so `load(&scenario.name)` gives the same scenario back.
//!
//! ```
//! let city = apapf::scenario::builtin::load("paper-city:seed=7").unwrap();
//! assert_eq!(city.name, "paper-city:seed=7");
//! assert!((city.world.coverage() - 0.775).abs() < 0.01);
//! ```

mod connectivity;
mod drive;
mod open;
mod paper_city;
mod trap;

pub use connectivity::{free_space_connected, FreeSpaceRaster, MAX_RASTER_CELLS};
pub use drive::{city_drive, list_scripted, street_drive, DriveScript};
pub use open::{open, OPEN_SIZE};
pub use paper_city::{paper_city, CITY_COVERAGE, CITY_GOAL_TOLERANCE, CITY_SIZE, MAX_STREET_WIDTH, MIN_STREET_WIDTH};
pub use trap::{trap, TRAP_SIZE, TRAP_U_MAX, TRAP_U_MIN, TRAP_WALL};

use super::Scenario;
use crate::error::{Error, Result};

/// One built-in: name, one-line description, accepted parameters.
struct Builtin {
    name: &'static str,
    description: &'static str,
    parameters: &'static [&'static str],
}

const BUILTINS: &[Builtin] = &[
    Builtin {
        name: "trap",
        description: "100 x 60 m, a U-shaped obstacle opening toward the start with the goal behind it: \
                      naive APF is caught in the local minimum (paper Fig. 8c)",
        parameters: &[],
    },
    Builtin {
        name: "open",
        description:
            "100 x 100 m, six small obstacles away from the straight line: naive APF reaches the goal (baseline)",
        parameters: &[],
    },
    Builtin {
        name: "paper-city",
        description: "300 x 300 m street map, 77.5 % covered by buildings, 8-12 m streets with dead ends \
                      (paper section V); parameter seed=N (default 0)",
        parameters: &["seed"],
    },
];

/// Name and one-line description of every built-in scenario.
pub fn list() -> Vec<(&'static str, &'static str)> {
    BUILTINS.iter().map(|b| (b.name, b.description)).collect()
}

fn known_names() -> String {
    BUILTINS.iter().map(|b| b.name).collect::<Vec<_>>().join(", ")
}

/// True if `spec` names a built-in (its parameters are not checked: [`load`] reports
/// bad ones), so a command line can tell built-ins from file paths.
pub fn is_builtin(spec: &str) -> bool {
    let name = spec.split_once(':').map_or(spec, |(n, _)| n).trim();
    BUILTINS.iter().any(|b| b.name == name)
}

/// Splits `name:key=value,...` into the name and its parameters.
fn parse_spec(spec: &str) -> Result<(&str, Vec<(&str, &str)>)> {
    let (name, rest) = match spec.split_once(':') {
        Some((n, r)) => (n.trim(), Some(r)),
        None => (spec.trim(), None),
    };
    let mut params: Vec<(&str, &str)> = Vec::new();
    if let Some(rest) = rest {
        for item in rest.split(',') {
            let (k, v) = item.split_once('=').ok_or_else(|| {
                Error::argument("scenario", format!("parameter '{}' in '{spec}' is not key=value", item.trim()))
            })?;
            let (k, v) = (k.trim(), v.trim());
            if k.is_empty() || v.is_empty() {
                return Err(Error::argument(
                    "scenario",
                    format!("parameter '{}' in '{spec}' is not key=value", item.trim()),
                ));
            }
            if params.iter().any(|(seen, _)| *seen == k) {
                return Err(Error::argument("scenario", format!("parameter '{k}' is given twice in '{spec}'")));
            }
            params.push((k, v));
        }
    }
    Ok((name, params))
}

/// Loads a built-in scenario from its spec (`trap`, `open`, `paper-city`,
/// `paper-city:seed=7`).
///
/// # Errors
/// `Error::Invalid` with field `scenario` for an unknown name, an unknown or
/// repeated parameter, or a bad value (the message lists what is known).
pub fn load(spec: &str) -> Result<Scenario> {
    // The scripted driving scenarios (`list_scripted`) load here too, without their script.
    if let Some(script) = load_script(spec)? {
        return Ok(script.scenario);
    }
    let (name, params) = parse_spec(spec)?;
    let builtin = BUILTINS.iter().find(|b| b.name == name).ok_or_else(|| {
        Error::argument("scenario", format!("unknown built-in scenario '{name}' (known: {})", known_names()))
    })?;
    for (k, _) in &params {
        if !builtin.parameters.contains(k) {
            let known = if builtin.parameters.is_empty() {
                "it takes none".to_string()
            } else {
                format!("known: {}", builtin.parameters.join(", "))
            };
            return Err(Error::argument(
                "scenario",
                format!("unknown parameter '{k}' for built-in scenario '{name}' ({known})"),
            ));
        }
    }
    match name {
        "trap" => trap(),
        "open" => open(),
        "paper-city" => {
            let seed = match params.iter().find(|(k, _)| *k == "seed") {
                Some((_, v)) => v.parse::<u64>().map_err(|_| {
                    Error::argument("scenario", format!("seed must be a non-negative integer, got '{v}'"))
                })?,
                None => 0,
            };
            paper_city(seed)
        }
        _ => Err(Error::Internal(format!("built-in '{name}' is listed but has no constructor"))),
    }
}

/// Loads a scripted driving scenario (`street-drive`, `city-drive[:seed=N]`, see
/// [`list_scripted`]) with its events and hidden obstacles; `None` for any other
/// spec. They are kept out of [`list`] and [`is_builtin`] (whose answers other code
/// and tests pin), but [`load`] loads their scenarios.
///
/// # Errors
/// As [`load`].
pub fn load_script(spec: &str) -> Result<Option<DriveScript>> {
    let (name, params) = parse_spec(spec)?;
    if name == "street-drive" || name == "city-drive" {
        let known: &[&str] = if name == "city-drive" { &["seed"] } else { &[] };
        if let Some((k, _)) = params.iter().find(|(k, _)| !known.contains(k)) {
            return Err(Error::argument("scenario", format!("unknown parameter '{k}' for built-in scenario '{name}'")));
        }
        return load_drive(spec).map(Some);
    }
    Ok(None)
}

fn load_drive(spec: &str) -> Result<DriveScript> {
    let (name, params) = parse_spec(spec)?;
    let seed = match params.iter().find(|(k, _)| *k == "seed") {
        Some((_, v)) => v
            .parse::<u64>()
            .map_err(|_| Error::argument("scenario", format!("seed must be a non-negative integer, got '{v}'")))?,
        None => 1,
    };
    if name == "street-drive" {
        street_drive()
    } else {
        city_drive(seed)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn spec_parsing() {
        assert_eq!(parse_spec("paper-city").unwrap(), ("paper-city", vec![]));
        assert_eq!(parse_spec("paper-city:seed=7").unwrap(), ("paper-city", vec![("seed", "7")]));
        assert_eq!(parse_spec(" x : a = 1 , b=2").unwrap(), ("x", vec![("a", "1"), ("b", "2")]));
        assert!(parse_spec("paper-city:").is_err());
        assert!(parse_spec("paper-city:seed").is_err());
        assert!(parse_spec("paper-city:seed=1,seed=2").unwrap_err().to_string().contains("twice"));
    }

    #[test]
    fn every_listed_builtin_loads() {
        for (name, description) in list() {
            assert!(!description.is_empty());
            assert!(is_builtin(name));
            let s = load(name).unwrap();
            assert!(is_builtin(&s.name) && s.name.starts_with(name));
        }
    }
}
