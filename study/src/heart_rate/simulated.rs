//! A simulated heart-rate sensor for testing mode.
//!
//! The rate relaxes toward a target set by what the participant does, with first-order-plus-
//! dead-time (FOPDT) dynamics:
//!
//! ```text
//! τ · dHR/dt = HR_target(t − θ) − HR(t)
//! HR_target  = baseline(activity) + exertion_bpm_per_mps · mean tip speed over the last second
//!              + arousal_bpm while playing + a short bump after each penalty
//! ```
//!
//! The numbers and where they come from:
//!
//! - **Time constants.** Heart-rate on-kinetics at the onset of moderate exercise are well fitted
//!   by a first-order response with a time constant of a few tens of seconds, and recovery is
//!   slower than the rise (Linnarsson 1974, Acta Physiol. Scand. Suppl. 415; Hughson &
//!   Morrissey 1982, J. Appl. Physiol. 52(4):921–929; Cheng et al. 2008, IEEE TBME 55(11), who
//!   identify a Hammerstein model of HR response to treadmill exercise with time constants of
//!   the same order). Defaults: `tau_rise_s` = 30 s, `tau_fall_s` = 60 s.
//! - **Dead time.** The first change of HR after a step in work rate comes within a few
//!   seconds (the fast vagal-withdrawal phase); a FOPDT fit puts the delay at a few seconds.
//!   Default `dead_time_s` = 3 s.
//! - **Baselines.** Resting HR of healthy adults is typically 60–80 bpm; slow walking adds
//!   about 15–30 bpm. A participant's pair is drawn per participant from those ranges
//!   ([`SimulatedHeartRateConfig::for_participant`]).
//! - **Exertion, arousal and penalty gains** are drawn per participant from ranges fitted by
//!   `fencing calibrate-participant` to the seed's shares (section 4.4.1: peaks above the
//!   walking baseline in 92.6 % of games, 20–58 % above it in 29 %; sections in all four
//!   heart-rate groups of Fig. 4.5b); the defaults below are the prior the fit starts from.
//! - **Dropouts.** Optical sensors lose skin contact now and then; the default onset rate of one
//!   per ~4 minutes with 2–8 s gaps is ours. Each second of a dropout is a sample with
//!   `dropout = true` and contact `not_detected`, as a Polar-like sensor reports it.
//!
//! The sensor reports once per second (Polar OH1-class devices notify at about 1 Hz), with one
//! RR interval per notification. Seeded: the same seed and the same activities give the same
//! samples.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};
use serde::{Deserialize, Serialize};

use super::{Activity, HeartRateSample, HeartRateSource, SensorContact};

/// Integration step of the FOPDT model, seconds (ten per reported sample).
const STEP_S: f64 = 0.1;
/// Interval between reported samples, seconds.
const SAMPLE_INTERVAL_S: f64 = 1.0;

/// The simulated sensor's parameters (one participant's physiology and the sensor's habits).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SimulatedHeartRateConfig {
    /// Resting (sitting) heart rate, bpm.
    pub resting_bpm: f64,
    /// Heart rate while walking slowly, bpm.
    pub walking_bpm: f64,
    /// Maximum heart rate, bpm (Tanaka et al. 2001: 208 − 0.7 × age; 188 at 29 years, the
    /// seed's mean age).
    pub max_bpm: f64,
    /// Rise toward a higher target, seconds.
    pub tau_rise_s: f64,
    /// Fall toward a lower target, seconds.
    pub tau_fall_s: f64,
    /// Delay between a change of activity and the first change of rate, seconds.
    pub dead_time_s: f64,
    /// Extra rate per m/s of mean bat-tip speed while playing, bpm·s/m (ours).
    pub exertion_bpm_per_mps: f64,
    /// Extra rate while playing from competition alone, bpm (ours).
    pub arousal_bpm: f64,
    /// Extra target after a penalty (frustration, surprise), bpm, decaying over `penalty_bump_s`.
    pub penalty_bump_bpm: f64,
    /// How long a penalty bump lasts, seconds.
    pub penalty_bump_s: f64,
    /// Beat-to-beat noise on the reported rate, standard deviation, bpm.
    pub noise_bpm: f64,
    /// Dropout onsets per second of recording.
    pub dropout_rate_per_s: f64,
    /// Shortest dropout, seconds.
    pub dropout_min_s: f64,
    /// Longest dropout, seconds.
    pub dropout_max_s: f64,
    /// Seeds the noise and the dropouts.
    pub seed: u64,
}

impl Default for SimulatedHeartRateConfig {
    fn default() -> Self {
        SimulatedHeartRateConfig {
            resting_bpm: 70.0,
            walking_bpm: 92.0,
            max_bpm: 188.0,
            tau_rise_s: 30.0,
            tau_fall_s: 60.0,
            dead_time_s: 3.0,
            exertion_bpm_per_mps: 30.0,
            arousal_bpm: 10.0,
            penalty_bump_bpm: 4.0,
            penalty_bump_s: 5.0,
            noise_bpm: 1.5,
            dropout_rate_per_s: 1.0 / 240.0,
            dropout_min_s: 2.0,
            dropout_max_s: 8.0,
            seed: 0,
        }
    }
}

impl SimulatedHeartRateConfig {
    /// One participant's physiology, drawn from `seed` out of the fitted population of
    /// synthetic participants ([`crate::synthetic::ParticipantPopulation::fitted`]: resting
    /// 60–80 bpm, walking 15–30 bpm above it, exertion, arousal and penalty responses fitted to
    /// the seed's heart-rate shares).
    pub fn for_participant(seed: u64) -> Self {
        crate::synthetic::ParticipantPopulation::fitted().draw(seed).heart_rate
    }
}

/// The simulated sensor; see the module documentation for the model.
#[derive(Debug, Clone)]
pub struct SimulatedHeartRate {
    config: SimulatedHeartRateConfig,
    rng: ChaCha8Rng,
    /// Steps of STEP_S the model has been integrated over since session time 0.
    step: u64,
    /// The modelled (noise-free) rate, bpm.
    rate_bpm: f64,
    /// Targets of the last `dead_time_s`, oldest first, one per STEP_S: the dead-time line.
    delayed_targets_bpm: std::collections::VecDeque<f64>,
    /// Session time until which the sensor is in a dropout, seconds.
    dropout_until_s: f64,
    /// Session time of the last penalty, seconds.
    last_penalty_s: f64,
}

impl SimulatedHeartRate {
    /// A sensor on a participant at rest at session time 0.
    pub fn new(config: SimulatedHeartRateConfig) -> Self {
        let delay_steps = (config.dead_time_s / STEP_S).round().max(0.0) as usize;
        SimulatedHeartRate {
            rng: ChaCha8Rng::seed_from_u64(config.seed),
            step: 0,
            rate_bpm: config.resting_bpm,
            delayed_targets_bpm: std::iter::repeat_n(config.resting_bpm, delay_steps).collect(),
            dropout_until_s: f64::NEG_INFINITY,
            last_penalty_s: f64::NEG_INFINITY,
            config,
        }
    }

    /// The parameters.
    pub fn config(&self) -> &SimulatedHeartRateConfig {
        &self.config
    }

    /// The modelled rate now, bpm (without noise).
    pub fn modelled_rate_bpm(&self) -> f64 {
        self.rate_bpm
    }

    fn baseline_bpm(&self, activity: &Activity<'_>) -> f64 {
        let c = &self.config;
        let walk_gain = c.walking_bpm - c.resting_bpm;
        match activity {
            Activity::Sitting => c.resting_bpm,
            Activity::Walking => c.walking_bpm,
            // Standing adds roughly a quarter of walking's rise; gentle bat play about half.
            Activity::Standing => c.resting_bpm + 0.25 * walk_gain,
            Activity::Familiarisation => c.resting_bpm + 0.5 * walk_gain,
            Activity::Playing { .. } => c.resting_bpm + 0.25 * walk_gain + c.arousal_bpm,
        }
    }

    /// The target at session time `t_s`, given the activity that started at `start_s`.
    fn target_bpm(&mut self, activity: &Activity<'_>, start_s: f64, t_s: f64) -> f64 {
        let mut target = self.baseline_bpm(activity);
        if let Activity::Playing { frames, tick_s } = activity {
            if *tick_s > 0.0 && !frames.is_empty() {
                let tick =
                    (((t_s - start_s) / tick_s).floor().max(0.0) as usize).min(frames.len() - 1);
                let window = ((1.0 / tick_s).round() as usize).max(1);
                let from = tick.saturating_sub(window - 1);
                let slice = &frames[from..=tick];
                let speed_mps = slice
                    .iter()
                    .map(|f| f64::from(f.attacker.tip_velocity_mps.length()))
                    .filter(|v| v.is_finite())
                    .sum::<f64>()
                    / slice.len() as f64;
                target += self.config.exertion_bpm_per_mps * speed_mps;
                if frames[tick].events.penalty {
                    self.last_penalty_s = t_s;
                }
            }
        }
        let since_penalty_s = t_s - self.last_penalty_s;
        if since_penalty_s >= 0.0 && since_penalty_s < self.config.penalty_bump_s {
            target +=
                self.config.penalty_bump_bpm * (1.0 - since_penalty_s / self.config.penalty_bump_s);
        }
        target.min(self.config.max_bpm)
    }

    fn integrate_step(&mut self, target_now_bpm: f64) {
        let delayed = if self.delayed_targets_bpm.is_empty() {
            target_now_bpm
        } else {
            self.delayed_targets_bpm.push_back(target_now_bpm);
            self.delayed_targets_bpm
                .pop_front()
                .unwrap_or(target_now_bpm)
        };
        let tau_s = if delayed > self.rate_bpm {
            self.config.tau_rise_s
        } else {
            self.config.tau_fall_s
        };
        // Exact discretisation of the first-order lag over one step.
        let alpha = 1.0 - (-STEP_S / tau_s.max(STEP_S)).exp();
        self.rate_bpm += alpha * (delayed - self.rate_bpm);
        self.step += 1;
    }

    fn report(&mut self) -> HeartRateSample {
        let t_s = self.step as f64 * STEP_S;
        let c = self.config;
        if t_s >= self.dropout_until_s
            && self
                .rng
                .random_bool((c.dropout_rate_per_s * SAMPLE_INTERVAL_S).clamp(0.0, 1.0))
        {
            self.dropout_until_s = t_s
                + self
                    .rng
                    .random_range(c.dropout_min_s..=c.dropout_max_s.max(c.dropout_min_s));
        }
        if t_s < self.dropout_until_s {
            return HeartRateSample {
                session_time_s: t_s,
                rate_bpm: None,
                contact: SensorContact::NotDetected,
                energy_expended_kj: None,
                rr_intervals_s: Vec::new(),
                dropout: true,
            };
        }
        let noise = Normal::new(0.0, c.noise_bpm.max(0.0))
            .map(|n| n.sample(&mut self.rng))
            .unwrap_or(0.0);
        let rate = (self.rate_bpm + noise).clamp(30.0, 250.0);
        // The RR interval the sensor measured: one beat at the rate, quantised as on the wire.
        let rr_1024ths = (60.0 / rate * 1024.0).round();
        HeartRateSample {
            session_time_s: t_s,
            rate_bpm: Some(rate.round() as u16),
            contact: SensorContact::Detected,
            energy_expended_kj: None,
            rr_intervals_s: vec![rr_1024ths / 1024.0],
            dropout: false,
        }
    }
}

impl HeartRateSource for SimulatedHeartRate {
    fn name(&self) -> &str {
        "simulated"
    }

    fn collect(
        &mut self,
        start_s: f64,
        duration_s: f64,
        activity: Activity<'_>,
    ) -> Vec<HeartRateSample> {
        // Counted in whole steps so that stretches that meet share no sample and lose none.
        let to_step = |t_s: f64| {
            if t_s.is_finite() && t_s > 0.0 {
                (t_s / STEP_S).round() as u64
            } else {
                0
            }
        };
        let start_step = to_step(start_s);
        let end_step = to_step(start_s + duration_s.max(0.0));
        let steps_per_sample = (SAMPLE_INTERVAL_S / STEP_S).round() as u64;
        // Time the session did not account for (a questionnaire, a pause) is spent standing,
        // and its samples are not part of this stretch.
        while self.step < start_step {
            if self.step % steps_per_sample == 0 {
                self.report();
            }
            let t = self.step as f64 * STEP_S;
            let target = self.target_bpm(&Activity::Standing, t, t);
            self.integrate_step(target);
        }
        let mut samples = Vec::new();
        while self.step < end_step {
            if self.step % steps_per_sample == 0 {
                samples.push(self.report());
            }
            let t = self.step as f64 * STEP_S;
            let target = self.target_bpm(&activity, start_step as f64 * STEP_S, t);
            self.integrate_step(target);
        }
        samples
    }
}
