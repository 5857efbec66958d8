//! The campaign file: its schema, strict parsing with key paths in every error, and the
//! scene file of a single simulation.
//!
//! ```yaml
//! name: quick                 # campaign name: results go to runs/<name>/ by default
//! base:                       # a SceneConfig (docs/campaign.md lists every key)
//!   sample: {n_particles: 857}
//!   loading: {stress_increment: 0.5e6}
//! criteria: [q, p, sigma1, fmax]
//! seeds: [1, 2]
//! weibull_moduli: [3.3]
//! sweep:                      # dotted key paths into the base scene -> values
//!   numerics.dt_safety: [0.1, 0.2]
//! variants:                   # named one-at-a-time settings (label -> key path -> value)
//!   ref: {}
//!   dt03: {numerics.dt_safety: 0.3}
//! stop_by_criterion:          # where one criterion's simulations end (criterion -> stop.*)
//!   p: {max_stress: 20.0e6}
//! ```

use crate::breakage::Criterion;
use crate::error::InvalidValue;
use crate::oedometer::SceneConfig;
use serde::Deserialize;
use std::fmt;
use std::path::{Path, PathBuf};

/// An error in a campaign or scene file: which file, which key path, and what is wrong (the
/// message says what is allowed).
#[derive(Clone, Debug, PartialEq)]
pub struct SpecError {
    /// The file.
    pub file: PathBuf,
    /// Dotted key path of the offending value (`seeds[1]`, `base.sample.n_particles`), empty
    /// for the file as a whole.
    pub path: String,
    /// What is wrong and what is allowed.
    pub message: String,
    /// The scene's value behind the message (its field without the campaign's prefix, the
    /// value and what is allowed), when the scene's check found it.
    pub invalid: Option<Box<InvalidValue>>,
}

impl SpecError {
    /// An error at key path `path` of `file`.
    pub fn new(file: &Path, path: impl Into<String>, message: impl Into<String>) -> Self {
        Self {
            file: file.to_path_buf(),
            path: path.into(),
            message: message.into(),
            invalid: None,
        }
    }

    /// A value the scene's check refused ([`SceneConfig::validate`]), at key path `prefix` +
    /// its field (`prefix` is where the scene sits in the file: `base.`, or empty for a scene
    /// file).
    pub fn invalid(file: &Path, prefix: &str, e: InvalidValue) -> Self {
        Self {
            file: file.to_path_buf(),
            path: format!("{prefix}{}", e.field),
            message: e.to_string(),
            invalid: Some(Box::new(e)),
        }
    }
}

impl fmt::Display for SpecError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.path.is_empty() {
            write!(f, "{}: {}", self.file.display(), self.message)
        } else {
            write!(
                f,
                "{}: {}: {}",
                self.file.display(),
                self.path,
                self.message
            )
        }
    }
}

impl std::error::Error for SpecError {}

/// The campaign file as written (before expansion). Unknown keys are rejected.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CampaignSpec {
    /// Campaign name: letters, digits, `-`, `_`, `.` (not starting with `.`). Required.
    pub name: String,
    /// The scene every simulation starts from. Default: the default [`SceneConfig`].
    #[serde(default)]
    pub base: SceneConfig,
    /// Breakage criteria to run. Default: `[base.breakage.criterion]`.
    #[serde(default)]
    pub criteria: Option<Vec<Criterion>>,
    /// Seeds to run. Default: `[base.seed]`.
    #[serde(default)]
    pub seeds: Option<Vec<u64>>,
    /// Weibull moduli m to run (each > 0). Default: `[base.breakage.weibull_modulus]`.
    #[serde(default)]
    pub weibull_moduli: Option<Vec<f64>>,
    /// Further sweeps: dotted key path into the base scene (e.g. `numerics.dt_safety`) ->
    /// non-empty list of scalar values, in file order. Default: none.
    #[serde(default)]
    pub sweep: serde_yaml::Mapping,
    /// Named variants: label -> mapping of dotted key paths to scalar values, applied to the
    /// base together (not as a product). Each variant multiplies the other lists; its label
    /// ends the simulation name. An empty mapping (`ref: {}`) is the base itself. Default:
    /// none (one unnamed variant, the base).
    #[serde(default)]
    pub variants: serde_yaml::Mapping,
    /// Stop limits of one criterion's simulations: criterion name (one of `criteria`) ->
    /// mapping of `stop` keys (without the `stop.` prefix, e.g. `max_stress`) to scalar
    /// values, set on top of the base and the variants for every simulation of that
    /// criterion (a variant may not set the same key). Names are unchanged. Default: none.
    #[serde(default)]
    pub stop_by_criterion: serde_yaml::Mapping,
}

/// Deserialises YAML text strictly into `T`; an error carries the key path where it
/// happened and serde's message (which names the allowed keys, variants or type, and the
/// line and column).
pub fn from_yaml_str<T: serde::de::DeserializeOwned>(
    file: &Path,
    text: &str,
) -> Result<T, SpecError> {
    let de = serde_yaml::Deserializer::from_str(text);
    serde_path_to_error::deserialize(de).map_err(|e| {
        let path = e.path().to_string();
        let path = if path == "." { String::new() } else { path };
        let mut message = e.into_inner().to_string();
        // serde_yaml prefixes nested errors with its own (shorter) key path: keep one.
        if let Some((head, rest)) = message.split_once(": ") {
            if !head.contains(' ') && path.starts_with(head) {
                message = rest.to_string();
            }
        }
        SpecError::new(file, path, message)
    })
}

/// Reads a file, with the file name in the error.
pub fn read_text(file: &Path) -> Result<String, SpecError> {
    std::fs::read_to_string(file).map_err(|e| SpecError::new(file, "", format!("cannot read: {e}")))
}

/// Whether `name` is a plain, portable name for a campaign or a simulation file: non-empty,
/// only ASCII letters, digits, `-`, `_`, `.` and `+`, not starting with `.`.
pub fn is_plain_name(name: &str) -> bool {
    !name.is_empty()
        && !name.starts_with('.')
        && name
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || matches!(c, '-' | '_' | '.' | '+'))
}

impl CampaignSpec {
    /// Parses campaign YAML text (`file` names it in errors). Checks only the schema (keys and
    /// types); [`crate::campaign::Campaign::from_spec`] checks the values.
    pub fn parse(file: &Path, text: &str) -> Result<Self, SpecError> {
        let spec: CampaignSpec = from_yaml_str(file, text)?;
        if !is_plain_name(&spec.name) {
            return Err(SpecError::new(
                file,
                "name",
                format!(
                    "{:?}: must be a non-empty plain name (ASCII letters, digits, '-', '_', '.', '+'; \
                     not starting with '.')",
                    spec.name
                ),
            ));
        }
        Ok(spec)
    }

    /// Reads and parses a campaign file.
    pub fn load(file: &Path) -> Result<(Self, String), SpecError> {
        let text = read_text(file)?;
        Ok((Self::parse(file, &text)?, text))
    }
}

/// Reads a single-simulation scene file (the [`SceneConfig`] schema: `seed`,
/// `breakage.criterion` and `breakage.weibull_modulus` set inside it) and validates it.
pub fn load_scene(file: &Path) -> Result<SceneConfig, SpecError> {
    let text = read_text(file)?;
    let scene: SceneConfig = from_yaml_str(file, &text)?;
    scene
        .validate()
        .map_err(|e| SpecError::invalid(file, "", e))?;
    Ok(scene)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(text: &str) -> Result<CampaignSpec, SpecError> {
        CampaignSpec::parse(Path::new("c.yaml"), text)
    }

    #[test]
    fn unknown_keys_and_wrong_types_name_the_key_path() {
        let e = parse("name: a\nbase:\n  sample:\n    n_partcles: 3\n").unwrap_err();
        assert!(e.path.starts_with("base.sample"), "{e}");
        assert!(e.message.contains("n_partcles"), "{e}");
        assert!(
            e.message.contains("n_particles"),
            "allowed keys listed: {e}"
        );
        let e = parse("name: a\nseeds: [1, abc]\n").unwrap_err();
        assert_eq!(e.path, "seeds[1]", "{e}");
        assert!(e.message.contains("u64"), "{e}");
        let e = parse("name: a\ncriteria: [q, tau]\n").unwrap_err();
        assert_eq!(e.path, "criteria[1]", "{e}");
        assert!(e.message.contains("sigma1"), "{e}");
        let e = parse("name: a\nfoo: 1\n").unwrap_err();
        assert!(
            e.message.contains("foo") && e.message.contains("weibull_moduli"),
            "{e}"
        );
        let e = parse("name: a/b\n").unwrap_err();
        assert_eq!(e.path, "name");
    }

    #[test]
    fn scene_errors_keep_the_key_path() {
        let e = SpecError::invalid(
            Path::new("c.yaml"),
            "base.",
            InvalidValue::new("loading.servo_gain", 2, "must lie in (0, 1]"),
        );
        assert_eq!(e.path, "base.loading.servo_gain");
        assert_eq!(
            e.to_string(),
            "c.yaml: base.loading.servo_gain: loading.servo_gain = 2: must lie in (0, 1]"
        );
        assert_eq!(e.invalid.map(|v| v.value), Some("2".to_string()));
    }
}
