//! One error type for the library: "your input" (bad file, argument or value) versus
//! "our bug" (an internal invariant broken), so callers and the Python binding can map
//! them to `ValueError` and `RuntimeError` respectively.

use std::fmt;

/// Result alias used throughout the crate.
pub type Result<T, E = Error> = std::result::Result<T, E>;

/// Errors returned by the library. Library code never panics on user input.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// The input is invalid. `origin` names the file or argument, `field` the value
    /// inside it (dotted path, may be empty) and `reason` says what is wrong.
    #[error("{}", InvalidDisplay { origin, field, reason })]
    Invalid { origin: String, field: String, reason: String },
    /// Reading or writing a file failed.
    #[error("{path}: {message}")]
    Io { path: String, message: String },
    /// An internal invariant was broken: this is a bug in apapf, please report it.
    #[error("internal error (a bug in apapf): {0}")]
    Internal(String),
}

struct InvalidDisplay<'a> {
    origin: &'a str,
    field: &'a str,
    reason: &'a str,
}

impl fmt::Display for InvalidDisplay<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match (self.origin.is_empty(), self.field.is_empty()) {
            (false, false) => write!(f, "{}: {}: {}", self.origin, self.field, self.reason),
            (false, true) => write!(f, "{}: {}", self.origin, self.reason),
            (true, false) => write!(f, "{}: {}", self.field, self.reason),
            (true, true) => write!(f, "{}", self.reason),
        }
    }
}

impl Error {
    /// Invalid input in `origin` (file or argument name) at `field` because of `reason`.
    pub fn invalid(origin: impl Into<String>, field: impl Into<String>, reason: impl Into<String>) -> Self {
        Error::Invalid { origin: origin.into(), field: field.into(), reason: reason.into() }
    }

    /// Invalid value of a named argument or field, without a file.
    pub fn argument(field: impl Into<String>, reason: impl Into<String>) -> Self {
        Error::invalid("", field, reason)
    }

    /// An I/O failure on `path`.
    pub fn io(path: impl AsRef<std::path::Path>, err: impl fmt::Display) -> Self {
        Error::Io { path: path.as_ref().display().to_string(), message: err.to_string() }
    }

    /// Same error with `origin` set (for errors built before the file name was known).
    pub fn in_source(self, new_source: impl Into<String>) -> Self {
        match self {
            Error::Invalid { origin, field, reason } if origin.is_empty() => {
                Error::Invalid { origin: new_source.into(), field, reason }
            }
            other => other,
        }
    }

    /// Same error with `prefix.` prepended to its field path.
    pub fn in_field(self, prefix: &str) -> Self {
        match self {
            Error::Invalid { origin, field, reason } => {
                let field = if field.is_empty() { prefix.to_string() } else { format!("{prefix}.{field}") };
                Error::Invalid { origin, field, reason }
            }
            other => other,
        }
    }

    /// True when the error is the user's input, not a bug.
    pub fn is_user_error(&self) -> bool {
        !matches!(self, Error::Internal(_))
    }
}

/// A number as error messages show it: plain for everyday magnitudes (`30`, `-5`,
/// `0.25`), scientific beyond them (`1e308`, `-5e62`, `1e-9`), so a hostile value
/// does not turn a one-line message into 300 digits.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Num(pub f64);

impl fmt::Display for Num {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let v = self.0;
        if !v.is_finite() || v == 0.0 || (1e-6..1e12).contains(&v.abs()) {
            write!(f, "{v}")
        } else {
            write!(f, "{v:e}")
        }
    }
}

/// Checks that `value` is finite, naming `field` otherwise.
pub fn require_finite(field: &str, value: f64) -> Result<f64> {
    if value.is_finite() {
        Ok(value)
    } else {
        Err(Error::argument(field, format!("must be a finite number, got {}", Num(value))))
    }
}

/// Checks that `value` is finite and strictly positive.
pub fn require_positive(field: &str, value: f64) -> Result<f64> {
    require_finite(field, value)?;
    if value > 0.0 {
        Ok(value)
    } else {
        Err(Error::argument(field, format!("must be positive, got {}", Num(value))))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn invalid_message_names_file_field_and_reason() {
        let e = Error::invalid("a.toml", "obstacles[2].radius", "must be positive, got -1");
        assert_eq!(e.to_string(), "a.toml: obstacles[2].radius: must be positive, got -1");
        let e = Error::argument("radius", "bad").in_source("b.json").in_field("obstacles[0]");
        assert_eq!(e.to_string(), "b.json: obstacles[0].radius: bad");
    }

    #[test]
    fn finite_and_positive_checks() {
        assert!(require_finite("x", f64::NAN).is_err());
        assert!(require_positive("x", 0.0).is_err());
        assert_eq!(require_positive("x", 2.0).unwrap(), 2.0);
    }
}

#[cfg(test)]
mod number_format_tests {
    use super::Num;

    #[test]
    fn everyday_numbers_stay_plain_and_hostile_ones_stay_short() {
        for (v, shown) in
            [(30.0, "30"), (-5.0, "-5"), (0.25, "0.25"), (-1e6, "-1000000"), (1e9, "1000000000"), (0.0, "0")]
        {
            assert_eq!(Num(v).to_string(), shown);
        }
        for (v, shown) in
            [(1e308, "1e308"), (-5e62, "-5e62"), (1e-9, "1e-9"), (f64::NAN, "NaN"), (f64::NEG_INFINITY, "-inf")]
        {
            assert_eq!(Num(v).to_string(), shown);
        }
        assert!(Num(-f64::MAX).to_string().len() < 30);
    }
}
