//! The policy library: names, roles, the sha256 check of ONNX entries.

use std::path::Path;

use fencing_game::Arena;
use fencing_policies::library::sha256_hex;
use fencing_policies::{Library, Role};

#[test]
fn the_shipped_library_has_the_heuristic_the_trained_policies_and_every_synthetic_player() {
    let lib = Library::shipped();
    assert_eq!(lib.names(Role::Defender), ["heuristic", "heuristic-as-printed", "warm-start", "characterized-1", "characterized-2", "characterized-3"]);
    assert_eq!(
        lib.names(Role::Attacker),
        ["stab", "slash", "feint", "evasive", "idle", "random", "person", "warm-start-attacker", "characterized-1-attacker", "characterized-2-attacker", "characterized-3-attacker"]
    );
    // Every ONNX entry loads past its sha256 check and the contract.
    let arena = Arena::default();
    for e in lib.entries() {
        let p = lib.instantiate(&e.name, e.role, &arena, 0.01).unwrap();
        assert_eq!(p.role(), e.role);
        assert_eq!(p.name(), e.name);
    }
}

#[test]
fn unknown_names_and_wrong_roles_are_refused_with_what_exists() {
    let lib = Library::shipped();
    let arena = Arena::default();
    let e = lib.instantiate("characterized-9", Role::Defender, &arena, 0.01).err().expect("refused").to_string();
    assert!(e.contains("characterized-9") && e.contains("heuristic"), "{e}");
    let e = lib.instantiate("stab", Role::Defender, &arena, 0.01).err().expect("refused").to_string();
    assert!(e.contains("attacker") && e.contains("defender"), "{e}");
}

fn library_with(dir: &Path, manifest: &str) -> Result<Library, String> {
    std::fs::write(dir.join("manifest.toml"), manifest).unwrap();
    Library::load(dir).map_err(|e| e.to_string())
}

#[test]
fn onnx_entries_are_checked_against_their_sha256() {
    let dir = tempfile::tempdir().unwrap();
    let fixture = Path::new(env!("CARGO_MANIFEST_DIR")).join("fixtures/onnx/valid_defender.onnx");
    let bytes = std::fs::read(&fixture).unwrap();
    std::fs::write(dir.path().join("net.onnx"), &bytes).unwrap();
    let entry = |sha: &str, role: &str| {
        format!("[[policy]]\nname = \"net\"\nrole = \"{role}\"\nkind = \"onnx\"\nfile = \"net.onnx\"\nsha256 = \"{sha}\"\nstyle = \"test\"\nprovenance = \"fixture\"\n")
    };
    let arena = Arena::default();
    let lib = library_with(dir.path(), &entry(&sha256_hex(&bytes), "defender")).unwrap();
    let p = lib.instantiate("net", Role::Defender, &arena, 0.01).unwrap();
    assert_eq!(p.role(), Role::Defender);

    let lib = library_with(dir.path(), &entry(&"0".repeat(64), "defender")).unwrap();
    let e = lib.instantiate("net", Role::Defender, &arena, 0.01).err().expect("refused").to_string();
    assert!(e.contains("sha256") && e.contains("net.onnx"), "{e}");

    let lib = library_with(dir.path(), &entry(&sha256_hex(&bytes), "attacker")).unwrap();
    let e = lib.instantiate("net", Role::Attacker, &arena, 0.01).err().expect("refused").to_string();
    assert!(e.contains("says defender"), "{e}");
}

#[test]
fn malformed_manifests_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let one = "[[policy]]\nname = \"heuristic\"\nrole = \"defender\"\nkind = \"builtin\"\nstyle = \"s\"\nprovenance = \"p\"\n";
    let e = library_with(dir.path(), &format!("{one}{one}")).unwrap_err();
    assert!(e.contains("listed twice"), "{e}");
    let e = library_with(dir.path(), &one.replace("\"heuristic\"", "\"clever\"")).unwrap_err();
    assert!(e.contains("clever") && e.contains("no built-in defender"), "{e}");
    let e = library_with(dir.path(), &one.replace("kind = \"builtin\"", "kind = \"onnx\"")).unwrap_err();
    assert!(e.contains("needs `file` and `sha256`"), "{e}");
    let e = library_with(dir.path(), &one.replace("role = \"defender\"", "role = \"goalie\"")).unwrap_err();
    assert!(e.contains("manifest.toml") && e.contains("line"), "{e}");
}

#[test]
fn an_onnx_entry_must_name_a_file_inside_the_library_folder() {
    // `/dev/zero` would be read without end, a FIFO would block the command: refused at load.
    let dir = tempfile::tempdir().unwrap();
    for file in ["/dev/zero", "../net.onnx", "sub/../../net.onnx"] {
        let manifest = format!("[[policy]]\nname = \"net\"\nrole = \"defender\"\nkind = \"onnx\"\nfile = \"{file}\"\nsha256 = \"{}\"\nstyle = \"test\"\nprovenance = \"fixture\"\n", "0".repeat(64));
        let e = library_with(dir.path(), &manifest).err().unwrap_or_else(|| panic!("{file} accepted"));
        assert!(e.contains("manifest.toml") && e.contains("net") && e.contains("inside the library"), "{e}");
    }
    let manifest = format!("[[policy]]\nname = \"net\"\nrole = \"defender\"\nkind = \"onnx\"\nfile = \"sub/net.onnx\"\nsha256 = \"{}\"\nstyle = \"test\"\nprovenance = \"fixture\"\n", "0".repeat(64));
    assert!(library_with(dir.path(), &manifest).is_ok(), "a file in a subfolder is the library's own");
}
