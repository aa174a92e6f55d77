//! ONNX policies: the generated fixtures (policies/fixtures/gen_onnx_fixtures.py) load and match
//! the generating script's reference outputs; every broken one is refused with its reason.

use std::path::{Path, PathBuf};

use fencing_policies::onnx::{OnnxError, OnnxPolicy};
use fencing_policies::{Observation, Policy, PolicyError, Role};

fn fixture(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("fixtures/onnx").join(name)
}

#[derive(serde::Deserialize)]
struct Reference {
    observations: Vec<Vec<f32>>,
    models: std::collections::HashMap<String, Vec<Vec<f32>>>,
}

fn reference() -> Reference {
    serde_json::from_str(&std::fs::read_to_string(fixture("reference.json")).unwrap()).unwrap()
}

#[test]
fn valid_models_run_and_match_the_generating_script() {
    let r = reference();
    for (name, role) in [("valid_defender.onnx", Role::Defender), ("valid_attacker.onnx", Role::Attacker), ("mlp_2x256.onnx", Role::Defender)] {
        let mut p = OnnxPolicy::load(&fixture(name)).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(p.role(), role);
        assert_eq!(p.name(), name.trim_end_matches(".onnx"));
        for (obs, expected) in r.observations.iter().zip(&r.models[name]) {
            let values: [f32; 25] = obs.as_slice().try_into().unwrap();
            let action = p.act(&Observation { values }).unwrap();
            for (a, e) in action.values.iter().zip(expected) {
                assert!((a - e).abs() <= 1e-5, "{name}: {a} vs {e}");
            }
        }
    }
}

fn refused(name: &str) -> String {
    let e = OnnxPolicy::load(&fixture(name)).expect_err(name);
    let text = e.to_string();
    assert!(text.contains(name), "the message names the file: {text}");
    text
}

#[test]
fn broken_models_are_refused_with_their_reason() {
    let t = refused("wrong_input_shape.onnx");
    assert!(t.contains("input `obs`") && t.contains("[1, 25]") && t.contains("[1, 24]"), "{t}");
    let t = refused("wrong_output_shape.onnx");
    assert!(t.contains("output `action`") && t.contains("[1, 6]") && t.contains("[1, 5]"), "{t}");
    let t = refused("wrong_input_name.onnx");
    assert!(t.contains("`obs`") && t.contains("`x`"), "{t}");
    let t = refused("wrong_observation_version.onnx");
    assert!(t.contains("fencing-observation-v1") && t.contains("fencing-observation-v0"), "{t}");
    let t = refused("missing_role.onnx");
    assert!(t.contains("fencing.role"), "{t}");
    let t = refused("wrong_scale.onnx");
    assert!(t.contains("observation scale"), "{t}");
    // Found by fuzzing: tract-onnx panicked on a graph whose `action` no node produces.
    let t = refused("output_produced_by_no_node.onnx");
    assert!(t.contains("output `action`") && t.contains("produced by a node"), "{t}");
    let t = refused("empty.onnx");
    assert!(t.contains("empty"), "{t}");
    assert!(matches!(OnnxPolicy::load(&fixture("truncated.onnx")), Err(OnnxError::Decode { .. })), "{}", refused("truncated.onnx"));
    assert!(matches!(OnnxPolicy::load(&fixture("not_onnx.onnx")), Err(OnnxError::Decode { .. } | OnnxError::Contract { .. })), "{}", refused("not_onnx.onnx"));
    let t = OnnxPolicy::load(Path::new("/nonexistent/policy.onnx")).unwrap_err().to_string();
    assert!(t.contains("/nonexistent/policy.onnx") && t.contains("cannot read"), "{t}");
}

#[test]
fn a_model_that_returns_nan_is_reported_at_run_time() {
    let mut p = OnnxPolicy::load(&fixture("nan_output.onnx")).unwrap();
    let e = p.act(&Observation { values: [0.1; 25] }).unwrap_err();
    assert!(matches!(e, PolicyError::NonFinite { index: 2, .. }), "{e:?}");
    assert_eq!(p.failures(), 1);
}

#[test]
fn plain_mlps_run_on_the_dense_evaluator_and_tract_agrees() {
    let r = reference();
    for name in ["valid_defender.onnx", "valid_attacker.onnx", "mlp_2x256.onnx"] {
        let mut p = OnnxPolicy::load(&fixture(name)).unwrap();
        assert_eq!(p.metadata().evaluator, "dense", "{name}");
        for (obs, expected) in r.observations.iter().zip(&r.models[name]) {
            let values: [f32; 25] = obs.as_slice().try_into().unwrap();
            let tract = p.evaluate_tract(&values).unwrap();
            for (a, e) in tract.iter().zip(expected) {
                assert!((a - e).abs() <= 1e-5, "{name} (tract): {a} vs {e}");
            }
        }
    }
}
