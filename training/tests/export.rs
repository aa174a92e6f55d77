//! The exported ONNX file is the trainer's network: loaded by the runtime's reader (tract and
//! the dense evaluator), it returns the trainer's deterministic action on sample observations.

use fencing_policies::onnx::OnnxPolicy;
use fencing_policies::{Observation, Policy, Role, ACTION_V1_LEN, OBSERVATION_V1_LEN};
use fencing_training::{onnx_bytes, Agent, PpoConfig};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn check(role: Role, gain: Vec<f64>, seed: u64) {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut agent = Agent::new(OBSERVATION_V1_LEN, ACTION_V1_LEN, &[64, 64], -0.5, gain, &PpoConfig::default(), &mut rng);
    // Weights of a trained size, not the near-zero output layer of a fresh policy.
    for p in agent.policy.mean.params.iter_mut() {
        *p += rng.random_range(-0.3..0.3);
    }
    let extra = vec![("fencing.training_seed".to_owned(), seed.to_string())];
    let bytes = onnx_bytes(&agent.policy, role, "export-test", &extra);
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("p.onnx");
    std::fs::write(&path, &bytes).unwrap();
    let mut loaded = OnnxPolicy::load(&path).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(loaded.metadata().role, role);
    assert_eq!(loaded.metadata().name, "export-test");
    assert_eq!(loaded.metadata().producer, "fencing-train");
    assert!(loaded.metadata().all.iter().any(|(k, v)| k == "fencing.training_seed" && v == &seed.to_string()));
    assert_eq!(loaded.metadata().evaluator, "dense", "an exported MLP runs on the allocation-free evaluator");
    let mut cache = agent.policy.mean.cache();
    let mut worst = 0.0f64;
    for _ in 0..200 {
        let mut values = [0.0f32; OBSERVATION_V1_LEN];
        values.iter_mut().for_each(|v| *v = rng.random_range(-1.5..1.5));
        let obs = Observation { values };
        let x: Vec<f64> = values.iter().map(|&v| f64::from(v)).collect();
        let expected = agent.policy.deterministic(&x, &mut cache);
        let got = loaded.act(&obs).unwrap();
        let tract = loaded.evaluate_tract(&values).unwrap();
        for k in 0..ACTION_V1_LEN {
            worst = worst.max((f64::from(got.values[k]) - expected[k]).abs()).max((f64::from(tract[k]) - expected[k]).abs());
        }
    }
    // float32 weights against the trainer's float64: agreement to float32 rounding, and
    // tract's tanh approximation (~1e-6).
    assert!(worst < 2e-5, "largest difference {worst}");
}

#[test]
fn exported_defender_matches_the_trainer() {
    check(Role::Defender, vec![1.0; ACTION_V1_LEN], 1);
}

#[test]
fn exported_attacker_with_gain_matches_the_trainer() {
    check(Role::Attacker, vec![0.2, 0.2, 0.2, 0.1, 0.1, 0.1], 2);
}
