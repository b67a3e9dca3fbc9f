//! How validation names a bad field: the file, line, column and field of each error, and
//! the limits every scene number is held to.

use super::error::{SceneError, line_column};
use super::schema::AvoidanceSpec;
use super::span_index::SpanIndex;
use omni_controllers::nsb::AvoidanceParams;
use std::path::Path;

/// The scene file being validated: how an error names its line, column and field.
pub(crate) struct Ctx<'a> {
    /// The file's text.
    pub text: &'a str,
    /// Its path.
    pub file: &'a Path,
    /// Where each field is in the text.
    pub index: SpanIndex,
}

impl Ctx<'_> {
    pub(crate) fn at(&self, offset: usize, field: Option<String>, message: impl Into<String>) -> SceneError {
        let (line, column) = line_column(self.text, offset);
        SceneError::Invalid {
            file: self.file.to_path_buf(),
            line,
            column,
            field,
            message: message.into(),
        }
    }

    pub(crate) fn err(&self, field: &str, message: impl Into<String>) -> SceneError {
        let offset = self.index.span_of(field).map_or(0, |s| s.start);
        self.at(offset, Some(field.to_string()), message)
    }

    pub(crate) fn positive(&self, field: &str, v: f64) -> Result<f64, SceneError> {
        if v > 0.0 {
            Ok(v)
        } else {
            Err(self.err(field, format!("must be greater than 0, found {}", number(v))))
        }
    }

    /// A speed (m/s): positive and at most [`MAX_SPEED`].
    pub(crate) fn speed(&self, field: &str, v: f64) -> Result<f64, SceneError> {
        let v = self.positive(field, v)?;
        if v > MAX_SPEED {
            return Err(self.err(
                field,
                format!(
                    "{} m/s is faster than any lab robot; at most {MAX_SPEED} m/s",
                    number(v)
                ),
            ));
        }
        Ok(v)
    }

    /// A point of the floor: each coordinate within [`MAX_COORDINATE`] of the origin.
    pub(crate) fn point(&self, field: &str, p: &[f64]) -> Result<(), SceneError> {
        match p.iter().find(|c| c.abs() > MAX_COORDINATE) {
            Some(c) => Err(self.err(
                field,
                format!(
                    "coordinate {} is more than {MAX_COORDINATE} m from the origin: a lab's floor is smaller (metres, not millimetres?)",
                    number(*c)
                ),
            )),
            None => Ok(()),
        }
    }

    /// `ratio = value / step` must be a whole number of steps.
    pub(crate) fn multiple_of_step(&self, field: &str, value: f64, step: f64) -> Result<u64, SceneError> {
        let n = (value / step).round();
        if n >= 1.0 && ((value / step) - n).abs() < 1e-6 {
            Ok(n as u64)
        } else {
            Err(self.err(
                field,
                format!("{value} s is not a whole number of world steps ({step} s); pick a multiple"),
            ))
        }
    }

    pub(crate) fn avoidance(&self, field: &str, a: &AvoidanceSpec) -> Result<AvoidanceParams, SceneError> {
        self.positive(&format!("{field}.distance"), a.distance)?;
        self.positive(&format!("{field}.gain"), a.gain)?;
        if a.sensing_factor < 1.0 {
            return Err(self.err(
                &format!("{field}.sensing_factor"),
                "must be at least 1 (a multiple of the distance)",
            ));
        }
        Ok(AvoidanceParams {
            distance: a.distance,
            gain: a.gain,
            sensing_factor: a.sensing_factor,
        })
    }

    pub(crate) fn need<T: Copy>(&self, field: &str, v: Option<T>, kind: &str) -> Result<T, SceneError> {
        v.ok_or_else(|| {
            self.err(
                "mission",
                format!("missing field `{field}`, needed by a `{kind}` mission"),
            )
        })
    }
}

/// How far from the origin a position may be (m): beyond it distances squared and the
/// plots' scales lose the millimetres a run is judged by.
pub const MAX_COORDINATE: f64 = 1000.0;

/// The highest speed limit a scene may give (m/s): ten times a fast lab robot's.
pub const MAX_SPEED: f64 = 10.0;

/// The longest run a scene may ask for (s): a simulated day, about 40 GB of logs for 100
/// robots at the default log period. Longer studies are soaks or sweeps of shorter runs.
pub const MAX_DURATION: f64 = 86_400.0;

/// A number for a message: plain when short, `1e300` rather than 301 digits.
pub fn number(v: f64) -> String {
    if v != 0.0 && (v.abs() >= 1e7 || v.abs() < 1e-4) {
        format!("{v:e}")
    } else {
        format!("{v}")
    }
}
