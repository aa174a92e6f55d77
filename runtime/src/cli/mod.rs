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
pub mod stackelberg;
pub mod sysid;
pub mod track;
pub mod tracker;
pub mod train;

/// The simulation settings of the shipped arena and rules (what the long simulated runs play).
fn default_settings() -> Result<fencing_runtime::game_loop::setup::SimulationSettings, String> {
    let arena = fencing_runtime::config::load_arena(None).map_err(|e| e.to_string())?;
    let rules = fencing_runtime::config::load_rules(None).map_err(|e| e.to_string())?;
    Ok(fencing_runtime::game_loop::setup::SimulationSettings::new(arena, rules))
}

/// Print `value` as pretty JSON on stdout.
fn print_json(value: &impl serde::Serialize) -> Result<(), String> {
    println!("{}", serde_json::to_string_pretty(value).map_err(|e| e.to_string())?);
    Ok(())
}

/// End a `--viewer` stream at the end of a command (every recording holding it is gone by
/// then): give the viewer a few seconds to take the rest, and log how the stream went.
fn close_viewer(viewer: Option<std::sync::Arc<fencing_runtime::viewer::Viewer>>) {
    let Some(viewer) = viewer else { return };
    match std::sync::Arc::try_unwrap(viewer) {
        Ok(v) => {
            let r = v.close(std::time::Duration::from_secs(5));
            tracing::info!(target: "fencing", "viewer {}: {} messages forwarded, {} dropped, {}", r.url, r.forwarded, r.dropped, r.state);
        }
        Err(v) => tracing::warn!(target: "fencing", "viewer {}: still in use at the end; not closed", v.report().url),
    }
}

/// The policy library in `dir`, or the shipped one.
fn library(dir: Option<PathBuf>) -> Result<fencing_policies::Library, String> {
    match dir {
        Some(dir) => fencing_policies::Library::load(&dir).map_err(|e| e.to_string()),
        None => Ok(fencing_policies::Library::shipped()),
    }
}
