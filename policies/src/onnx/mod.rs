//! ONNX policies, evaluated with tract (pure Rust: nothing to download at run time).
//!
//! The contract (shared/DESIGN.md): one float32 input named `obs` of shape [1, 25]
//! (observation v1), one float32 output named `action` of shape [1, 6] (action v1), and these
//! metadata entries:
//!
//! | key | value |
//! |---|---|
//! | `fencing.observation_version` | [`OBSERVATION_VERSION`] |
//! | `fencing.action_version` | [`ACTION_VERSION`] |
//! | `fencing.role` | `defender` or `attacker` |
//! | `fencing.observation_scale` | the 25 scales of observation v1, as a JSON array |
//! | `fencing.name` (optional) | a name for records |
//!
//! A file that breaks any of it is refused at load, with a message naming the file and what is
//! wrong (both the expected and the found value). The model is loaded and optimised once by
//! tract. A model that is a plain chain of dense layers (what our trainer exports) is then
//! evaluated in the tick by [`dense::DenseChain`], which allocates nothing, after it has been
//! checked against tract's own output at load; any other model runs on one reusable tract
//! state (which allocates per call; see `dense` for the measured count).

pub mod dense;

use std::path::{Path, PathBuf};
use std::sync::Arc;

use tract_onnx::pb;
use tract_onnx::prelude::*;

use crate::action::{Action, ACTION_VERSION, ACTION_V1_LEN};
use crate::observation::{observation_v1_scales, Observation, OBSERVATION_V1_LEN, OBSERVATION_VERSION};
use crate::policy::{Policy, PolicyError, Role};

/// Metadata keys of the policy contract.
pub mod keys {
    /// The observation layout's version.
    pub const OBSERVATION_VERSION: &str = "fencing.observation_version";
    /// The action layout's version.
    pub const ACTION_VERSION: &str = "fencing.action_version";
    /// `defender` or `attacker`.
    pub const ROLE: &str = "fencing.role";
    /// The observation's scales, JSON.
    pub const OBSERVATION_SCALE: &str = "fencing.observation_scale";
    /// An optional name.
    pub const NAME: &str = "fencing.name";
}

/// What an ONNX policy file says about itself.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct OnnxMetadata {
    /// The file.
    pub path: PathBuf,
    /// `fencing.name`, or the file's stem.
    pub name: String,
    /// The role.
    pub role: Role,
    /// The observation version (always [`OBSERVATION_VERSION`] once loaded).
    pub observation_version: String,
    /// The action version (always [`ACTION_VERSION`] once loaded).
    pub action_version: String,
    /// The observation scales.
    pub observation_scale: Vec<f32>,
    /// The producer named in the file (e.g. `pytorch`, `fencing-train`).
    pub producer: String,
    /// Every metadata entry, as found.
    pub all: Vec<(String, String)>,
    /// Which evaluator runs the model in the tick: `dense` (allocation-free, checked against
    /// tract at load) or `tract`.
    pub evaluator: &'static str,
}

/// Why an ONNX file was refused.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum OnnxError {
    /// The file could not be read.
    #[error("{path}: cannot read: {message}")]
    Read {
        /// The file.
        path: PathBuf,
        /// Why.
        message: String,
    },
    /// The file is empty.
    #[error("{path}: the file is empty")]
    Empty {
        /// The file.
        path: PathBuf,
    },
    /// The file is not a decodable ONNX model.
    #[error("{path}: not an ONNX model: {message}")]
    Decode {
        /// The file.
        path: PathBuf,
        /// tract's message.
        message: String,
    },
    /// The model breaks the policy contract.
    #[error("{path}: {what}: expected {expected}, found {found}")]
    Contract {
        /// The file.
        path: PathBuf,
        /// Which part of the contract.
        what: &'static str,
        /// What the contract says.
        expected: String,
        /// What the file has.
        found: String,
    },
    /// tract could not build a runnable plan from the model.
    #[error("{path}: cannot be evaluated: {message}")]
    Plan {
        /// The file.
        path: PathBuf,
        /// tract's message.
        message: String,
    },
}

/// A policy read from an ONNX file.
pub struct OnnxPolicy {
    metadata: OnnxMetadata,
    state: TypedSimpleState,
    input: Arc<Tensor>,
    dense: Option<dense::DenseChain>,
    errors: u64,
}

/// The largest difference between the dense evaluator and tract that counts as agreement.
/// tract's tanh is a rational approximation with errors of order 1e-6; 1e-4 is far below
/// anything a controller could feel (a 5 µm offset at the defender's scale).
const DENSE_AGREEMENT_TOLERANCE: f32 = 1e-4;

impl std::fmt::Debug for OnnxPolicy {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("OnnxPolicy").field("metadata", &self.metadata).finish_non_exhaustive()
    }
}

fn shape_of(vi: &pb::ValueInfoProto) -> Option<(i32, Vec<String>)> {
    let t = match vi.r#type.as_ref()?.value.as_ref()? {
        pb::type_proto::Value::TensorType(t) => t,
        #[allow(unreachable_patterns)]
        _ => return None,
    };
    let dims = t
        .shape
        .as_ref()?
        .dim
        .iter()
        .map(|d| match &d.value {
            Some(pb::tensor_shape_proto::dimension::Value::DimValue(v)) => v.to_string(),
            Some(pb::tensor_shape_proto::dimension::Value::DimParam(p)) => p.clone(),
            None => "?".into(),
        })
        .collect();
    Some((t.elem_type, dims))
}

/// Read and check an ONNX policy file's contract without building a plan.
pub fn read_metadata(path: &Path) -> Result<(OnnxMetadata, pb::ModelProto), OnnxError> {
    let bytes = std::fs::read(path).map_err(|e| OnnxError::Read { path: path.to_owned(), message: e.to_string() })?;
    read_metadata_bytes(&bytes, path)
}

/// [`read_metadata`] of a file's bytes; `path` names it in errors (and gives the policy's name
/// when the metadata has none).
pub fn read_metadata_bytes(bytes: &[u8], path: &Path) -> Result<(OnnxMetadata, pb::ModelProto), OnnxError> {
    let p = || path.to_owned();
    if bytes.is_empty() {
        return Err(OnnxError::Empty { path: p() });
    }
    let proto = onnx().proto_model_for_read(&mut &*bytes).map_err(|e| OnnxError::Decode { path: p(), message: format!("{e:#}") })?;
    let graph = proto.graph.as_ref().ok_or_else(|| OnnxError::Decode { path: p(), message: "the model has no graph".into() })?;
    let contract = |what: &'static str, expected: String, found: String| OnnxError::Contract { path: p(), what, expected, found };

    // Inputs: initialisers may be listed as inputs in older files; the real inputs are the rest.
    let initialisers: Vec<&str> = graph.initializer.iter().map(|t| t.name.as_str()).collect();
    let inputs: Vec<&pb::ValueInfoProto> = graph.input.iter().filter(|i| !initialisers.contains(&i.name.as_str())).collect();
    let names = |v: &[&pb::ValueInfoProto]| v.iter().map(|i| format!("`{}`", i.name)).collect::<Vec<_>>().join(", ");
    if inputs.len() != 1 || inputs[0].name != "obs" {
        return Err(contract("inputs", "one input `obs`".into(), format!("[{}]", names(&inputs))));
    }
    let outputs: Vec<&pb::ValueInfoProto> = graph.output.iter().collect();
    if outputs.len() != 1 || outputs[0].name != "action" {
        return Err(contract("outputs", "one output `action`".into(), format!("[{}]", names(&outputs))));
    }
    // The output must be made by something in the graph. tract-onnx 0.23 looks an output up in
    // its map of produced values without checking, and panics ("no entry found for key") when
    // nothing produces it: found by fuzzing (fuzz/regressions/onnx_policy/).
    let produced = graph.node.iter().flat_map(|n| n.output.iter()).chain(graph.input.iter().map(|i| &i.name)).any(|name| name == "action") || initialisers.contains(&"action");
    if !produced {
        return Err(contract("output `action`", "produced by a node of the graph".into(), "no node, input or initialiser of that name".into()));
    }
    let float = pb::tensor_proto::DataType::Float as i32;
    for (vi, len, what) in [(inputs[0], OBSERVATION_V1_LEN, "input `obs`"), (outputs[0], ACTION_V1_LEN, "output `action`")] {
        let expected = format!("float32 [1, {len}]");
        match shape_of(vi) {
            Some((ty, dims)) if ty == float && dims == ["1".to_string(), len.to_string()] => {}
            Some((ty, dims)) => {
                let ty = match pb::tensor_proto::DataType::try_from(ty) {
                    Ok(pb::tensor_proto::DataType::Float) => "float32".to_string(),
                    Ok(pb::tensor_proto::DataType::Double) => "float64".to_string(),
                    Ok(t) => format!("{t:?}").to_lowercase(),
                    Err(_) => format!("type {ty}"),
                };
                return Err(contract(what, expected, format!("{ty} [{}]", dims.join(", "))));
            }
            None => return Err(contract(what, expected, "no tensor type or shape".into())),
        }
    }

    let all: Vec<(String, String)> = proto.metadata_props.iter().map(|e| (e.key.clone(), e.value.clone())).collect();
    let get = |key: &'static str| all.iter().find(|(k, _)| k == key).map(|(_, v)| v.clone());
    let require = |key: &'static str, expected: &str| -> Result<String, OnnxError> {
        let found = get(key).ok_or_else(|| contract("metadata", format!("`{key}` = `{expected}`"), format!("no `{key}`")))?;
        Ok(found)
    };
    let obs_version = require(keys::OBSERVATION_VERSION, OBSERVATION_VERSION)?;
    if obs_version != OBSERVATION_VERSION {
        return Err(contract("observation version", OBSERVATION_VERSION.into(), obs_version));
    }
    let act_version = require(keys::ACTION_VERSION, ACTION_VERSION)?;
    if act_version != ACTION_VERSION {
        return Err(contract("action version", ACTION_VERSION.into(), act_version));
    }
    let role = match require(keys::ROLE, "defender` or `attacker")?.as_str() {
        "defender" => Role::Defender,
        "attacker" => Role::Attacker,
        other => return Err(contract("role", "`defender` or `attacker`".into(), format!("`{other}`"))),
    };
    let scale_text = require(keys::OBSERVATION_SCALE, "the 25 scales of observation v1")?;
    let scale: Vec<f32> = serde_json::from_str(&scale_text).map_err(|e| contract("observation scale", "a JSON array of 25 numbers".into(), format!("`{scale_text}` ({e})")))?;
    let expected_scale = observation_v1_scales();
    if scale.len() != OBSERVATION_V1_LEN || scale.iter().zip(expected_scale).any(|(a, b)| (a - b).abs() > 1e-6 * b.abs().max(1.0)) {
        return Err(contract("observation scale", format!("{expected_scale:?}"), format!("{scale:?}")));
    }
    let name = get(keys::NAME).unwrap_or_else(|| path.file_stem().map_or_else(|| "onnx".into(), |s| s.to_string_lossy().into_owned()));
    let metadata = OnnxMetadata {
        path: p(),
        name,
        role,
        observation_version: obs_version,
        action_version: act_version,
        observation_scale: scale,
        producer: proto.producer_name.clone(),
        all,
        evaluator: "tract",
    };
    Ok((metadata, proto))
}

impl OnnxPolicy {
    /// Load, check and optimise an ONNX policy.
    pub fn load(path: &Path) -> Result<Self, OnnxError> {
        let bytes = std::fs::read(path).map_err(|e| OnnxError::Read { path: path.to_owned(), message: e.to_string() })?;
        Self::from_bytes(&bytes, path)
    }

    /// [`OnnxPolicy::load`] of a file's bytes; `path` names it in errors.
    pub fn from_bytes(bytes: &[u8], path: &Path) -> Result<Self, OnnxError> {
        let (metadata, proto) = read_metadata_bytes(bytes, path)?;
        let plan_error = |e: TractError| OnnxError::Plan { path: path.to_owned(), message: format!("{e:#}") };
        // tract may panic on a graph it does not expect (the case above is checked before; this
        // keeps any other one from taking the process down: the file is refused instead).
        let planned = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
            onnx().model_for_proto_model(&proto).and_then(|m| m.into_optimized()).and_then(|m| m.into_runnable())
        }));
        let plan = match planned {
            Ok(result) => result.map_err(plan_error)?,
            Err(panic) => {
                let why = panic.downcast_ref::<&str>().map(|s| (*s).to_owned()).or_else(|| panic.downcast_ref::<String>().cloned()).unwrap_or_else(|| "no message".to_owned());
                return Err(OnnxError::Plan { path: path.to_owned(), message: format!("tract could not build a plan for this graph (it panicked: {why})") });
            }
        };
        let state = TypedSimpleState::new(&plan).map_err(plan_error)?;
        let input = Arc::new(Tensor::zero::<f32>(&[1, OBSERVATION_V1_LEN]).map_err(plan_error)?);
        let mut policy = Self { metadata, state, input, dense: None, errors: 0 };
        // One evaluation at load, so that a model that loads but cannot run is refused now,
        // not on the first tick of a game.
        policy.evaluate_tract(&[0.0; OBSERVATION_V1_LEN]).map_err(|reason| OnnxError::Plan { path: path.to_owned(), message: reason })?;
        if let Some(graph) = proto.graph.as_ref() {
            if let Some(chain) = dense::DenseChain::from_graph(graph, "obs", "action", OBSERVATION_V1_LEN) {
                policy.adopt_dense_if_it_agrees(chain);
            }
        }
        Ok(policy)
    }

    /// Use `chain` in the tick if it agrees with tract on probe observations (zeros, ±1 corners
    /// and seeded uniform values in [−1.5, 1.5]).
    fn adopt_dense_if_it_agrees(&mut self, mut chain: dense::DenseChain) {
        if chain.output_len() != ACTION_V1_LEN {
            return;
        }
        let mut probes = vec![[0.0f32; OBSERVATION_V1_LEN], [1.0; OBSERVATION_V1_LEN], [-1.0; OBSERVATION_V1_LEN]];
        let mut x = 0x2545_f491_4f6c_dd1du64;
        for _ in 0..16 {
            let mut p = [0.0f32; OBSERVATION_V1_LEN];
            for v in &mut p {
                // xorshift: a fixed probe set, independent of any seed a game uses.
                x ^= x << 13;
                x ^= x >> 7;
                x ^= x << 17;
                *v = (x >> 40) as f32 / (1u64 << 24) as f32 * 3.0 - 1.5;
            }
            probes.push(p);
        }
        for p in &probes {
            let Ok(reference) = self.evaluate_tract(p) else { return };
            let mut mine = [0.0; ACTION_V1_LEN];
            chain.evaluate(p, &mut mine);
            let agrees = mine.iter().zip(reference).all(|(a, b)| (a - b).abs() <= DENSE_AGREEMENT_TOLERANCE || (a.is_nan() && b.is_nan()));
            if !agrees {
                return;
            }
        }
        self.dense = Some(chain);
        self.metadata.evaluator = "dense";
    }

    /// What the file says about itself.
    pub fn metadata(&self) -> &OnnxMetadata {
        &self.metadata
    }

    /// How many evaluations have failed (errors or non-finite outputs) since load.
    pub fn failures(&self) -> u64 {
        self.errors
    }

    /// Evaluate the network on observation values (already scaled), without clipping, with the
    /// tick's evaluator.
    pub fn evaluate(&mut self, obs: &[f32; OBSERVATION_V1_LEN]) -> Result<[f32; ACTION_V1_LEN], String> {
        if let Some(chain) = self.dense.as_mut() {
            let mut out = [0.0; ACTION_V1_LEN];
            chain.evaluate(obs, &mut out);
            return Ok(out);
        }
        self.evaluate_tract(obs)
    }

    /// Evaluate with tract, whatever the tick uses.
    pub fn evaluate_tract(&mut self, obs: &[f32; OBSERVATION_V1_LEN]) -> Result<[f32; ACTION_V1_LEN], String> {
        // The input tensor is reused: once the previous run has released it, we hold the only
        // reference and can write into it in place.
        let input = Arc::get_mut(&mut self.input).ok_or("the input tensor is still shared")?;
        let mut view = input.try_as_plain_ram_mut().map_err(|e| e.to_string())?;
        view.as_slice_mut::<f32>().map_err(|e| e.to_string())?.copy_from_slice(obs);
        let outputs = self.state.run(tvec!(TValue::from_const(self.input.clone()))).map_err(|e| format!("{e:#}"))?;
        let out = outputs.first().ok_or("no output")?;
        let view = out.try_as_plain_ram().map_err(|e| e.to_string())?;
        let values = view.as_slice::<f32>().map_err(|e| e.to_string())?;
        let mut action = [0.0; ACTION_V1_LEN];
        if values.len() != ACTION_V1_LEN {
            return Err(format!("output has {} values, expected {ACTION_V1_LEN}", values.len()));
        }
        action.copy_from_slice(values);
        Ok(action)
    }
}

impl Policy for OnnxPolicy {
    fn name(&self) -> &str {
        &self.metadata.name
    }

    fn role(&self) -> Role {
        self.metadata.role
    }

    fn reset(&mut self, _seed: u64) {
        // A deterministic network has nothing to seed; its state holds no memory across ticks.
    }

    fn act(&mut self, observation: &Observation) -> Result<Action, PolicyError> {
        let values = match self.evaluate(&observation.values) {
            Ok(v) => v,
            Err(reason) => {
                self.errors += 1;
                return Err(PolicyError::Evaluation { policy: self.metadata.name.clone(), reason });
            }
        };
        let action = Action { values };
        if let Some(index) = action.first_non_finite() {
            self.errors += 1;
            return Err(PolicyError::NonFinite { policy: self.metadata.name.clone(), index });
        }
        Ok(action.clipped())
    }
}
