//! Learning the robot's (and the antagonist's) policies, without the simulation: small tanh
//! networks, the Gaussian policy and PPO (Schulman et al. 2017) with Adam, MADDPG's updates, the
//! Stackelberg leader's update of ST-MADDPG (exact second-order products, conjugate gradient), and the
//! export of a trained policy to an ONNX file of the policy contract.
//!
//! The co-evolution that plays games to learn from (the seed's Algorithm 3) lives in the
//! runtime (`fencing train`), beside the simulation it runs; this crate is the arithmetic.

pub mod adam;
pub mod export;
pub mod maddpg;
pub mod mlp;
pub mod ppo;
pub mod stackelberg;

pub use adam::Adam;
pub use export::onnx_bytes;
pub use mlp::{BatchCache, Cache, Mlp};
pub use ppo::{gae, update, Agent, GaussianPolicy, PpoConfig, Step, UpdateStats};
