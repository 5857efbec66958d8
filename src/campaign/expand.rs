//! Expansion of a campaign into its simulations: the Cartesian product of criteria, Weibull
//! moduli, seeds, the `variants:` and the `sweep:` values, each a resolved and validated
//! [`SceneConfig`] with a stable readable name.
//!
//! Naming: `<criterion>-m<modulus>-s<seed>`, then `-<label>` of the variant (if any), then
//! one `-<key><value>` per sweep key in file order (`q-m3.3-s1-dt_safety0.1`), where `<key>` is the last segment of the dotted
//! path (the whole path with `.` replaced by `_` when two sweep paths share a last segment).
//! Numbers are written shortest: integers as integers, 1e-3 <= |x| < 1e6 in decimal, others
//! in exponent form (`1e-9`, `2.5e7`).

use super::hashed_scene::HashedScene;
use super::spec::{is_plain_name, CampaignSpec, SpecError};
use crate::breakage::Criterion;
use crate::oedometer::SceneConfig;
use serde::Serialize;
use serde_yaml::Value;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// (dotted key path, value) settings of a scene.
type Settings = Vec<(String, Value)>;

/// Keys that have their own sweep list and may not appear under `sweep:`.
const RESERVED: [(&str, &str); 3] = [
    ("seed", "seeds"),
    ("breakage.criterion", "criteria"),
    ("breakage.weibull_modulus", "weibull_moduli"),
];

/// One simulation of a campaign.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct SimSpec {
    /// Unique name; the output file is `<name>.h5`.
    pub name: String,
    /// Breakage criterion.
    pub criterion: Criterion,
    /// Seed.
    pub seed: u64,
    /// Weibull modulus m.
    pub weibull_modulus: f64,
    /// The variant's label, if the campaign has `variants:`.
    pub variant: Option<String>,
    /// The settings of this simulation beyond criterion, modulus and seed: the variant's
    /// (dotted key path, value) pairs, then the sweep values, in file order.
    pub sweep: Vec<(String, Value)>,
    /// The resolved scene (validated).
    pub scene: SceneConfig,
}

/// A resolved campaign: its name, source file and simulations in expansion order.
#[derive(Clone, Debug, PartialEq)]
pub struct Campaign {
    /// Campaign name.
    pub name: String,
    /// The file it was read from (for messages).
    pub file: PathBuf,
    /// The simulations.
    pub simulations: Vec<SimSpec>,
}

/// Formats a number for a simulation name (see the module documentation).
pub fn format_number(x: f64) -> String {
    let a = x.abs();
    if x == x.trunc() && a < 1e15 {
        if a < 1e6 {
            format!("{}", x as i64)
        } else {
            format!("{x:e}")
        }
    } else if (1e-3..1e6).contains(&a) {
        format!("{x}")
    } else {
        format!("{x:e}")
    }
}

/// The name part of a scalar YAML value.
fn value_label(v: &Value) -> String {
    let raw = match v {
        Value::Null => "null".to_string(),
        Value::Bool(b) => b.to_string(),
        Value::Number(n) => match (n.as_i64(), n.as_u64(), n.as_f64()) {
            (Some(i), _, _) => i.to_string(),
            (_, Some(u), _) => u.to_string(),
            (_, _, Some(f)) => format_number(f),
            _ => n.to_string(),
        },
        Value::String(s) => s.clone(),
        other => format!("{other:?}"),
    };
    raw.chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || matches!(c, '-' | '_' | '.' | '+') {
                c
            } else {
                '_'
            }
        })
        .collect()
}

/// Short text of a scalar value for messages.
fn value_text(v: &Value) -> String {
    serde_yaml::to_string(v)
        .map(|s| s.trim().to_string())
        .unwrap_or_else(|_| format!("{v:?}"))
}

/// Why a dotted key path cannot be set in a serialised scene (the caller adds the campaign
/// file and key).
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum KeyPathError {
    /// A segment before the last names a value, not a section.
    #[error("`{at}` is a value, not a section: `{path}` does not exist")]
    NotASection {
        /// The path up to the value.
        at: String,
        /// The whole path.
        path: String,
    },
    /// A segment names no key of its section.
    #[error(
        "unknown key path `{path}`: {} has no key `{key}`; allowed: {}",
        within(at),
        allowed.join(", ")
    )]
    UnknownKey {
        /// The whole path.
        path: String,
        /// The section searched (empty: the scene).
        at: String,
        /// The segment not found.
        key: String,
        /// The keys of that section.
        allowed: Vec<String>,
    },
    /// The path names a section, not a value.
    #[error("`{path}` is a section, not a value; sweep one of its keys: {}", keys.join(", "))]
    Section {
        /// The whole path.
        path: String,
        /// The key paths inside it.
        keys: Vec<String>,
    },
    /// The values set give a scene of the wrong types (serde's message).
    #[error("{0}")]
    Type(String),
}

/// The section `at` as messages name it.
fn within(at: &str) -> String {
    if at.is_empty() {
        "the scene".to_string()
    } else {
        format!("`{at}`")
    }
}

/// Sets the value at dotted key path `path` of a serialised scene. The path must name an
/// existing key whose value is a scalar or null (not a mapping); otherwise the error lists the
/// keys allowed at the first segment that does not match.
pub fn set_path(root: &mut Value, path: &str, value: Value) -> Result<(), KeyPathError> {
    let segments: Vec<&str> = path.split('.').collect();
    let mut node = root;
    for (depth, seg) in segments.iter().enumerate() {
        let here = segments[..depth].join(".");
        let map = match node {
            Value::Mapping(m) => m,
            _ => {
                return Err(KeyPathError::NotASection {
                    at: here,
                    path: path.to_string(),
                })
            }
        };
        let key = Value::String((*seg).to_string());
        if !map.contains_key(&key) {
            let allowed: Vec<String> = map
                .keys()
                .filter_map(|k| k.as_str().map(str::to_string))
                .collect();
            return Err(KeyPathError::UnknownKey {
                path: path.to_string(),
                at: here,
                key: (*seg).to_string(),
                allowed,
            });
        }
        node = map.get_mut(&key).expect("present");
    }
    if let Value::Mapping(m) = node {
        let keys: Vec<String> = m
            .keys()
            .filter_map(|k| k.as_str().map(|s| format!("{path}.{s}")))
            .collect();
        return Err(KeyPathError::Section {
            path: path.to_string(),
            keys,
        });
    }
    *node = value;
    Ok(())
}

/// Applies `(path, value)` settings to `base` generically: serialise to a YAML value, set
/// each path, deserialise back (type check) — without validation.
pub fn apply_settings(
    base: &SceneConfig,
    settings: &[(String, Value)],
) -> Result<SceneConfig, KeyPathError> {
    let mut v = serde_yaml::to_value(base).map_err(|e| KeyPathError::Type(e.to_string()))?;
    for (path, value) in settings {
        set_path(&mut v, path, value.clone())?;
    }
    serde_yaml::from_value(v).map_err(|e| KeyPathError::Type(e.to_string()))
}

/// A 64-bit FNV-1a hash of `bytes` (offset basis 0xcbf29ce484222325, prime 0x100000001b3):
/// h = (h XOR byte) * prime for each byte. Stable across platforms and versions.
pub fn fnv1a64(bytes: &[u8]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for &b in bytes {
        h ^= b as u64;
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    h
}

impl Campaign {
    /// Expands and checks a parsed campaign. Every value is checked before anything runs:
    /// non-empty lists, moduli > 0, sweep paths that exist and hold scalars, values of the
    /// right type, every resolved scene valid ([`SceneConfig::validate`]), unique names.
    /// The steps: the base scene, the lists ([`lists`]), the sweeps ([`sweeps`]), the
    /// variants ([`variants`]), then their product ([`product`]).
    pub fn from_spec(file: &Path, spec: &CampaignSpec) -> Result<Self, SpecError> {
        spec.base
            .validate()
            .map_err(|e| SpecError::invalid(file, "base.", e))?;
        let lists = lists(file, spec)?;
        let sweep = sweeps(file, spec)?;
        let variants = variants(file, spec)?;
        let stops = criterion_stops(file, spec, &lists, &variants)?;
        let simulations = product(file, spec, &lists, &sweep, &variants, &stops)?;
        Ok(Self {
            name: spec.name.clone(),
            file: file.to_path_buf(),
            simulations,
        })
    }

    /// Parses, expands and checks a campaign file (see [`Campaign::from_spec`]); returns the
    /// campaign and the file's text.
    pub fn load(file: &Path) -> Result<(Self, String), SpecError> {
        let (spec, text) = CampaignSpec::load(file)?;
        Ok((Self::from_spec(file, &spec)?, text))
    }

    /// The canonical text of the resolved campaign: JSON of the name and of every simulation
    /// (name and full resolved scene), in expansion order.
    /// Settings added since campaign folders were first written appear only where they
    /// differ from the value every scene had before them ([`super::hashed_scene`]).
    pub fn canonical_text(&self) -> String {
        #[derive(Serialize)]
        struct Canon<'a> {
            name: &'a str,
            simulations: Vec<(&'a str, HashedScene<'a>)>,
        }
        let c = Canon {
            name: &self.name,
            simulations: self
                .simulations
                .iter()
                .map(|s| (s.name.as_str(), HashedScene::of(&s.scene)))
                .collect(),
        };
        serde_json::to_string(&c).expect("a scene serialises")
    }

    /// Hash of the canonical resolved campaign, `fnv1a64:<16 hex digits>`: it changes
    /// whenever any resolved value of any simulation (or the set of simulations) changes,
    /// and not when the file is merely reformatted.
    pub fn hash(&self) -> String {
        format!("fnv1a64:{:016x}", fnv1a64(self.canonical_text().as_bytes()))
    }
}

/// The campaign's lists of criteria, seeds and Weibull moduli (each non-empty; a missing list is
/// the base scene's value).
struct Lists {
    criteria: Vec<Criterion>,
    seeds: Vec<u64>,
    moduli: Vec<f64>,
}

/// A sweep: its dotted key path and its values, in file order.
type Sweep = (String, Vec<Value>);

/// A variant: its label (None for the base alone) and its settings.
type Variant = (Option<String>, Settings);

/// Checks and resolves the lists `criteria`, `seeds` and `weibull_moduli`.
fn lists(file: &Path, spec: &CampaignSpec) -> Result<Lists, SpecError> {
    let err = |path: String, msg: String| SpecError::new(file, path, msg);
    let criteria = match &spec.criteria {
        Some(c) if c.is_empty() => {
            return Err(err(
                "criteria".into(),
                "empty list: give at least one of q, p, sigma1, fmax (or leave the key out \
                 to use base.breakage.criterion)"
                    .into(),
            ))
        }
        Some(c) => c.clone(),
        None => vec![spec.base.breakage.criterion],
    };
    let seeds = match &spec.seeds {
        Some(s) if s.is_empty() => {
            return Err(err(
                "seeds".into(),
                "empty list: give at least one seed (an integer >= 0), or leave the key out \
                 to use base.seed"
                    .into(),
            ))
        }
        Some(s) => s.clone(),
        None => vec![spec.base.seed],
    };
    let moduli = match &spec.weibull_moduli {
        Some(m) if m.is_empty() => {
            return Err(err(
                "weibull_moduli".into(),
                "empty list: give at least one Weibull modulus (a number > 0), or leave the \
                 key out to use base.breakage.weibull_modulus"
                    .into(),
            ))
        }
        Some(m) => m.clone(),
        None => vec![spec.base.breakage.weibull_modulus],
    };
    for (k, &m) in moduli.iter().enumerate() {
        if !(m > 0.0 && m.is_finite()) {
            return Err(err(
                format!("weibull_moduli[{k}]"),
                format!("{m}: a Weibull modulus must be a finite number > 0"),
            ));
        }
    }
    Ok(Lists {
        criteria,
        seeds,
        moduli,
    })
}

/// Checks the `sweep:` keys (strings, not reserved, lists of scalars, each value valid on the
/// base) and returns them in file order.
fn sweeps(file: &Path, spec: &CampaignSpec) -> Result<Vec<Sweep>, SpecError> {
    let err = |path: String, msg: String| SpecError::new(file, path, msg);
    // Sweep keys: strings, not reserved, lists of scalars, each value valid on the base.
    let mut sweep: Vec<(String, Vec<Value>)> = Vec::new();
    for (key, values) in &spec.sweep {
        let Some(path) = key.as_str() else {
            return Err(err(
                "sweep".into(),
                format!(
                    "key {}: must be a dotted key path of the scene such as numerics.dt_safety",
                    value_text(key)
                ),
            ));
        };
        let at = format!("sweep.{path}");
        if let Some((_, list)) = RESERVED.iter().find(|(p, _)| *p == path) {
            return Err(err(
                at,
                format!("`{path}` has its own list: use the top-level key `{list}`"),
            ));
        }
        let Value::Sequence(list) = values else {
            return Err(err(
                at,
                format!(
                    "{}: must be a list of values, e.g. [0.1, 0.2]",
                    value_text(values)
                ),
            ));
        };
        let mut probe =
            serde_yaml::to_value(&spec.base).map_err(|e| err(at.clone(), e.to_string()))?;
        set_path(&mut probe, path, Value::Null).map_err(|m| err(at.clone(), m.to_string()))?;
        if list.is_empty() {
            return Err(err(
                at,
                "empty list: give at least one value (or remove the key)".into(),
            ));
        }
        for (k, v) in list.iter().enumerate() {
            let vat = format!("{at}[{k}]");
            if matches!(v, Value::Sequence(_) | Value::Mapping(_) | Value::Tagged(_)) {
                return Err(err(
                    vat,
                    format!("{}: sweep values must be scalars", value_text(v)),
                ));
            }
            let scene = apply_settings(&spec.base, &[(path.to_string(), v.clone())])
                .map_err(|m| err(vat.clone(), format!("{}: {m}", value_text(v))))?;
            scene.validate().map_err(|m| {
                err(
                    vat.clone(),
                    format!("{} is not allowed: {m}", value_text(v)),
                )
            })?;
        }
        sweep.push((path.to_string(), list.clone()));
    }
    Ok(sweep)
}

/// The base with `settings` applied must resolve and validate; an error names `at`.
fn check_on_base(
    file: &Path,
    spec: &CampaignSpec,
    at: &str,
    settings: &Settings,
) -> Result<(), SpecError> {
    let err = |msg: String| SpecError::new(file, at.to_string(), msg);
    let scene = apply_settings(&spec.base, settings).map_err(|m| err(m.to_string()))?;
    scene
        .validate()
        .map_err(|m| err(format!("not allowed: {m}")))
}

/// A key set at `at` (variant or criterion stop) may not also be swept.
fn not_swept(file: &Path, spec: &CampaignSpec, at: &str, path: &str) -> Result<(), SpecError> {
    if spec.sweep.contains_key(path) {
        return Err(SpecError::new(
            file,
            at.to_string(),
            format!("`{path}` is also swept under `sweep:`: set it in one place"),
        ));
    }
    Ok(())
}

/// Checks the `variants:` (plain labels, each a mapping of valid scalar settings) and returns
/// them in file order, or the base alone when there are none.
fn variants(file: &Path, spec: &CampaignSpec) -> Result<Vec<Variant>, SpecError> {
    let err = |path: String, msg: String| SpecError::new(file, path, msg);
    // Variants: plain labels, each a mapping of valid scalar settings.
    let mut variants: Vec<(Option<String>, Settings)> = Vec::new();
    for (label, set) in &spec.variants {
        let Some(label) = label.as_str().filter(|l| is_plain_name(l)) else {
            return Err(err(
                "variants".into(),
                format!(
                    "label {}: must be a plain name (letters, digits, `-`, `_`, `.`, `+`)",
                    value_text(label)
                ),
            ));
        };
        let at = format!("variants.{label}");
        let Value::Mapping(set) = set else {
            return Err(err(
                at,
                format!(
                    "{}: must be a mapping of dotted key paths to values, e.g. \
                     {{numerics.dt_safety: 0.3}} ({{}} for the base itself)",
                    value_text(set)
                ),
            ));
        };
        let mut settings = Vec::new();
        for (key, v) in set {
            let Some(path) = key.as_str() else {
                return Err(err(
                    at,
                    format!("key {}: must be a dotted key path", value_text(key)),
                ));
            };
            let vat = format!("{at}.{path}");
            if let Some((_, list)) = RESERVED.iter().find(|(p, _)| *p == path) {
                return Err(err(
                    vat,
                    format!("`{path}` has its own list: use the top-level key `{list}`"),
                ));
            }
            not_swept(file, spec, &vat, path)?;
            if matches!(v, Value::Sequence(_) | Value::Mapping(_) | Value::Tagged(_)) {
                return Err(err(
                    vat,
                    format!("{}: variant values must be scalars", value_text(v)),
                ));
            }
            settings.push((path.to_string(), v.clone()));
        }
        check_on_base(file, spec, &at, &settings)?;
        variants.push((Some(label.to_string()), settings));
    }
    if variants.is_empty() {
        variants.push((None, Vec::new()));
    }
    Ok(variants)
}

/// Checks `stop_by_criterion:` (criteria of the campaign, each a mapping of `stop` keys to
/// scalars that no variant sets) and returns each criterion's settings as `stop.<key>` paths.
fn criterion_stops(
    file: &Path,
    spec: &CampaignSpec,
    lists: &Lists,
    variants: &[Variant],
) -> Result<BTreeMap<String, Settings>, SpecError> {
    let err = |path: String, msg: String| SpecError::new(file, path, msg);
    let mut out = BTreeMap::new();
    for (name, set) in &spec.stop_by_criterion {
        let Some(name) = name
            .as_str()
            .filter(|n| lists.criteria.iter().any(|c| c.name() == *n))
        else {
            let listed: Vec<&str> = lists.criteria.iter().map(|c| c.name()).collect();
            return Err(err(
                "stop_by_criterion".into(),
                format!(
                    "key {}: must be one of the campaign's criteria ({})",
                    value_text(name),
                    listed.join(", ")
                ),
            ));
        };
        let at = format!("stop_by_criterion.{name}");
        let Value::Mapping(set) = set else {
            return Err(err(
                at,
                format!(
                    "{}: must be a mapping of stop keys to values, e.g. {{max_stress: 20.0e6}}",
                    value_text(set)
                ),
            ));
        };
        let mut settings = Vec::new();
        for (key, v) in set {
            let Some(key) = key.as_str() else {
                return Err(err(
                    at,
                    format!("key {}: must be a stop key", value_text(key)),
                ));
            };
            let path = format!("stop.{key}");
            let vat = format!("{at}.{key}");
            if matches!(v, Value::Sequence(_) | Value::Mapping(_) | Value::Tagged(_)) {
                return Err(err(vat, format!("{}: must be a scalar", value_text(v))));
            }
            if let Some((label, _)) = variants
                .iter()
                .find(|(_, vs)| vs.iter().any(|(p, _)| *p == path))
            {
                return Err(err(
                    vat,
                    format!(
                        "`{path}` is also set by variant {}: set it in one place",
                        label.as_deref().unwrap_or("-")
                    ),
                ));
            }
            not_swept(file, spec, &vat, &path)?;
            settings.push((path, v.clone()));
        }
        check_on_base(file, spec, &at, &settings)?;
        out.insert(name.to_string(), settings);
    }
    Ok(out)
}

/// The label of each sweep key in simulation names: its last segment, or the whole path
/// with `_` for `.` when two sweep paths share a last segment.
fn sweep_labels(sweep: &[Sweep]) -> Vec<String> {
    // Labels of the sweep keys in names.
    let mut last_count: BTreeMap<&str, usize> = BTreeMap::new();
    for (p, _) in sweep {
        *last_count
            .entry(p.rsplit('.').next().unwrap_or(p))
            .or_default() += 1;
    }
    sweep
        .iter()
        .map(|(p, _)| {
            let last = p.rsplit('.').next().unwrap_or(p);
            if last_count[last] > 1 {
                p.replace('.', "_")
            } else {
                last.to_string()
            }
        })
        .collect()
}

/// The simulations: criteria x moduli x seeds x variants x sweep values (last sweep key
/// fastest), each named, resolved (with its criterion's `stop_by_criterion`) and validated,
/// with unique names.
fn product(
    file: &Path,
    spec: &CampaignSpec,
    lists: &Lists,
    sweep: &[Sweep],
    variants: &[Variant],
    stops: &BTreeMap<String, Settings>,
) -> Result<Vec<SimSpec>, SpecError> {
    let err = |path: String, msg: String| SpecError::new(file, path, msg);
    let Lists {
        criteria,
        seeds,
        moduli,
    } = lists;
    let labels = sweep_labels(sweep);
    // Cartesian product of the sweep values, last key fastest.
    let mut combos: Vec<Vec<usize>> = vec![Vec::new()];
    for (_, values) in sweep {
        combos = combos
            .into_iter()
            .flat_map(|c| {
                (0..values.len()).map(move |i| {
                    let mut c = c.clone();
                    c.push(i);
                    c
                })
            })
            .collect();
    }
    let mut simulations = Vec::new();
    let mut seen: BTreeMap<String, usize> = BTreeMap::new();
    for &criterion in criteria {
        for &m in moduli {
            for &seed in seeds {
                for ((variant, vset), combo) in variants
                    .iter()
                    .flat_map(|v| combos.iter().map(move |c| (v, c)))
                {
                    let mut name = format!("{}-m{}-s{}", criterion.name(), format_number(m), seed);
                    if let Some(label) = variant {
                        name.push('-');
                        name.push_str(label);
                    }
                    let mut settings = vec![
                        ("seed".to_string(), Value::from(seed)),
                        (
                            "breakage.criterion".to_string(),
                            Value::from(criterion.name()),
                        ),
                        ("breakage.weibull_modulus".to_string(), Value::from(m)),
                    ];
                    let mut sim_sweep = vset.clone();
                    settings.extend(vset.iter().cloned());
                    for (k, &i) in combo.iter().enumerate() {
                        let v = sweep[k].1[i].clone();
                        name.push('-');
                        name.push_str(&labels[k]);
                        name.push_str(&value_label(&v));
                        settings.push((sweep[k].0.clone(), v.clone()));
                        sim_sweep.push((sweep[k].0.clone(), v));
                    }
                    if let Some(stop) = stops.get(criterion.name()) {
                        settings.extend(stop.iter().cloned());
                    }
                    let scene = apply_settings(&spec.base, &settings)
                        .map_err(|m| err(name.clone(), m.to_string()))?;
                    scene
                        .validate()
                        .map_err(|m| err(String::new(), format!("simulation {name}: {m}")))?;
                    if !is_plain_name(&name) {
                        return Err(err(
                            String::new(),
                            format!("simulation name {name:?} is not a plain file name"),
                        ));
                    }
                    if let Some(&first) = seen.get(&name) {
                        return Err(err(
                            String::new(),
                            format!(
                                "simulations {first} and {} are both named {name}: make the \
                                 list values distinct (names use the values as written \
                                 shortest)",
                                simulations.len()
                            ),
                        ));
                    }
                    seen.insert(name.clone(), simulations.len());
                    simulations.push(SimSpec {
                        name,
                        criterion,
                        seed,
                        weibull_modulus: m,
                        variant: variant.clone(),
                        sweep: sim_sweep,
                        scene,
                    });
                }
            }
        }
    }
    Ok(simulations)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_in_names_are_short() {
        assert_eq!(format_number(3.3), "3.3");
        assert_eq!(format_number(10.0), "10");
        assert_eq!(format_number(0.1), "0.1");
        assert_eq!(format_number(1e-9), "1e-9");
        assert_eq!(format_number(2.5e7), "2.5e7");
        assert_eq!(format_number(125e3), "125000");
    }

    #[test]
    fn fnv1a_matches_the_reference_vectors() {
        assert_eq!(fnv1a64(b""), 0xcbf29ce484222325);
        assert_eq!(fnv1a64(b"a"), 0xaf63dc4c8601ec8c);
        assert_eq!(fnv1a64(b"foobar"), 0x85944171f73967e8);
    }

    #[test]
    fn set_path_rejects_unknown_and_section_paths() {
        let mut v = serde_yaml::to_value(SceneConfig::default()).unwrap();
        let e = set_path(&mut v, "numerics.dt_safty", Value::from(0.1)).unwrap_err();
        assert!(e.to_string().contains("dt_safety"), "{e}");
        assert!(matches!(&e, KeyPathError::UnknownKey { key, .. } if key == "dt_safty"));
        let e = set_path(&mut v, "numerics", Value::from(0.1)).unwrap_err();
        assert!(e.to_string().contains("section"), "{e}");
        set_path(&mut v, "breakage.min_diameter", Value::from(1e-4)).unwrap();
        let s: SceneConfig = serde_yaml::from_value(v).unwrap();
        assert_eq!(s.breakage.min_diameter, Some(1e-4));
    }
}
