//! Loading configuration files (arena, rules) with errors that name the file, line and field.

use std::path::{Path, PathBuf};

use fencing_game::{Arena, Rules};
use serde::de::DeserializeOwned;

/// A configuration file that could not be used.
#[derive(Debug, thiserror::Error)]
pub enum ConfigError {
    /// The file could not be read.
    #[error("{path}: cannot read: {source}")]
    Read {
        /// The file.
        path: PathBuf,
        /// Why.
        source: std::io::Error,
    },
    /// The file is not valid TOML for this kind of configuration (toml's message gives the
    /// line, column and field).
    #[error("{path}: {message}")]
    Parse {
        /// The file.
        path: PathBuf,
        /// toml's message, with line and column.
        message: String,
    },
    /// The file parsed but a value is out of range.
    #[error("{path}: {message}")]
    Invalid {
        /// The file.
        path: PathBuf,
        /// Which field and why.
        message: String,
    },
}

fn load<T: DeserializeOwned>(path: &Path) -> Result<T, ConfigError> {
    let text = std::fs::read_to_string(path).map_err(|source| ConfigError::Read { path: path.to_owned(), source })?;
    parse(&text, path)
}

fn parse<T: DeserializeOwned>(text: &str, path: &Path) -> Result<T, ConfigError> {
    toml::from_str(text).map_err(|e| ConfigError::Parse { path: path.to_owned(), message: e.to_string().trim_end().to_owned() })
}

/// The arena from a TOML file's text (`path` names it in errors), validated.
pub fn parse_arena(text: &str, path: &Path) -> Result<Arena, ConfigError> {
    let arena: Arena = parse(text, path)?;
    arena.validate().map_err(|e| ConfigError::Invalid { path: path.to_owned(), message: e.to_string() })?;
    Ok(arena)
}

/// The rules from a TOML file's text (`path` names it in errors), validated.
pub fn parse_rules(text: &str, path: &Path) -> Result<Rules, ConfigError> {
    let rules: Rules = parse(text, path)?;
    rules.validate().map_err(|e| ConfigError::Invalid { path: path.to_owned(), message: e.to_string() })?;
    Ok(rules)
}

/// The arena from a TOML file, or the default when `path` is `None`; validated either way.
pub fn load_arena(path: Option<&Path>) -> Result<Arena, ConfigError> {
    let arena: Arena = match path {
        Some(p) => load(p)?,
        None => Arena::default(),
    };
    arena.validate().map_err(|e| ConfigError::Invalid {
        path: path.map_or_else(|| PathBuf::from("<default arena>"), Path::to_owned),
        message: e.to_string(),
    })?;
    Ok(arena)
}

/// The rules from a TOML file, or the default when `path` is `None`; validated either way.
pub fn load_rules(path: Option<&Path>) -> Result<Rules, ConfigError> {
    let rules: Rules = match path {
        Some(p) => load(p)?,
        None => Rules::default(),
    };
    rules.validate().map_err(|e| ConfigError::Invalid {
        path: path.map_or_else(|| PathBuf::from("<default rules>"), Path::to_owned),
        message: e.to_string(),
    })?;
    Ok(rules)
}
