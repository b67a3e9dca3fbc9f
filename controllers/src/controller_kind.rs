//! The control laws a program knows by name: scenes and robot configurations choose one
//! (`[controller] kind`), with the law's own parameters in a table the law reads and
//! checks itself. The thesis' law is always there as `thesis`; a user's program registers
//! its own before it loads a scene ([`register`]).

use crate::agent::Agent;
use crate::agent_config::AgentConfig;
use crate::controller::Controller;
use crate::geometry::Pose2;
use crate::thesis_controller::THESIS_COLUMNS;
use std::sync::{OnceLock, RwLock};

/// What is wrong with a law's own parameters.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ParamError {
    /// The field within the law's table (empty: the table as a whole).
    pub field: String,
    /// What is wrong, and the fix.
    pub message: String,
}

impl std::fmt::Display for ParamError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        if self.field.is_empty() {
            f.write_str(&self.message)
        } else {
            write!(f, "field `{}`: {}", self.field, self.message)
        }
    }
}

impl std::error::Error for ParamError {}

/// `value` read as a law's parameters `P` (serde), the field named in the error where
/// serde names it (a missing or unknown field).
pub fn read_params<P: serde::de::DeserializeOwned>(value: &serde_json::Value) -> Result<P, ParamError> {
    let empty = serde_json::Value::Object(Default::default());
    let value = if value.is_null() { &empty } else { value };
    P::deserialize(value).map_err(|e| {
        let message = e.to_string();
        // serde names a missing or unknown field between backticks.
        let field = message
            .split('`')
            .nth(1)
            .filter(|_| message.contains("field"))
            .unwrap_or("")
            .to_string();
        ParamError { field, message }
    })
}

/// A control law that scenes choose by name.
pub trait ControllerKind: Send + Sync {
    /// The name `[controller] kind` gives (letters, digits and `-`).
    fn name(&self) -> &'static str;

    /// The own `agents.csv` columns of its controllers (every robot's the same).
    fn columns(&self) -> &'static [&'static str];

    /// Checks its own parameters (the scene's `[controller.params]`, as JSON).
    fn check(&self, params: &serde_json::Value) -> Result<(), ParamError>;

    /// The controller of robot `common.robot`, its common configuration `common` (the
    /// robot's geometry, servo curve, limits, period, observer gains, avoidance; a law
    /// uses what it needs), starting believing it is at `start`.
    fn build(
        &self,
        common: &AgentConfig,
        params: &serde_json::Value,
        start: Pose2,
    ) -> Result<Box<dyn Controller>, String>;
}

/// The thesis' law (`kind = "thesis"`, the default): its parameters are `[controller]`'s
/// own fields.
pub struct ThesisKind;

impl ControllerKind for ThesisKind {
    fn name(&self) -> &'static str {
        "thesis"
    }

    fn columns(&self) -> &'static [&'static str] {
        &THESIS_COLUMNS
    }

    fn check(&self, params: &serde_json::Value) -> Result<(), ParamError> {
        match params {
            serde_json::Value::Null => Ok(()),
            serde_json::Value::Object(m) if m.is_empty() => Ok(()),
            _ => Err(ParamError {
                field: String::new(),
                message: "the thesis controller takes no table of its own: its parameters are [controller]'s fields"
                    .into(),
            }),
        }
    }

    fn build(
        &self,
        common: &AgentConfig,
        _params: &serde_json::Value,
        start: Pose2,
    ) -> Result<Box<dyn Controller>, String> {
        Agent::new(common.clone(), start, 0.0)
            .map(|a| Box::new(a) as Box<dyn Controller>)
            .map_err(|e| e.to_string())
    }
}

/// Which law a robot runs, and the law's own parameters.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ControllerChoice {
    /// The law's name ([`kind_names`]).
    pub kind: String,
    /// Its own parameters (its table; `null` for none).
    #[serde(default)]
    pub params: serde_json::Value,
}

impl Default for ControllerChoice {
    fn default() -> Self {
        Self {
            kind: "thesis".into(),
            params: serde_json::Value::Null,
        }
    }
}

impl ControllerChoice {
    /// The kind chosen, or what to choose instead.
    pub fn law(&self) -> Result<&'static dyn ControllerKind, String> {
        kind(&self.kind).ok_or_else(|| {
            format!(
                "`{}` is not a controller this program knows; it knows {} (a program of your own registers its laws: docs/controllers.md)",
                self.kind,
                kind_names().join(", ")
            )
        })
    }

    /// The controller of the robot configured by `common`, starting at `start`.
    pub fn build(&self, common: &AgentConfig, start: Pose2) -> Result<Box<dyn Controller>, String> {
        self.law()?.build(common, &self.params, start)
    }

    /// Its controllers' own `agents.csv` columns.
    pub fn columns(&self) -> &'static [&'static str] {
        self.law().map_or(&[], |k| k.columns())
    }
}

fn registry() -> &'static RwLock<Vec<&'static dyn ControllerKind>> {
    static KINDS: OnceLock<RwLock<Vec<&'static dyn ControllerKind>>> = OnceLock::new();
    KINDS.get_or_init(|| RwLock::new(vec![&ThesisKind]))
}

/// Makes `kind` known by its name to everything this process loads from now on; a kind
/// of the same name is replaced.
pub fn register(kind: &'static dyn ControllerKind) {
    let mut kinds = registry().write().unwrap_or_else(|p| p.into_inner());
    kinds.retain(|k| k.name() != kind.name());
    kinds.push(kind);
}

/// The kind named `name`, if this process knows one.
pub fn kind(name: &str) -> Option<&'static dyn ControllerKind> {
    let kinds = registry().read().unwrap_or_else(|p| p.into_inner());
    kinds.iter().copied().find(|k| k.name() == name)
}

/// The names of the kinds this process knows, the thesis' first.
pub fn kind_names() -> Vec<&'static str> {
    let kinds = registry().read().unwrap_or_else(|p| p.into_inner());
    kinds.iter().map(|k| k.name()).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(Debug, serde::Deserialize)]
    #[serde(deny_unknown_fields)]
    struct Gains {
        gain: f64,
    }

    #[test]
    fn a_law_s_parameters_name_the_field_that_is_wrong() {
        let ok: Gains = read_params(&serde_json::json!({"gain": 0.5})).unwrap();
        assert_eq!(ok.gain, 0.5);
        let e = read_params::<Gains>(&serde_json::json!({})).unwrap_err();
        assert_eq!(e.field, "gain");
        let e = read_params::<Gains>(&serde_json::json!({"gain": 1.0, "gian": 2.0})).unwrap_err();
        assert_eq!(e.field, "gian");
        assert!(e.to_string().starts_with("field `gian`: unknown field"), "{e}");
    }

    #[test]
    fn the_thesis_is_always_known_and_takes_no_table() {
        assert_eq!(kind_names()[0], "thesis");
        let thesis = kind("thesis").unwrap();
        assert!(thesis.check(&serde_json::Value::Null).is_ok());
        assert!(thesis.check(&serde_json::json!({"gain": 1})).is_err());
        assert!(kind("no-such-law").is_none());
    }
}
