//! Export a trained policy as an ONNX file of the policy contract (policies/src/onnx), written
//! with tract's own protobuf types so that what we write is what the runtime's reader decodes.
//!
//! The graph is the deterministic policy: Gemm + Tanh per layer (the mean network), then, when
//! the role's gain is not 1, a Gemm with the diagonal gain matrix and no bias. Weights are
//! stored in × out (ONNX Gemm's B without transB), float32.

use fencing_policies::observation::observation_v1_scales;
use fencing_policies::onnx::keys;
use fencing_policies::{Role, ACTION_VERSION, ACTION_V1_LEN, OBSERVATION_V1_LEN, OBSERVATION_VERSION};
use prost::Message;
use tract_onnx::pb;

use crate::ppo::GaussianPolicy;

/// The producer name written into every exported file.
pub const PRODUCER: &str = "fencing-train";

fn tensor(name: &str, dims: &[usize], data: Vec<f32>) -> pb::TensorProto {
    pb::TensorProto {
        name: name.to_owned(),
        dims: dims.iter().map(|&d| d as i64).collect(),
        data_type: pb::tensor_proto::DataType::Float as i32,
        float_data: data,
        ..Default::default()
    }
}

fn value_info(name: &str, len: usize) -> pb::ValueInfoProto {
    let dim = |v: i64| pb::tensor_shape_proto::Dimension { value: Some(pb::tensor_shape_proto::dimension::Value::DimValue(v)), ..Default::default() };
    pb::ValueInfoProto {
        name: name.to_owned(),
        r#type: Some(pb::TypeProto {
            value: Some(pb::type_proto::Value::TensorType(pb::type_proto::Tensor {
                elem_type: pb::tensor_proto::DataType::Float as i32,
                shape: Some(pb::TensorShapeProto { dim: vec![dim(1), dim(len as i64)] }),
            })),
            ..Default::default()
        }),
        ..Default::default()
    }
}

fn node(op: &str, inputs: &[&str], output: &str) -> pb::NodeProto {
    pb::NodeProto {
        op_type: op.to_owned(),
        name: output.to_owned(),
        input: inputs.iter().map(|s| (*s).to_owned()).collect(),
        output: vec![output.to_owned()],
        ..Default::default()
    }
}

/// The ONNX bytes of `policy`'s deterministic action, for `role`, named `name`, with `extra`
/// metadata entries (provenance) after the contract's.
pub fn onnx_bytes(policy: &GaussianPolicy, role: Role, name: &str, extra: &[(String, String)]) -> Vec<u8> {
    let net = &policy.mean;
    assert_eq!(net.input_len(), OBSERVATION_V1_LEN, "the policy's input is observation v1");
    assert_eq!(net.output_len(), ACTION_V1_LEN, "the policy's output is action v1");
    let mut nodes = Vec::new();
    let mut initializer = Vec::new();
    let mut current = "obs".to_owned();
    let scaled = policy.gain.iter().any(|&g| g != 1.0);
    for l in 0..net.layers() {
        let (w, b) = net.layer(l);
        let (n_in, n_out) = (net.sizes[l], net.sizes[l + 1]);
        // ours is out × in; ONNX's B is in × out.
        let mut wt = vec![0.0f32; n_in * n_out];
        for j in 0..n_out {
            for i in 0..n_in {
                wt[i * n_out + j] = w[j * n_in + i] as f32;
            }
        }
        initializer.push(tensor(&format!("W{l}"), &[n_in, n_out], wt));
        initializer.push(tensor(&format!("B{l}"), &[n_out], b.iter().map(|&x| x as f32).collect()));
        let gemm = format!("gemm{l}");
        nodes.push(node("Gemm", &[&current, &format!("W{l}"), &format!("B{l}")], &gemm));
        let last = l + 1 == net.layers();
        let out = if last && !scaled { "action".to_owned() } else { format!("h{l}") };
        nodes.push(node("Tanh", &[&gemm], &out));
        current = out;
    }
    if scaled {
        let n = ACTION_V1_LEN;
        let mut diag = vec![0.0f32; n * n];
        for k in 0..n {
            diag[k * n + k] = policy.gain[k] as f32;
        }
        initializer.push(tensor("gain", &[n, n], diag));
        nodes.push(node("Gemm", &[&current, "gain"], "action"));
    }
    let graph = pb::GraphProto {
        name: name.to_owned(),
        node: nodes,
        initializer,
        input: vec![value_info("obs", OBSERVATION_V1_LEN)],
        output: vec![value_info("action", ACTION_V1_LEN)],
        ..Default::default()
    };
    let scales: Vec<f32> = observation_v1_scales().to_vec();
    let mut metadata = vec![
        (keys::OBSERVATION_VERSION.to_owned(), OBSERVATION_VERSION.to_owned()),
        (keys::ACTION_VERSION.to_owned(), ACTION_VERSION.to_owned()),
        (keys::ROLE.to_owned(), role.to_string()),
        (keys::OBSERVATION_SCALE.to_owned(), serde_json::to_string(&scales).expect("floats serialise")),
        (keys::NAME.to_owned(), name.to_owned()),
    ];
    metadata.extend(extra.iter().cloned());
    let model = pb::ModelProto {
        ir_version: 8,
        opset_import: vec![pb::OperatorSetIdProto { domain: String::new(), version: 13 }],
        producer_name: PRODUCER.to_owned(),
        producer_version: env!("CARGO_PKG_VERSION").to_owned(),
        graph: Some(graph),
        metadata_props: metadata.into_iter().map(|(key, value)| pb::StringStringEntryProto { key, value }).collect(),
        ..Default::default()
    };
    model.encode_to_vec()
}
