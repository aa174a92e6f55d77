//! System identification of the arm and its controller (seed 4.3.4): recordings of a command
//! sequence on an arm, excitation sequences to record, and the CMA-ES fit of the plant's
//! parameters θ_m and the controller's gains θ_c that make the simulated arm follow them.
//!
//! - [`recording`]: the CSV format (commands, joints, bat pose per 10 ms step), its strict
//!   reader and the writer any [`ArmHardware`](crate::robot::ArmHardware) records through.
//! - [`excitation`]: sums of sines and steps in bat-pose space, inside every bound, slowed;
//!   playing a sequence through the controller.
//! - [`fit`]: the replay, the error, the search and its resumable record.
//! - the fitted parameters are a [`ArmParams`] file (`controller::arm_params`), which the
//!   engine's setup applies.
//! - [`plot`]: recorded vs simulated trajectories as SVG.

pub mod excitation;
pub mod fit;
pub mod plot;
pub mod recording;

pub use excitation::{excitation, play, ExcitationConfig, MeasurementNoise};
pub use fit::{fit, FitConfig, FitReport};
pub use crate::controller::ArmParams;
pub use recording::{read_commands, read_folder, read_recording, Recording, RecordingWriter};
