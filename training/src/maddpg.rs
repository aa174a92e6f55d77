//! MADDPG (Lowe et al. 2017) for the two-player zero-sum game of the seed's section 5.6, and
//! ST-MADDPG's variant of it (Algorithm 4): deterministic actors, one centralised critic
//! Q(s, a_p, a_a) of the protector's return, target networks by Polyak averaging, a replay
//! buffer, and Gaussian exploration noise.
//!
//! The game is zero-sum as in the seed (eq. 5.2–5.4): the protector ascends Q, the attacker
//! descends it, so one critic serves both (the seed's "centralised critic"). An update is
//!
//! 1. the critic: one Adam step on the mean squared TD error against
//!    y = r + γ (1 − done) Q'(s', μ_p'(s'), μ_a'(s')) (primes: the target networks);
//! 2. the actors on the same batch's states: simultaneous gradient play (MADDPG, the seed's
//!    "Normal") — the protector along ∇_θp J, the attacker against ∇_θa J, with
//!    J = mean_s Q(s, μ_p(s), μ_a(s)) — or, for ST-MADDPG, the leader along its total derivative
//!    ([`crate::stackelberg::leader_total_derivative`], λ and the conjugate-gradient iterations
//!    of [`ActorUpdate::Stackelberg`]) and the follower by its own gradient;
//! 3. every target network moved τ of the way to its online network.
//!
//! When the attacker leads, the leader's objective is −Q and its follower's cost −Q. The critic
//! is then handed to [`CriticGame`] reparametrised exactly: the first layer's columns of the two
//! actions swapped and the last layer negated ([`leader_view`]), so that the same leader update
//! serves both configurations (LA0 and LA1 in the seed).
//!
//! This is the learning arithmetic only. Playing the games that fill the buffer is the runtime's
//! (as PPO's rollouts are). It allocates: it serves training games, never the 100 Hz loop of a
//! game played against a person.

use nalgebra::DMatrix;
use rand::Rng;
use rand_distr::{Distribution, Normal};
use serde::{Deserialize, Serialize};

use crate::adam::{clip_global_norm, Adam};
use crate::mlp::{hstack, BatchCache, Mlp};
use crate::stackelberg::{leader_total_derivative, CriticGame, StackelbergGame};

/// One of the two agents (who leads a Stackelberg update, who learns in a best response).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Agent {
    /// The protector (the robot's side; the seed's LA0).
    Protector,
    /// The attacker (the seed's LA1).
    Attacker,
}

/// How the actors are updated.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum ActorUpdate {
    /// Both by their own gradients at once: MADDPG (the seed's "Normal").
    Simultaneous,
    /// The leader by the total derivative (eq. 5.4), the follower by its own gradient.
    Stackelberg {
        /// Who leads.
        leader: Agent,
        /// The implicit-map regularisation λ (the seed: 50, 500, 1000).
        lambda: f64,
        /// Conjugate-gradient iterations (the seed: 5).
        cg_iterations: usize,
    },
    /// One agent by its own gradient, the other held fixed: a best-response round of the seed's
    /// pre-training (5.6.2). The critic learns as always.
    BestResponse {
        /// Who learns.
        learner: Agent,
    },
}

/// MADDPG's numbers.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct MaddpgConfig {
    /// Discount γ.
    pub gamma: f64,
    /// Polyak step τ of the target networks.
    pub tau: f64,
    /// The actors' Adam step size (the seed: 8·10⁻⁴ in pre-training, 8·10⁻⁵ in co-evolution).
    pub actor_learning_rate: f64,
    /// The critic's Adam step size.
    pub critic_learning_rate: f64,
    /// Largest global norm of any gradient step (clipped beyond).
    pub max_grad_norm: f64,
    /// The actors' update.
    pub actor_update: ActorUpdate,
}

impl Default for MaddpgConfig {
    /// γ 0.95 and τ 0.01 are MADDPG's published defaults (Lowe et al. 2017, appendix); the
    /// step sizes are the seed's pre-training ones (5.6.2); the clip is ours.
    fn default() -> Self {
        Self {
            gamma: 0.95,
            tau: 0.01,
            actor_learning_rate: 8e-4,
            critic_learning_rate: 8e-4,
            max_grad_norm: 10.0,
            actor_update: ActorUpdate::Simultaneous,
        }
    }
}

/// A transition or a buffer whose widths do not match.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum MaddpgError {
    /// A vector of the wrong length.
    #[error("{field}: {got} values, expected {expected}")]
    Width {
        /// Which vector.
        field: &'static str,
        /// Its length.
        got: usize,
        /// The length expected.
        expected: usize,
    },
    /// A value that is not finite.
    #[error("{field}: a value is not finite")]
    NotFinite {
        /// Which vector.
        field: &'static str,
    },
    /// A sample asked of an empty buffer.
    #[error("the replay buffer is empty")]
    Empty,
    /// Bytes that are not a buffer written by [`ReplayBuffer::to_bytes`].
    #[error("not a replay buffer: {0}")]
    Bytes(String),
}

/// The first bytes of [`ReplayBuffer::to_bytes`].
const BUFFER_MAGIC: &[u8; 8] = b"FENRB001";

/// One step of the game as the buffer keeps it.
#[derive(Debug, Clone, Copy)]
pub struct Transition<'a> {
    /// The state (the critic's view of it).
    pub state: &'a [f64],
    /// The protector's action.
    pub protector_action: &'a [f64],
    /// The attacker's action.
    pub attacker_action: &'a [f64],
    /// The protector's reward (the attacker's is its negative).
    pub reward: f64,
    /// The next state.
    pub next_state: &'a [f64],
    /// Whether the episode ended with this step (no bootstrap beyond it).
    pub done: bool,
}

/// A sampled batch, one row per transition.
#[derive(Debug, Clone, PartialEq)]
pub struct Batch {
    /// States.
    pub states: DMatrix<f64>,
    /// The protector's actions.
    pub protector_actions: DMatrix<f64>,
    /// The attacker's actions.
    pub attacker_actions: DMatrix<f64>,
    /// Rewards.
    pub rewards: Vec<f64>,
    /// Next states.
    pub next_states: DMatrix<f64>,
    /// Ends of episode.
    pub dones: Vec<bool>,
}

/// The widths of a transition.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct Widths {
    /// State.
    pub state: usize,
    /// The protector's action.
    pub protector_action: usize,
    /// The attacker's action.
    pub attacker_action: usize,
}

impl Widths {
    fn row(&self) -> usize {
        2 * self.state + self.protector_action + self.attacker_action + 2
    }
}

/// A ring of the last `capacity` transitions (MADDPG's replay buffer; the seed's is 10⁶),
/// sampled uniformly. Rows are stored flat, and the storage grows to its capacity as it fills.
#[derive(Debug, Clone)]
pub struct ReplayBuffer {
    widths: Widths,
    capacity: usize,
    data: Vec<f64>,
    len: usize,
    next: usize,
}

impl ReplayBuffer {
    /// An empty buffer of `capacity` (at least 1) transitions of `widths`.
    pub fn new(widths: Widths, capacity: usize) -> Self {
        Self {
            widths,
            capacity: capacity.max(1),
            data: Vec::new(),
            len: 0,
            next: 0,
        }
    }

    /// Transitions held.
    pub fn len(&self) -> usize {
        self.len
    }

    /// Whether it holds none.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// Its capacity.
    pub fn capacity(&self) -> usize {
        self.capacity
    }

    /// Add one transition, overwriting the oldest when full. A transition of the wrong widths or
    /// with a value that is not finite is refused and nothing is written.
    pub fn push(&mut self, t: &Transition<'_>) -> Result<(), MaddpgError> {
        let w = self.widths;
        for (field, v, expected) in [
            ("state", t.state, w.state),
            ("protector_action", t.protector_action, w.protector_action),
            ("attacker_action", t.attacker_action, w.attacker_action),
            ("next_state", t.next_state, w.state),
        ] {
            if v.len() != expected {
                return Err(MaddpgError::Width {
                    field,
                    got: v.len(),
                    expected,
                });
            }
            if !v.iter().all(|x| x.is_finite()) {
                return Err(MaddpgError::NotFinite { field });
            }
        }
        if !t.reward.is_finite() {
            return Err(MaddpgError::NotFinite { field: "reward" });
        }
        let row = w.row();
        let at = self.next * row;
        if at == self.data.len() {
            self.data.resize(at + row, 0.0);
        }
        let dst = &mut self.data[at..at + row];
        let mut k = 0;
        for v in [t.state, t.protector_action, t.attacker_action, t.next_state] {
            dst[k..k + v.len()].copy_from_slice(v);
            k += v.len();
        }
        dst[k] = t.reward;
        dst[k + 1] = if t.done { 1.0 } else { 0.0 };
        self.next = (self.next + 1) % self.capacity;
        self.len = (self.len + 1).min(self.capacity);
        Ok(())
    }

    /// The `i`-th transition held, oldest first (for tests and inspection).
    pub fn get(&self, i: usize) -> Option<Transition<'_>> {
        if i >= self.len {
            return None;
        }
        let slot = if self.len < self.capacity {
            i
        } else {
            (self.next + i) % self.capacity
        };
        Some(self.transition(slot))
    }

    fn transition(&self, slot: usize) -> Transition<'_> {
        let w = self.widths;
        let r = &self.data[slot * w.row()..(slot + 1) * w.row()];
        let (state, r) = r.split_at(w.state);
        let (protector_action, r) = r.split_at(w.protector_action);
        let (attacker_action, r) = r.split_at(w.attacker_action);
        let (next_state, r) = r.split_at(w.state);
        Transition {
            state,
            protector_action,
            attacker_action,
            reward: r[0],
            next_state,
            done: r[1] != 0.0,
        }
    }

    /// The buffer as bytes, to checkpoint it: a magic, the widths, capacity, length and next
    /// slot (little-endian u64), then the rows held (f64, little-endian), in slot order.
    pub fn to_bytes(&self) -> Vec<u8> {
        let mut out = Vec::with_capacity(56 + self.data.len() * 8);
        out.extend_from_slice(BUFFER_MAGIC);
        for v in [self.widths.state, self.widths.protector_action, self.widths.attacker_action, self.capacity, self.len, self.next] {
            out.extend_from_slice(&(v as u64).to_le_bytes());
        }
        for x in &self.data[..self.len * self.widths.row()] {
            out.extend_from_slice(&x.to_le_bytes());
        }
        out
    }

    /// A buffer read back from [`ReplayBuffer::to_bytes`]; a truncated or inconsistent file is an
    /// error, never a partial buffer.
    pub fn from_bytes(bytes: &[u8]) -> Result<Self, MaddpgError> {
        let bad = |why: &str| MaddpgError::Bytes(why.to_string());
        if bytes.len() < 56 || &bytes[..8] != BUFFER_MAGIC {
            return Err(bad("no header"));
        }
        let word = |i: usize| -> Result<usize, MaddpgError> {
            let v = u64::from_le_bytes(bytes[8 + 8 * i..16 + 8 * i].try_into().expect("8 bytes"));
            usize::try_from(v).map_err(|_| bad("a count beyond this machine's"))
        };
        let widths = Widths { state: word(0)?, protector_action: word(1)?, attacker_action: word(2)? };
        let (capacity, len, next) = (word(3)?, word(4)?, word(5)?);
        if capacity == 0 || len > capacity || next >= capacity || (len < capacity && next != len) {
            return Err(bad("inconsistent capacity, length and next slot"));
        }
        let values = len.checked_mul(widths.row()).ok_or_else(|| bad("too large"))?;
        let body = &bytes[56..];
        if body.len() != values.checked_mul(8).ok_or_else(|| bad("too large"))? {
            return Err(bad(&format!("{} bytes of rows, expected {}", body.len(), values * 8)));
        }
        let data: Vec<f64> = body.chunks_exact(8).map(|c| f64::from_le_bytes(c.try_into().expect("8 bytes"))).collect();
        if !data.iter().all(|x| x.is_finite()) {
            return Err(bad("a value that is not finite"));
        }
        Ok(Self { widths, capacity, data, len, next })
    }

    /// `n` transitions drawn uniformly with replacement.
    pub fn sample(&self, n: usize, rng: &mut impl Rng) -> Result<Batch, MaddpgError> {
        if self.len == 0 {
            return Err(MaddpgError::Empty);
        }
        let w = self.widths;
        let mut b = Batch {
            states: DMatrix::zeros(n, w.state),
            protector_actions: DMatrix::zeros(n, w.protector_action),
            attacker_actions: DMatrix::zeros(n, w.attacker_action),
            rewards: Vec::with_capacity(n),
            next_states: DMatrix::zeros(n, w.state),
            dones: Vec::with_capacity(n),
        };
        for i in 0..n {
            let t = self.transition(rng.random_range(0..self.len));
            copy_row(&mut b.states, i, t.state);
            copy_row(&mut b.protector_actions, i, t.protector_action);
            copy_row(&mut b.attacker_actions, i, t.attacker_action);
            copy_row(&mut b.next_states, i, t.next_state);
            b.rewards.push(t.reward);
            b.dones.push(t.done);
        }
        Ok(b)
    }
}

fn copy_row(m: &mut DMatrix<f64>, i: usize, v: &[f64]) {
    for (j, x) in v.iter().enumerate() {
        m[(i, j)] = *x;
    }
}

/// The critic as the leader's [`CriticGame`] needs it when the attacker leads: input
/// (s, a_a, a_p) and output −Q. Exact: layer 0's weight columns of the two actions swapped,
/// the (linear) last layer's weights and bias negated.
pub fn leader_view(critic: &Mlp, widths: Widths) -> Mlp {
    let mut v = critic.clone();
    let n_in = critic.sizes[0];
    let n_out0 = critic.sizes[1];
    let (s, p, a) = (
        widths.state,
        widths.protector_action,
        widths.attacker_action,
    );
    for j in 0..n_out0 {
        let row = &critic.params[j * n_in..(j + 1) * n_in];
        let dst = &mut v.params[j * n_in..(j + 1) * n_in];
        dst[s..s + a].copy_from_slice(&row[s + p..s + p + a]);
        dst[s + a..s + a + p].copy_from_slice(&row[s..s + p]);
    }
    let layers = critic.layers();
    let last_start: usize = (0..layers - 1)
        .map(|l| critic.sizes[l] * critic.sizes[l + 1] + critic.sizes[l + 1])
        .sum();
    for x in &mut v.params[last_start..] {
        *x = -*x;
    }
    v
}

/// What one update did.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct UpdateStats {
    /// The critic's mean squared TD error before its step.
    pub critic_loss: f64,
    /// J: the mean Q over the batch's states at the actors' actions, before their steps.
    pub mean_q: f64,
    /// The norm of the protector's step direction (before clipping).
    pub protector_grad_norm: f64,
    /// The norm of the attacker's.
    pub attacker_grad_norm: f64,
    /// The leader's anticipation term's norm (0 for simultaneous updates).
    pub correction_norm: f64,
    /// The conjugate-gradient solve's relative residual (0 for simultaneous updates).
    pub cg_residual: f64,
}

/// The two actors, their critic, the target networks and their optimisers (serialisable: a
/// checkpoint is this and the buffer).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Maddpg {
    /// The numbers.
    pub config: MaddpgConfig,
    /// The widths of states and actions.
    pub widths: Widths,
    /// μ_p: state → the protector's action (tanh output, in [−1, 1]).
    pub protector: Mlp,
    /// μ_a: state → the attacker's action.
    pub attacker: Mlp,
    /// Q: state ⊕ a_p ⊕ a_a → the protector's return (linear output).
    pub critic: Mlp,
    target_protector: Mlp,
    target_attacker: Mlp,
    target_critic: Mlp,
    protector_adam: Adam,
    attacker_adam: Adam,
    critic_adam: Adam,
    updates: u64,
}

fn sizes(input: usize, hidden: &[usize], output: usize) -> Vec<usize> {
    std::iter::once(input)
        .chain(hidden.iter().copied())
        .chain(std::iter::once(output))
        .collect()
}

impl Maddpg {
    /// Fresh networks with `hidden` layers each (the seed's 5.6 gives none; ours: 64, 64), drawn
    /// from `rng`; the targets start as copies.
    pub fn new(widths: Widths, hidden: &[usize], config: MaddpgConfig, rng: &mut impl Rng) -> Self {
        let protector = Mlp::new(
            &sizes(widths.state, hidden, widths.protector_action),
            true,
            0.1,
            rng,
        );
        let attacker = Mlp::new(
            &sizes(widths.state, hidden, widths.attacker_action),
            true,
            0.1,
            rng,
        );
        let critic = Mlp::new(
            &sizes(
                widths.state + widths.protector_action + widths.attacker_action,
                hidden,
                1,
            ),
            false,
            1.0,
            rng,
        );
        Self {
            config,
            widths,
            protector_adam: Adam::new(protector.params.len(), config.actor_learning_rate),
            attacker_adam: Adam::new(attacker.params.len(), config.actor_learning_rate),
            critic_adam: Adam::new(critic.params.len(), config.critic_learning_rate),
            target_protector: protector.clone(),
            target_attacker: attacker.clone(),
            target_critic: critic.clone(),
            protector,
            attacker,
            critic,
            updates: 0,
        }
    }

    /// The same networks (and target networks) under another configuration, with fresh
    /// optimisers and no updates counted: the next stage of a pre-training, or the co-evolution
    /// from a pre-trained pair.
    pub fn restarted(&self, config: MaddpgConfig) -> Self {
        Self {
            config,
            protector_adam: Adam::new(self.protector.params.len(), config.actor_learning_rate),
            attacker_adam: Adam::new(self.attacker.params.len(), config.actor_learning_rate),
            critic_adam: Adam::new(self.critic.params.len(), config.critic_learning_rate),
            updates: 0,
            ..self.clone()
        }
    }

    /// Updates made.
    pub fn updates(&self) -> u64 {
        self.updates
    }

    /// The target networks (protector, attacker, critic).
    pub fn targets(&self) -> (&Mlp, &Mlp, &Mlp) {
        (
            &self.target_protector,
            &self.target_attacker,
            &self.target_critic,
        )
    }

    /// An action for exploration: μ(s) plus N(0, `noise_sd`) per component, clipped to [−1, 1].
    pub fn explore(actor: &Mlp, state: &[f64], noise_sd: f64, rng: &mut impl Rng) -> Vec<f64> {
        let mut a = actor.evaluate(state);
        if let Ok(n) = Normal::new(0.0, noise_sd.max(0.0)) {
            for x in &mut a {
                *x = (*x + n.sample(rng)).clamp(-1.0, 1.0);
            }
        }
        a
    }

    /// The critic's mean squared TD error on `batch` and its gradient (for the update and for
    /// tests against finite differences).
    pub fn critic_loss_and_gradient(&self, batch: &Batch) -> (f64, Vec<f64>) {
        let n = batch.rewards.len().max(1);
        let mut c = BatchCache::default();
        let next_p = self
            .target_protector
            .forward_batch(batch.next_states.clone(), &mut c)
            .clone();
        let next_a = self
            .target_attacker
            .forward_batch(batch.next_states.clone(), &mut c)
            .clone();
        let q_next = self
            .target_critic
            .forward_batch(hstack(&[&batch.next_states, &next_p, &next_a]), &mut c)
            .clone();
        let mut cache = BatchCache::default();
        let q = self
            .critic
            .forward_batch(
                hstack(&[
                    &batch.states,
                    &batch.protector_actions,
                    &batch.attacker_actions,
                ]),
                &mut cache,
            )
            .clone();
        let mut d = DMatrix::zeros(q.nrows(), 1);
        let mut loss = 0.0;
        for i in 0..q.nrows() {
            let bootstrap = if batch.dones[i] {
                0.0
            } else {
                self.config.gamma * q_next[(i, 0)]
            };
            let err = q[(i, 0)] - (batch.rewards[i] + bootstrap);
            loss += err * err / n as f64;
            d[(i, 0)] = 2.0 * err / n as f64;
        }
        let mut g = vec![0.0; self.critic.params.len()];
        self.critic.backward_batch(&cache, d, &mut g);
        (loss, g)
    }

    /// One update on `batch`: critic, actors, targets (see the module documentation).
    pub fn update(&mut self, batch: &Batch) -> UpdateStats {
        let (critic_loss, mut gc) = self.critic_loss_and_gradient(batch);
        clip_global_norm(&mut gc, self.config.max_grad_norm);
        self.critic_adam.step(&mut self.critic.params, &gc);

        let states: Vec<Vec<f64>> = batch
            .states
            .row_iter()
            .map(|r| r.iter().copied().collect())
            .collect();
        let game = CriticGame {
            critic: self.critic.clone(),
            leader: self.protector.clone(),
            follower: self.attacker.clone(),
            states,
        };
        let mean_q = game.objective(&self.protector.params, &self.attacker.params);
        // Ascent directions: the protector's of J, the attacker's of −J.
        let (mut dp, mut da, correction_norm, cg_residual) = match self.config.actor_update {
            ActorUpdate::Simultaneous => {
                let (gp, ga) = game.leader_gradients(&self.protector.params, &self.attacker.params);
                (gp, ga.iter().map(|g| -g).collect::<Vec<_>>(), 0.0, 0.0)
            }
            ActorUpdate::BestResponse { learner } => {
                let (gp, ga) = game.leader_gradients(&self.protector.params, &self.attacker.params);
                let (np, na) = (gp.len(), ga.len());
                match learner {
                    Agent::Protector => (gp, vec![0.0; na], 0.0, 0.0),
                    Agent::Attacker => (vec![0.0; np], ga.iter().map(|g| -g).collect(), 0.0, 0.0),
                }
            }
            ActorUpdate::Stackelberg {
                leader: Agent::Protector,
                lambda,
                cg_iterations,
            } => {
                let t = leader_total_derivative(
                    &game,
                    &self.protector.params,
                    &self.attacker.params,
                    lambda,
                    cg_iterations,
                );
                let ga = game.follower_gradient(&self.protector.params, &self.attacker.params);
                (
                    t.total,
                    ga.iter().map(|g| -g).collect(),
                    norm(&t.correction),
                    t.cg.relative_residual,
                )
            }
            ActorUpdate::Stackelberg {
                leader: Agent::Attacker,
                lambda,
                cg_iterations,
            } => {
                // The attacker leads, ascending −Q; the protector follows, descending −Q.
                let view = CriticGame {
                    critic: leader_view(&self.critic, self.widths),
                    leader: self.attacker.clone(),
                    follower: self.protector.clone(),
                    states: game.states.clone(),
                };
                let t = leader_total_derivative(
                    &view,
                    &self.attacker.params,
                    &self.protector.params,
                    lambda,
                    cg_iterations,
                );
                let gp = view.follower_gradient(&self.attacker.params, &self.protector.params);
                (
                    gp.iter().map(|g| -g).collect(),
                    t.total,
                    norm(&t.correction),
                    t.cg.relative_residual,
                )
            }
        };
        let protector_grad_norm = norm(&dp);
        let attacker_grad_norm = norm(&da);
        // Adam descends: hand it the negated ascent directions.
        for g in dp.iter_mut().chain(da.iter_mut()) {
            *g = -*g;
        }
        clip_global_norm(&mut dp, self.config.max_grad_norm);
        clip_global_norm(&mut da, self.config.max_grad_norm);
        // The agent held fixed in a best response takes no step at all (Adam's momentum would
        // move it on a zero gradient).
        let only = match self.config.actor_update {
            ActorUpdate::BestResponse { learner } => Some(learner),
            _ => None,
        };
        if only != Some(Agent::Attacker) {
            self.protector_adam.step(&mut self.protector.params, &dp);
        }
        if only != Some(Agent::Protector) {
            self.attacker_adam.step(&mut self.attacker.params, &da);
        }

        let tau = self.config.tau;
        polyak(&mut self.target_protector, &self.protector, tau);
        polyak(&mut self.target_attacker, &self.attacker, tau);
        polyak(&mut self.target_critic, &self.critic, tau);
        self.updates += 1;
        UpdateStats {
            critic_loss,
            mean_q,
            protector_grad_norm,
            attacker_grad_norm,
            correction_norm,
            cg_residual,
        }
    }
}

fn norm(v: &[f64]) -> f64 {
    v.iter().map(|x| x * x).sum::<f64>().sqrt()
}

/// Move `target` τ of the way to `online`: θ' ← τ θ + (1 − τ) θ'.
pub fn polyak(target: &mut Mlp, online: &Mlp, tau: f64) {
    for (t, o) in target.params.iter_mut().zip(&online.params) {
        *t = tau * o + (1.0 - tau) * *t;
    }
}
