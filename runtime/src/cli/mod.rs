//! The verbs of the `fencing` binary, one file each: the verb's arguments (clap) and its `run`,
//! which parses what clap cannot, calls the library (`fencing_runtime` and the crates below it)
//! and prints. Nothing here is used by the library, the tests' API or the Python bindings: a
//! computation a verb needs belongs in the library.

use std::path::PathBuf;

pub mod bench;
pub mod calibrate_participant;
pub mod calibrate_person;
pub mod export;
pub mod heart_rate;
pub mod play;
pub mod policy;
pub mod report;
pub mod rescore;
pub mod session;
pub mod simulate;
pub mod sysid;
pub mod track;
pub mod tracker;
pub mod train;

/// Print `value` as pretty JSON on stdout.
fn print_json(value: &impl serde::Serialize) -> Result<(), String> {
    println!("{}", serde_json::to_string_pretty(value).map_err(|e| e.to_string())?);
    Ok(())
}

/// The policy library in `dir`, or the shipped one.
fn library(dir: Option<PathBuf>) -> Result<fencing_policies::Library, String> {
    match dir {
        Some(dir) => fencing_policies::Library::load(&dir).map_err(|e| e.to_string()),
        None => Ok(fencing_policies::Library::shipped()),
    }
}
