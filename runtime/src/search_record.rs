//! The record of a resumable search (a calibration, a system identification): the run's
//! configuration and every evaluated candidate, one JSON line each, in the run's folder.
//!
//! A search is deterministic given its configuration (seeded CMA-ES), so a resumed run asks
//! for the same candidates in the same order and reads their values back instead of playing
//! them again. A last line cut off by a killed process is played again, not an error; complete
//! lines are never rewritten.

use std::collections::HashMap;
use std::fmt::Debug;
use std::io::Write;
use std::path::{Path, PathBuf};

use serde::de::DeserializeOwned;
use serde::Serialize;

/// An evaluated candidate of a search.
pub trait Evaluated: Serialize + DeserializeOwned + Clone {
    /// The candidate's point, as the search proposed it (its identity in the record).
    fn point(&self) -> &[f64];
}

/// The exact bits of a point, as a map key.
pub fn point_key(x: &[f64]) -> String {
    x.iter().map(|v| format!("{:016x}", v.to_bits())).collect::<Vec<_>>().join("")
}

/// A run folder's record.
pub struct SearchRecord<E> {
    path: PathBuf,
    file: std::fs::File,
    cache: HashMap<String, E>,
}

impl<E: Evaluated> SearchRecord<E> {
    /// Open (or start) the record in `dir` for a run of `config`. A folder holding another
    /// configuration is refused; `identity` maps a configuration to the part that makes a run
    /// the same run (e.g. without its length, so a run can be stopped early or extended).
    pub fn open<C>(dir: &Path, config: &C, identity: impl Fn(&C) -> C) -> Result<Self, String>
    where
        C: Serialize + DeserializeOwned + PartialEq + Debug,
    {
        std::fs::create_dir_all(dir).map_err(|e| format!("{}: cannot create: {e}", dir.display()))?;
        let config_path = dir.join("config.json");
        let wanted = serde_json::to_string_pretty(config).map_err(|e| e.to_string())?;
        match std::fs::read_to_string(&config_path) {
            Ok(found) => {
                let found_config: C = serde_json::from_str(&found).map_err(|e| format!("{}: {e}", config_path.display()))?;
                if identity(&found_config) != identity(config) {
                    return Err(format!("{}: this folder holds a run with another configuration ({found_config:?}); use another folder", config_path.display()));
                }
            }
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
                std::fs::write(&config_path, wanted + "\n").map_err(|e| format!("{}: {e}", config_path.display()))?;
            }
            Err(e) => return Err(format!("{}: {e}", config_path.display())),
        }
        let path = dir.join("evaluations.jsonl");
        let mut cache = HashMap::new();
        if let Ok(text) = std::fs::read_to_string(&path) {
            let complete = text.ends_with('\n');
            let lines: Vec<&str> = text.lines().collect();
            for (i, line) in lines.iter().enumerate() {
                if i + 1 == lines.len() && !complete {
                    break;
                }
                let e: E = serde_json::from_str(line).map_err(|err| format!("{}:{}: {err}", path.display(), i + 1))?;
                cache.insert(point_key(e.point()), e);
            }
            if !complete && !lines.is_empty() {
                // Cut the partial line off in place, so that appends start on a line of their
                // own and no complete line is ever rewritten.
                let keep = text.rfind('\n').map_or(0, |i| i + 1) as u64;
                let file = std::fs::OpenOptions::new().write(true).open(&path).map_err(|e| format!("{}: {e}", path.display()))?;
                file.set_len(keep).and_then(|()| file.sync_all()).map_err(|e| format!("{}: {e}", path.display()))?;
            }
        }
        let file = std::fs::OpenOptions::new().create(true).append(true).open(&path).map_err(|e| format!("{}: {e}", path.display()))?;
        Ok(Self { path, file, cache })
    }

    /// The recorded evaluation of the point `x`, if any.
    pub fn get(&self, x: &[f64]) -> Option<&E> {
        self.cache.get(&point_key(x))
    }

    /// Append an evaluation (synced before returning).
    pub fn append(&mut self, e: &E) -> Result<(), String> {
        let line = serde_json::to_string(e).map_err(|err| err.to_string())? + "\n";
        self.file.write_all(line.as_bytes()).and_then(|()| self.file.sync_data()).map_err(|err| format!("{}: {err}", self.path.display()))?;
        self.cache.insert(point_key(e.point()), e.clone());
        Ok(())
    }
}
