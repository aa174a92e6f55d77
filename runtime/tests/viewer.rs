//! The live view (`--viewer`) against a real viewer process: rerun's own binary, from the
//! `rerun-sdk` Python package of the recorder's version (`runtime/scripts/viewer-venv.sh`
//! installs it; `FENCING_RERUN` names the binary, else `rerun` on PATH), listening headless and
//! saving what it receives (`rerun --save FILE --port N`). `fencing simulate --viewer` streams
//! a game to it; what the viewer received reads back with the same entities and rows as the
//! game's own `.rrd`, and both carry the blueprint. A viewer that is not there costs nothing
//! but the stream: the command succeeds and its file is whole.
//!
//! Under CI (`CI` set) a missing viewer binary fails the test, so it cannot pass by skipping.

use std::collections::BTreeMap;
use std::net::TcpListener;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use fencing_runtime::recorder::RERUN_VERSION;
use rerun::external::re_log_types::LogMsg;

/// The viewer binary of the recorder's version, or why not.
fn rerun_binary() -> Result<PathBuf, String> {
    let bin = std::env::var_os("FENCING_RERUN").map(PathBuf::from).unwrap_or_else(|| PathBuf::from("rerun"));
    let out = Command::new(&bin).arg("--version").output().map_err(|e| format!("{}: {e}", bin.display()))?;
    let version = String::from_utf8_lossy(&out.stdout).into_owned();
    if !version.contains(RERUN_VERSION) {
        return Err(format!("{} is `{}`, not {RERUN_VERSION}", bin.display(), version.trim()));
    }
    Ok(bin)
}

fn viewer_or_skip() -> Option<PathBuf> {
    match rerun_binary() {
        Ok(bin) => Some(bin),
        Err(why) if std::env::var_os("CI").is_some() => panic!("the viewer test needs rerun {RERUN_VERSION} under CI (runtime/scripts/viewer-venv.sh): {why}"),
        Err(why) => {
            println!("note: no rerun {RERUN_VERSION} viewer ({why}); not tested (runtime/scripts/viewer-venv.sh installs it)");
            None
        }
    }
}

fn free_port() -> u16 {
    TcpListener::bind("127.0.0.1:0").unwrap().local_addr().unwrap().port()
}

/// A headless viewer that saves what it receives; stopped (SIGINT, then waited for) on drop.
struct SavingViewer {
    child: Child,
}

impl SavingViewer {
    fn start(bin: &Path, save: &Path, port: u16) -> Self {
        let child = Command::new(bin)
            .args(["--save", save.to_str().unwrap(), "--port", &port.to_string(), "--bind", "127.0.0.1"])
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .expect("start the viewer");
        let started = Instant::now();
        while std::net::TcpStream::connect(("127.0.0.1", port)).is_err() {
            assert!(started.elapsed() < Duration::from_secs(60), "the viewer did not listen on {port} within 60 s");
            std::thread::sleep(Duration::from_millis(50));
        }
        Self { child }
    }

    fn stop(mut self) {
        self.interrupt();
    }

    fn interrupt(&mut self) {
        // SIGINT: let it close its file.
        unsafe {
            libc::kill(self.child.id() as libc::pid_t, libc::SIGINT);
        }
        let until = Instant::now() + Duration::from_secs(10);
        while Instant::now() < until {
            if let Ok(Some(_)) = self.child.try_wait() {
                return;
            }
            std::thread::sleep(Duration::from_millis(50));
        }
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

impl Drop for SavingViewer {
    fn drop(&mut self) {
        if let Ok(None) = self.child.try_wait() {
            self.interrupt();
        }
    }
}

/// Rows per entity of the recording's store, and whether a blueprint store came too. Reads as
/// far as the file decodes (a viewer stopped mid-stream leaves no end marker).
fn contents(path: &Path) -> (BTreeMap<String, usize>, bool) {
    let file = std::fs::File::open(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let decoder = re_log_encoding::DecoderApp::decode_eager(std::io::BufReader::new(file)).unwrap_or_else(|e| panic!("{}: not an .rrd: {e}", path.display()));
    let mut rows = BTreeMap::new();
    let mut blueprint = false;
    for msg in decoder {
        let Ok(msg) = msg else { break };
        match msg {
            LogMsg::ArrowMsg(store, arrow) if store.is_recording() => {
                let chunk = rerun::log::Chunk::from_arrow_msg(&arrow).unwrap();
                *rows.entry(chunk.entity_path().to_string()).or_default() += chunk.num_rows();
            }
            LogMsg::ArrowMsg(..) => blueprint = true,
            _ => {}
        }
    }
    (rows, blueprint)
}

fn simulate(dir: &Path, viewer: &str) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_fencing"))
        .args(["simulate", "--games", "1", "--seed", "3", "--attacker", "person", "--rrd-dir", dir.to_str().unwrap(), "--viewer", viewer, "--json"])
        .output()
        .unwrap()
}

fn the_rrd(dir: &Path) -> PathBuf {
    std::fs::read_dir(dir).unwrap().map(|e| e.unwrap().path()).find(|p| p.extension().is_some_and(|x| x == "rrd")).expect("the game's .rrd")
}

#[test]
fn a_simulated_game_streams_to_a_real_viewer_and_matches_its_file() {
    let Some(bin) = viewer_or_skip() else { return };
    let tmp = tempfile::tempdir().unwrap();
    let saved = tmp.path().join("received.rrd");
    let port = free_port();
    let viewer = SavingViewer::start(&bin, &saved, port);
    let out = simulate(&tmp.path().join("games"), &format!("127.0.0.1:{port}"));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{stderr}");
    assert!(stderr.contains("connected"), "the stream says it connected: {stderr}");
    assert!(stderr.contains(" 0 dropped"), "nothing dropped with the viewer there: {stderr}");
    // Give the viewer a moment to write the end of the stream, then stop it.
    std::thread::sleep(Duration::from_millis(500));
    viewer.stop();
    let (file, file_blueprint) = contents(&the_rrd(&tmp.path().join("games")));
    let (received, received_blueprint) = contents(&saved);
    assert!(file_blueprint && received_blueprint, "the blueprint is in the file and reached the viewer");
    assert!(file.get("/score/total").is_some_and(|&n| n >= 2000), "{file:?}");
    assert_eq!(received, file, "the viewer received every row of every entity the file holds");
}

#[test]
fn a_viewer_that_is_not_there_costs_the_stream_only() {
    let tmp = tempfile::tempdir().unwrap();
    // A port nobody listens on.
    let port = free_port();
    let started = Instant::now();
    let out = simulate(&tmp.path().join("games"), &format!("127.0.0.1:{port}"));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{stderr}");
    assert!(started.elapsed() < Duration::from_secs(120), "the command did not wait for the viewer");
    assert!(stderr.contains("viewer rerun+http://127.0.0.1") && stderr.contains("connecting"), "the stream's state is reported: {stderr}");
    let (file, blueprint) = contents(&the_rrd(&tmp.path().join("games")));
    assert!(blueprint);
    assert!(file.get("/score/total").is_some_and(|&n| n >= 2000), "the file is whole: {file:?}");
    let report: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(report["recordings"][0]["dropped"], 0, "the tick's queue lost nothing");
}

#[test]
fn a_bad_viewer_address_is_refused_before_anything_runs() {
    let tmp = tempfile::tempdir().unwrap();
    let out = simulate(&tmp.path().join("games"), "ftp://nowhere/proxy");
    assert!(!out.status.success());
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(stderr.contains("--viewer ftp://nowhere/proxy"), "{stderr}");
    assert!(!tmp.path().join("games").exists() || std::fs::read_dir(tmp.path().join("games")).unwrap().next().is_none(), "no game was played");
    // --viewer needs a file to record to.
    let out = Command::new(env!("CARGO_BIN_EXE_fencing")).args(["simulate", "--viewer"]).output().unwrap();
    assert!(!out.status.success() && String::from_utf8_lossy(&out.stderr).contains("--rrd-dir"));
}
