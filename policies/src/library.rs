//! The policy library: policies by name, as the runtime and the study refer to them.
//!
//! `policies/library/manifest.toml` lists every policy with its role, kind (built in, or an
//! ONNX file in the same folder), style and provenance; an ONNX entry also carries the file's
//! sha256, checked at load, so that a record that names a policy names exactly one network.
//! The shipped library is embedded in the binary ([`Library::shipped`]); a researcher's own
//! folder can be loaded instead ([`Library::load`]).

use std::path::{Path, PathBuf};

use fencing_game::Arena;
use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};

use crate::attackers::{HumanMotion, PersonModel, PersonPopulation, Strategy, SyntheticPlayer};
use crate::heuristic::{HClose, HeuristicConfig, HeuristicDefender, HEURISTIC, HEURISTIC_AS_PRINTED};
use crate::onnx::{OnnxError, OnnxPolicy};
use crate::policy::{Policy, Role};

/// How a library entry is implemented.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum EntryKind {
    /// Implemented in this crate.
    Builtin,
    /// An ONNX file beside the manifest.
    Onnx,
}

/// One manifest entry.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LibraryEntry {
    /// The name the runtime and the protocols use.
    pub name: String,
    /// Which bat it moves.
    pub role: Role,
    /// Built in or ONNX.
    pub kind: EntryKind,
    /// The ONNX file, relative to the manifest (ONNX entries only).
    #[serde(default)]
    pub file: Option<String>,
    /// The file's sha256, hex (ONNX entries only).
    #[serde(default)]
    pub sha256: Option<String>,
    /// Its gameplay style, in words.
    pub style: String,
    /// Where it comes from (training seed and commit, or the source file).
    pub provenance: String,
    /// The entry whose network this file's is, weight for weight (ONNX entries only): a copy,
    /// which Algorithm 3 can hand out (a phase-two run's last block draws the attacker it trains
    /// against from the run's history, which begins with the warm-start attacker).
    /// `policies/tests/library.rs` checks it against the files' weights both ways.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub same_weights_as: Option<String>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct Manifest {
    policy: Vec<LibraryEntry>,
}

/// A library that cannot be used, or a policy it cannot give.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum LibraryError {
    /// The manifest could not be read.
    #[error("{path}: cannot read: {message}")]
    Read {
        /// The file.
        path: PathBuf,
        /// Why.
        message: String,
    },
    /// The manifest is malformed (toml's message names the line).
    #[error("{path}: {message}")]
    Parse {
        /// The manifest.
        path: PathBuf,
        /// What is wrong.
        message: String,
    },
    /// An entry is inconsistent.
    #[error("{path}: policy `{name}`: {reason}")]
    Entry {
        /// The manifest.
        path: PathBuf,
        /// The entry's name.
        name: String,
        /// What is wrong.
        reason: String,
    },
    /// No such policy.
    #[error("no policy `{name}` in the library (it has: {known})")]
    Unknown {
        /// The name asked for.
        name: String,
        /// The names it has.
        known: String,
    },
    /// The policy exists but has the other role.
    #[error("policy `{name}` has the role {actual}, not {wanted}")]
    WrongRole {
        /// The name.
        name: String,
        /// Its role.
        actual: Role,
        /// The role asked for.
        wanted: Role,
    },
    /// The ONNX file was refused.
    #[error(transparent)]
    Onnx(#[from] OnnxError),
}

/// The library.
#[derive(Debug, Clone)]
pub struct Library {
    dir: Option<PathBuf>,
    manifest_path: PathBuf,
    entries: Vec<LibraryEntry>,
    /// The population the built-in `person` is drawn from.
    person_population: PersonPopulation,
}

/// The built-in attacker name of the person model ([`PersonModel`], drawn from the library's
/// [`PersonPopulation`], by default the calibrated one, [`PersonPopulation::fitted`]; traits
/// from the first reset's seed).
pub const PERSON: &str = "person";

/// The attacker name of a real participant holding the bat on the tracker: not a library entry
/// (nothing here moves that bat), but the name the records carry for such games. (It was
/// `person` until the person model took that name.)
pub const PARTICIPANT: &str = "participant";

const SHIPPED_MANIFEST: &str = include_str!("../library/manifest.toml");

/// The sha256 of a file, hex.
pub fn sha256_hex(bytes: &[u8]) -> String {
    Sha256::digest(bytes).iter().map(|b| format!("{b:02x}")).collect()
}

impl Library {
    /// The library shipped with the project, its manifest embedded in the binary. Its ONNX
    /// entries (the trained policies) are read from `policies/library` beside the sources.
    pub fn shipped() -> Library {
        let path = PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/library/manifest.toml"));
        Self::parse(SHIPPED_MANIFEST, &path, path.parent().map(Path::to_owned)).expect("the shipped manifest is checked by the tests")
    }

    /// A library from a folder holding `manifest.toml`.
    pub fn load(dir: &Path) -> Result<Library, LibraryError> {
        let path = dir.join("manifest.toml");
        let text = std::fs::read_to_string(&path).map_err(|e| LibraryError::Read { path: path.clone(), message: e.to_string() })?;
        Self::parse(&text, &path, Some(dir.to_owned()))
    }

    /// A library from a manifest's text; `path` names it in errors, and its ONNX files are in
    /// `dir` (the current directory when `None`).
    pub fn parse(text: &str, path: &Path, dir: Option<PathBuf>) -> Result<Library, LibraryError> {
        let manifest: Manifest = toml::from_str(text).map_err(|e| LibraryError::Parse { path: path.to_owned(), message: e.to_string().trim_end().to_owned() })?;
        let entry_error = |name: &str, reason: String| LibraryError::Entry { path: path.to_owned(), name: name.to_owned(), reason };
        let mut seen = std::collections::HashSet::new();
        for e in &manifest.policy {
            if !seen.insert(e.name.clone()) {
                return Err(entry_error(&e.name, "listed twice".into()));
            }
            if let Some(other) = &e.same_weights_as {
                let valid = e.kind == EntryKind::Onnx && manifest.policy.iter().any(|o| &o.name == other && o.name != e.name && o.kind == EntryKind::Onnx && o.role == e.role);
                if !valid {
                    return Err(entry_error(&e.name, format!("`same_weights_as = {other:?}`: an onnx entry's field, naming another onnx {} of the manifest", e.role)));
                }
            }
            match e.kind {
                EntryKind::Builtin => {
                    let known = match e.role {
                        Role::Defender => e.name == HEURISTIC || e.name == HEURISTIC_AS_PRINTED,
                        Role::Attacker => e.name.parse::<crate::attackers::SyntheticAttacker>().is_ok(),
                    };
                    if !known {
                        return Err(entry_error(&e.name, format!("no built-in {} of that name", e.role)));
                    }
                }
                EntryKind::Onnx => {
                    let (Some(file), Some(_)) = (&e.file, &e.sha256) else {
                        return Err(entry_error(&e.name, "an onnx entry needs `file` and `sha256`".into()));
                    };
                    // A file of the library's own folder: an absolute path or `..` could name
                    // any file, a device (`/dev/zero` is read without end) or a FIFO that blocks.
                    if !Path::new(file).components().all(|c| matches!(c, std::path::Component::Normal(_))) {
                        return Err(entry_error(&e.name, format!("`file = {file:?}` must be a path inside the library's folder (no `..`, not absolute)")));
                    }
                }
            }
        }
        Ok(Library { dir, manifest_path: path.to_owned(), entries: manifest.policy, person_population: PersonPopulation::fitted() })
    }

    /// The same library with the built-in `person` drawn from `population` (a calibration's
    /// candidate, or a population file given on the command line).
    pub fn with_person_population(mut self, population: PersonPopulation) -> Library {
        self.person_population = population;
        self
    }

    /// The population the built-in `person` is drawn from.
    pub fn person_population(&self) -> &PersonPopulation {
        &self.person_population
    }

    /// Every entry.
    pub fn entries(&self) -> &[LibraryEntry] {
        &self.entries
    }

    /// The names of every entry of `role`.
    pub fn names(&self, role: Role) -> Vec<&str> {
        self.entries.iter().filter(|e| e.role == role).map(|e| e.name.as_str()).collect()
    }

    /// The entry called `name`.
    pub fn entry(&self, name: &str) -> Result<&LibraryEntry, LibraryError> {
        self.entries.iter().find(|e| e.name == name).ok_or_else(|| LibraryError::Unknown {
            name: name.to_owned(),
            known: self.entries.iter().map(|e| e.name.as_str()).collect::<Vec<_>>().join(", "),
        })
    }

    /// Check that two ONNX entries hold the same network (every initialiser of their graphs
    /// equal) exactly when the manifest says one is a copy of the other (`same_weights_as`,
    /// followed to its end), and that a copy's provenance names what it copies. The library of
    /// b7a8cbc shipped `characterized-1-attacker` as "phase-two run 5" with the weights of
    /// `warm-start-attacker`, unsaid.
    pub fn check_copies(&self) -> Result<(), LibraryError> {
        let error = |name: &str, reason: String| LibraryError::Entry { path: self.manifest_path.clone(), name: name.to_owned(), reason };
        let origin = |name: &str| -> Result<String, LibraryError> {
            let mut at = name.to_owned();
            for _ in 0..=self.entries.len() {
                match self.entry(&at)?.same_weights_as.as_deref() {
                    Some(other) => at = other.to_owned(),
                    None => return Ok(at),
                }
            }
            Err(error(name, "`same_weights_as` goes round in a circle".into()))
        };
        let mut networks = Vec::new();
        for e in self.entries.iter().filter(|e| e.kind == EntryKind::Onnx) {
            let file = self.file_of(e)?;
            let (_, model) = crate::onnx::read_metadata(&file)?;
            // Each initialiser's Debug text: exact (floats print as the shortest text that reads
            // back the same), and independent of the metadata, which names the file's own entry.
            let graph = model.graph.ok_or_else(|| error(&e.name, format!("{} has no graph", file.display())))?;
            let weights: Vec<String> = graph.initializer.iter().map(|t| format!("{t:?}")).collect();
            if let Some(other) = &e.same_weights_as {
                if !e.provenance.contains(other.as_str()) {
                    return Err(error(&e.name, format!("a copy of {other} (`same_weights_as`) whose provenance does not say so: {:?}", e.provenance)));
                }
            }
            networks.push((e, origin(&e.name)?, weights));
        }
        for (i, (a, origin_a, wa)) in networks.iter().enumerate() {
            for (b, origin_b, wb) in &networks[i + 1..] {
                match (wa == wb, origin_a == origin_b) {
                    (true, false) => return Err(error(&b.name, format!("holds the same network as {}, and the manifest does not say so (`same_weights_as`)", a.name))),
                    (false, true) => return Err(error(&b.name, format!("the manifest says it holds the network of {origin_b}, as {} does, and the weights differ", a.name))),
                    _ => {}
                }
            }
        }
        Ok(())
    }

    /// Where an ONNX entry's file is (its `file` beside the manifest; parsing has checked that
    /// every ONNX entry names one inside the library's folder).
    fn file_of(&self, e: &LibraryEntry) -> Result<PathBuf, LibraryError> {
        let file = e.file.as_deref().ok_or_else(|| LibraryError::Entry { path: self.manifest_path.clone(), name: e.name.clone(), reason: "an onnx entry needs `file`".into() })?;
        Ok(self.dir.as_deref().unwrap_or(Path::new(".")).join(file))
    }

    /// A fresh instance of the policy `name` for `role`, in `arena`, ticking every `tick_s`.
    pub fn instantiate(&self, name: &str, role: Role, arena: &Arena, tick_s: f32) -> Result<Box<dyn Policy>, LibraryError> {
        let e = self.entry(name)?;
        if e.role != role {
            return Err(LibraryError::WrongRole { name: name.to_owned(), actual: e.role, wanted: role });
        }
        match e.kind {
            EntryKind::Builtin => Ok(match role {
                Role::Defender if name == HEURISTIC_AS_PRINTED => Box::new(HeuristicDefender::new(HeuristicConfig {
                    h_close: HClose::AsPrinted { bat_length_m: arena.attacker_bat.length_m },
                    ..HeuristicConfig::default()
                })),
                Role::Defender => Box::new(HeuristicDefender::new(HeuristicConfig::default())),
                Role::Attacker if name == PERSON => Box::new(PersonModel::new(arena, &self.person_population, tick_s)),
                Role::Attacker => {
                    let strategy: Strategy = name.parse().map_err(|reason| LibraryError::Entry { path: self.manifest_path.clone(), name: name.into(), reason })?;
                    Box::new(SyntheticPlayer::new(strategy, arena, HumanMotion::default(), tick_s))
                }
            }),
            EntryKind::Onnx => {
                let file = self.file_of(e)?;
                let bytes = std::fs::read(&file).map_err(|err| LibraryError::Read { path: file.clone(), message: err.to_string() })?;
                let found = sha256_hex(&bytes);
                let expected = e.sha256.as_deref().unwrap_or_default();
                if !found.eq_ignore_ascii_case(expected) {
                    return Err(LibraryError::Entry {
                        path: self.manifest_path.clone(),
                        name: name.into(),
                        reason: format!("{} has sha256 {found}, the manifest says {expected}", file.display()),
                    });
                }
                let policy = OnnxPolicy::load(&file)?;
                if policy.metadata().role != role {
                    return Err(LibraryError::Entry {
                        path: self.manifest_path.clone(),
                        name: name.into(),
                        reason: format!("the manifest says {role} but {} says {}", file.display(), policy.metadata().role),
                    });
                }
                Ok(Box::new(policy))
            }
        }
    }
}
