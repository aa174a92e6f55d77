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
fn each_shipped_networks_provenance_matches_its_weights() {
    // Two shipped files hold the same network exactly when the manifest says one is a copy
    // (`same_weights_as`), and the copy's provenance says so in words. The library of b7a8cbc
    // shipped `characterized-1-attacker` as "phase-two run 5" with the weights of
    // `warm-start-attacker`: run 5's last block drew version 0 of its attacker history, the
    // warm-start attacker itself.
    let lib = Library::shipped();
    lib.check_copies().unwrap();
    assert_eq!(lib.entry("characterized-1-attacker").unwrap().same_weights_as.as_deref(), Some("warm-start-attacker"));

    // Unsaid, or said of files that differ, it is refused, naming the entry.
    let dir = tempfile::tempdir().unwrap();
    let shipped = Path::new(env!("CARGO_MANIFEST_DIR")).join("library");
    for f in std::fs::read_dir(&shipped).unwrap() {
        let f = f.unwrap().path();
        if f.extension().is_some_and(|x| x == "onnx") {
            std::fs::copy(&f, dir.path().join(f.file_name().unwrap())).unwrap();
        }
    }
    let manifest = std::fs::read_to_string(shipped.join("manifest.toml")).unwrap();
    let unsaid = library_with(dir.path(), &manifest.replace("same_weights_as = \"warm-start-attacker\"\n", "")).unwrap();
    let e = unsaid.check_copies().unwrap_err().to_string();
    assert!(e.contains("characterized-1-attacker") && e.contains("warm-start-attacker") && e.contains("does not say so"), "{e}");
    // characterized-2-attacker claimed (in both fields) to be a copy of characterized-3-attacker.
    let (head, tail) = manifest.split_at(manifest.find("name = \"characterized-2-attacker\"").unwrap());
    let tail = tail.replacen("provenance = \"", "same_weights_as = \"characterized-3-attacker\"\nprovenance = \"a copy of characterized-3-attacker, ", 1);
    let e = library_with(dir.path(), &format!("{head}{tail}")).unwrap().check_copies().unwrap_err().to_string();
    assert!(e.contains("characterized-2-attacker") && e.contains("weights differ"), "{e}");
}

#[test]
fn same_weights_as_must_name_another_onnx_entry_of_the_role() {
    let dir = tempfile::tempdir().unwrap();
    let fixture = Path::new(env!("CARGO_MANIFEST_DIR")).join("fixtures/onnx/valid_defender.onnx");
    let bytes = std::fs::read(&fixture).unwrap();
    std::fs::write(dir.path().join("net.onnx"), &bytes).unwrap();
    let sha = sha256_hex(&bytes);
    let entry = |name: &str, role: &str, extra: &str| onnx_entry(name, role, &sha, extra);
    let ok = format!("{}{}", entry("a", "defender", ""), entry("b", "defender", "same_weights_as = \"a\"\n"));
    assert!(library_with(dir.path(), &ok).is_ok());
    for (bad, why) in [
        (format!("{}{}", entry("a", "defender", ""), entry("b", "defender", "same_weights_as = \"c\"\n")), "a name not in the manifest"),
        (format!("{}{}", entry("a", "attacker", ""), entry("b", "defender", "same_weights_as = \"a\"\n")), "another role"),
        (entry("b", "defender", "same_weights_as = \"b\"\n"), "itself"),
        (format!("{}[[policy]]\nname = \"heuristic\"\nrole = \"defender\"\nkind = \"builtin\"\nstyle = \"s\"\nprovenance = \"p\"\nsame_weights_as = \"a\"\n", entry("a", "defender", "")), "a built-in"),
    ] {
        let e = library_with(dir.path(), &bad).expect_err(why);
        assert!(e.contains("same_weights_as"), "{why}: {e}");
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

/// A manifest entry for the ONNX file `net.onnx`, with `extra` lines after its fields.
fn onnx_entry(name: &str, role: &str, sha: &str, extra: &str) -> String {
    format!("[[policy]]\nname = \"{name}\"\nrole = \"{role}\"\nkind = \"onnx\"\nfile = \"net.onnx\"\nsha256 = \"{sha}\"\nstyle = \"test\"\nprovenance = \"fixture\"\n{extra}")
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
    let entry = |sha: &str, role: &str| onnx_entry("net", role, sha, "");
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
