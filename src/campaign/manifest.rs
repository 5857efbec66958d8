//! The manifest (`manifest.json`, [`Manifest`]) and the campaign copy (`campaign.yaml`) of a
//! campaign folder, and the check of a folder against a campaign before anything is written
//! ([`check_folder`]: the same campaign, or with `--extend` one that differs only in its stop
//! limits, [`check_extension`]).
//!
//! Invariants: the manifest and the campaign copy are written only after the folder's
//! campaign hash was checked against the campaign's, so only with the same content (or after
//! `--restart` discarded the folder's results, or with `--extend` where only stop limits
//! differ); each is written only when it does not already hold exactly its bytes, and then
//! through a temporary file unique to the writer, renamed into place, so that the processes
//! of one campaign writing at once leave one whole version, and readers see one whole version
//! or the other, never a mix.

use super::expand::{Campaign, SimSpec};
use crate::error::Error;
use crate::io;
use crate::oedometer::SceneConfig;
use serde::{Deserialize, Serialize};
use std::fs;
use std::path::Path;

/// Name of the manifest in a campaign folder.
pub const MANIFEST: &str = "manifest.json";
/// Name of the copy of the campaign file in a campaign folder.
pub const CAMPAIGN_COPY: &str = "campaign.yaml";
/// `format` of the manifest.
pub const MANIFEST_FORMAT: &str = "dembreak-campaign";

/// One simulation in the manifest.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ManifestSim {
    /// Simulation name.
    pub name: String,
    /// Its HDF5 file, relative to the folder.
    pub file: String,
    /// Breakage criterion.
    pub criterion: String,
    /// Seed.
    pub seed: u64,
    /// Weibull modulus.
    pub weibull_modulus: f64,
    /// Largest target stress, Pa.
    pub max_stress: f64,
    /// The variant's label (campaigns with `variants:`), else absent.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub variant: Option<String>,
    /// Settings beyond criterion, seed and modulus: the variant's and the sweep values
    /// (dotted key path -> value).
    pub sweep: serde_json::Map<String, serde_json::Value>,
}

/// `manifest.json` of a campaign folder.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Manifest {
    /// `"dembreak-campaign"`.
    pub format: String,
    /// 1.
    pub format_version: u32,
    /// Campaign name.
    pub name: String,
    /// Hash of the canonical resolved campaign ([`Campaign::hash`]).
    pub hash: String,
    /// Version of dembreak that wrote it.
    pub dembreak_version: String,
    /// The simulations, in expansion order.
    pub simulations: Vec<ManifestSim>,
}

impl Manifest {
    /// The manifest of a campaign.
    pub fn of(c: &Campaign) -> Self {
        Self {
            format: MANIFEST_FORMAT.into(),
            format_version: 1,
            name: c.name.clone(),
            hash: c.hash(),
            dembreak_version: io::DEMBREAK_VERSION.into(),
            simulations: c.simulations.iter().map(manifest_sim).collect(),
        }
    }

    /// Reads `<dir>/manifest.json`.
    pub fn read(dir: &Path) -> Result<Self, Error> {
        let p = dir.join(MANIFEST);
        let text = fs::read_to_string(&p).map_err(|e| Error::io(&p, e))?;
        serde_json::from_str(&text).map_err(|e| Error::input(format!("{}: {e}", p.display())))
    }
}

fn manifest_sim(s: &SimSpec) -> ManifestSim {
    let sweep = s
        .sweep
        .iter()
        .map(|(k, v)| {
            (
                k.clone(),
                serde_json::to_value(v).unwrap_or(serde_json::Value::Null),
            )
        })
        .collect();
    ManifestSim {
        name: s.name.clone(),
        file: format!("{}.h5", s.name),
        criterion: s.criterion.name().into(),
        seed: s.seed,
        weibull_modulus: s.weibull_modulus,
        max_stress: s.scene.stop.max_stress,
        variant: s.variant.clone(),
        sweep,
    }
}

/// Writes the folder's campaign copy (`source_text`, the text of the campaign file) and the
/// manifest of `c` into `out`, each unless it already holds exactly its bytes (see the module
/// documentation); `out` must have been checked with [`check_folder`].
pub fn write_manifest(out: &Path, c: &Campaign, source_text: &str) -> Result<(), Error> {
    let manifest =
        serde_json::to_string_pretty(&Manifest::of(c)).map_err(|e| Error::input(e.to_string()))?;
    write_if_changed(&out.join(CAMPAIGN_COPY), source_text.as_bytes())?;
    write_if_changed(&out.join(MANIFEST), manifest.as_bytes())
}

/// Writes `bytes` to `path` (atomically, see [`crate::io_util::write_atomic_shared`]) unless
/// the file already holds exactly them.
fn write_if_changed(path: &Path, bytes: &[u8]) -> Result<(), Error> {
    if fs::read(path).is_ok_and(|b| b == bytes) {
        return Ok(());
    }
    Ok(crate::io_util::write_atomic_shared(path, bytes)?)
}

/// The first setting (dotted path) in which two scenes differ outside `stop`, with both
/// values; None when they differ at most in their stop limits.
pub fn difference_outside_stop(a: &SceneConfig, b: &SceneConfig) -> Option<String> {
    fn first(a: &serde_json::Value, b: &serde_json::Value, path: &str) -> Option<String> {
        use serde_json::Value;
        match (a, b) {
            (Value::Object(x), Value::Object(y)) => {
                let mut keys: Vec<&String> = x.keys().chain(y.keys()).collect();
                keys.sort();
                keys.dedup();
                keys.into_iter().find_map(|k| {
                    let p = if path.is_empty() {
                        k.clone()
                    } else {
                        format!("{path}.{k}")
                    };
                    if p == "stop" {
                        return None;
                    }
                    match (x.get(k), y.get(k)) {
                        (Some(u), Some(v)) => first(u, v, &p),
                        (u, v) => Some(format!("{p} ({u:?} -> {v:?})")),
                    }
                })
            }
            _ if a == b => None,
            _ => Some(format!("{path} ({a} -> {b})")),
        }
    }
    match (serde_json::to_value(a), serde_json::to_value(b)) {
        (Ok(a), Ok(b)) => first(&a, &b, ""),
        _ => Some("(a scene that cannot be compared)".into()),
    }
}

/// Checks that campaign `new` extends the campaign `old` stored in a folder: the same
/// simulations in the same order, whose scenes differ at most in their stop limits.
pub fn check_extension(old: &Campaign, new: &Campaign) -> Result<(), Error> {
    let names = |c: &Campaign| {
        c.simulations
            .iter()
            .map(|s| s.name.clone())
            .collect::<Vec<_>>()
    };
    if old.name != new.name || names(old) != names(new) {
        return Err(Error::input(format!(
            "--extend: {} does not have the same simulations as the folder's campaign {} \
             (only the stop limits may change)",
            new.file.display(),
            old.name
        )));
    }
    for (a, b) in old.simulations.iter().zip(&new.simulations) {
        if let Some(d) = difference_outside_stop(&a.scene, &b.scene) {
            return Err(Error::input(format!(
                "--extend: simulation {} differs in {d}; only the stop limits (stop.*) may \
                 change when a campaign is extended",
                a.name
            )));
        }
    }
    Ok(())
}

/// Checks the output folder against the campaign before anything is written: a folder of a
/// different campaign (manifest hash mismatch) is refused unless `restart`, or, with
/// `extend`, unless the folder's campaign (its `campaign.yaml`) differs from `c` only in stop
/// limits ([`check_extension`]). A folder whose own `campaign.yaml` this binary resolves to
/// another hash than its manifest's (written by a dembreak whose defaults differ) is refused
/// with that reason, with or without `extend`. Returns the manifest found, if any.
pub fn check_folder(
    c: &Campaign,
    out: &Path,
    restart: bool,
    extend: bool,
) -> Result<Option<Manifest>, Error> {
    if !out.join(MANIFEST).exists() {
        return Ok(None);
    }
    let old = Manifest::read(out).map_err(|e| {
        Error::input(format!(
            "{e}: unreadable manifest; use --restart to discard the folder's results"
        ))
    })?;
    if old.hash != c.hash() && !restart {
        // The folder's own campaign file, resolved by this binary, to another hash than the
        // one the writing binary recorded: the two resolve the same file to other scenes.
        if let Ok((stored, _)) = Campaign::load(&out.join(CAMPAIGN_COPY)) {
            if stored.hash() != old.hash {
                return Err(Error::input(format!(
                    "{}: written by a dembreak that resolves the folder's {CAMPAIGN_COPY} to \
                     other scenes than this one does (hash {} there, {} here): a default or a \
                     setting changed between the two binaries, so the folder's results and new \
                     ones would not be of one model. Finish it with the binary that wrote it, \
                     or use --restart to discard its results, or --out to choose another \
                     folder",
                    out.display(),
                    old.hash,
                    stored.hash()
                )));
            }
        }
    }
    if old.hash != c.hash() && extend && !restart {
        let (stored, _) = Campaign::load(&out.join(CAMPAIGN_COPY))
            .map_err(|e| Error::input(format!("--extend: the folder's campaign: {e}")))?;
        check_extension(&stored, c)?;
        return Ok(Some(old));
    }
    if old.hash != c.hash() && !restart {
        let only_stop = Campaign::load(&out.join(CAMPAIGN_COPY))
            .is_ok_and(|(stored, _)| check_extension(&stored, c).is_ok());
        return Err(Error::input(format!(
            "{}: holds results of a different campaign ({} with hash {}; {} has hash {}): \
             refusing to mix them. Use --restart to discard those results, or --out to choose \
             another folder{}",
            out.display(),
            old.name,
            old.hash,
            c.file.display(),
            c.hash(),
            if only_stop {
                "; only stop limits differ: --extend continues the unfinished simulations \
                 under the new limits"
            } else {
                ""
            }
        )));
    }
    Ok(Some(old))
}
