//! The Stackelberg leader's update of ST-MADDPG (seed chapter 5, eq. 5.4 and Algorithm 4): the
//! total derivative that anticipates the follower's response,
//!
//!   ∇J = ∇_θ1 J1 − ∇_θ1θ2 C2 · (∇²_θ2 C2 + λI)⁻¹ · ∇_θ2 J1,
//!
//! for a leader ascending J1 and a follower descending its cost C2 (the seed's zero-sum game has
//! C2 = J1 = J: eq. 5.2–5.4), with the implicit-map regularisation λ (5.2.1) and the
//! inverse-Hessian-vector product by conjugate gradient (five iterations in the seed).
//!
//! The second-order products are exact, not finite differences: forward mode over the reverse
//! pass. The actors' and the critic's passes are written once over a [`Scalar`], and run on
//! [`Dual`] numbers with the follower's parameters θ2 + ε·v; the tangent of the follower's
//! gradient is then the Hessian-vector product ∇²_θ2 J · v, and the tangent of the leader's
//! gradient in the same pass the mixed product ∇_θ1θ2 J · v (Pearlmutter's R-operator, by dual
//! arithmetic). This is exact where the seed's chain-rule expansion keeps only the actor's own
//! curvature term: the Hessian here includes ∇_θ2μ ∇²_a2 Q ∇_θ2μᵀ as well.
//!
//! [`CriticGame`] is MADDPG's objective over a batch of states: J(θ1, θ2) = mean_s Q_w(s,
//! μ_θ1(s), μ_θ2(s)) with a fixed centralised critic. Any other [`StackelbergGame`] (the tests'
//! quadratic game) uses the same [`leader_total_derivative`].

use std::ops::{Add, AddAssign, Mul, Neg, Sub};

use nalgebra::{DMatrix, DMatrixView, DMatrixViewMut};

use crate::mlp::{hstack, Mlp};

/// What the passes compute in: `f64`, or [`Dual`] for directional derivatives.
pub trait Scalar: Copy + Default + Add<Output = Self> + Sub<Output = Self> + Mul<Output = Self> + Neg<Output = Self> + AddAssign {
    /// A constant.
    fn constant(x: f64) -> Self;
    /// tanh.
    fn tanh(self) -> Self;
}

impl Scalar for f64 {
    fn constant(x: f64) -> Self {
        x
    }
    fn tanh(self) -> Self {
        f64::tanh(self)
    }
}

/// A dual number `re + du·ε` with ε² = 0: `du` carries the derivative along one direction.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Dual {
    /// The value.
    pub re: f64,
    /// Its derivative along the direction.
    pub du: f64,
}

impl Add for Dual {
    type Output = Dual;
    fn add(self, o: Dual) -> Dual {
        Dual { re: self.re + o.re, du: self.du + o.du }
    }
}
impl Sub for Dual {
    type Output = Dual;
    fn sub(self, o: Dual) -> Dual {
        Dual { re: self.re - o.re, du: self.du - o.du }
    }
}
impl Mul for Dual {
    type Output = Dual;
    fn mul(self, o: Dual) -> Dual {
        Dual { re: self.re * o.re, du: self.re * o.du + self.du * o.re }
    }
}
impl Neg for Dual {
    type Output = Dual;
    fn neg(self) -> Dual {
        Dual { re: -self.re, du: -self.du }
    }
}
impl AddAssign for Dual {
    fn add_assign(&mut self, o: Dual) {
        self.re += o.re;
        self.du += o.du;
    }
}
impl Scalar for Dual {
    fn constant(x: f64) -> Self {
        Dual { re: x, du: 0.0 }
    }
    fn tanh(self) -> Self {
        let t = self.re.tanh();
        Dual { re: t, du: self.du * (1.0 - t * t) }
    }
}

/// A network's shape (as [`Mlp`] lays its parameters out) and one pass's activations.
struct Pass<T> {
    acts: Vec<Vec<T>>,
}

fn offsets(sizes: &[usize], l: usize) -> (usize, usize) {
    let mut o = 0;
    for k in 0..l {
        o += sizes[k] * sizes[k + 1] + sizes[k + 1];
    }
    (o, o + sizes[l] * sizes[l + 1])
}

/// The forward pass of a network of `sizes` (tanh hidden layers, tanh output when
/// `output_tanh`) with `params` in [`Mlp`]'s layout.
fn forward<T: Scalar>(sizes: &[usize], output_tanh: bool, params: &[T], x: &[T]) -> Pass<T> {
    let layers = sizes.len() - 1;
    let mut acts = Vec::with_capacity(sizes.len());
    acts.push(x.to_vec());
    for l in 0..layers {
        let (wo, bo) = offsets(sizes, l);
        let (n_in, n_out) = (sizes[l], sizes[l + 1]);
        let input = &acts[l];
        let mut out = vec![T::default(); n_out];
        for (j, o) in out.iter_mut().enumerate() {
            let mut z = params[bo + j];
            for i in 0..n_in {
                z += params[wo + j * n_in + i] * input[i];
            }
            *o = if l + 1 < layers || output_tanh { z.tanh() } else { z };
        }
        acts.push(out);
    }
    Pass { acts }
}

impl<T: Scalar> Pass<T> {
    fn output(&self) -> &[T] {
        self.acts.last().map_or(&[], |v| v.as_slice())
    }

    /// Back-propagate `d_output`: add d/dparams to `grads` (when given) and return d/dinput.
    /// (The per-sample reference the batched passes are tested against.)
    #[cfg(test)]
    fn backward(&self, sizes: &[usize], output_tanh: bool, params: &[T], d_output: &[T], mut grads: Option<&mut [T]>) -> Vec<T> {
        let layers = sizes.len() - 1;
        let one = T::constant(1.0);
        let mut g: Vec<T> = d_output.to_vec();
        if output_tanh {
            for (gk, a) in g.iter_mut().zip(&self.acts[layers]) {
                *gk = *gk * (one - *a * *a);
            }
        }
        for l in (0..layers).rev() {
            let (wo, bo) = offsets(sizes, l);
            let (n_in, n_out) = (sizes[l], sizes[l + 1]);
            let mut g_in = vec![T::default(); n_in];
            for j in 0..n_out {
                let gj = g[j];
                if let Some(gr) = grads.as_deref_mut() {
                    gr[bo + j] += gj;
                    for i in 0..n_in {
                        gr[wo + j * n_in + i] += gj * self.acts[l][i];
                    }
                }
                for i in 0..n_in {
                    g_in[i] += gj * params[wo + j * n_in + i];
                }
            }
            if l > 0 {
                for (gi, a) in g_in.iter_mut().zip(&self.acts[l]) {
                    *gi = *gi * (one - *a * *a);
                }
            }
            g = g_in;
        }
        g
    }
}

/// A two-player game as the leader's update needs it.
pub trait StackelbergGame {
    /// ∇_θ1 J1 and ∇_θ2 J1: the leader's objective's gradients.
    fn leader_gradients(&self, theta1: &[f64], theta2: &[f64]) -> (Vec<f64>, Vec<f64>);
    /// ∇_θ2 C2: the follower's cost's gradient (the follower descends it).
    fn follower_gradient(&self, theta1: &[f64], theta2: &[f64]) -> Vec<f64>;
    /// For a direction `v` of θ2: (∇²_θ2 C2 · v, ∇_θ1θ2 C2 · v).
    fn follower_second_order(&self, theta1: &[f64], theta2: &[f64], v: &[f64]) -> (Vec<f64>, Vec<f64>);
}

/// What conjugate gradient reached.
#[derive(Debug, Clone, PartialEq)]
pub struct CgSolution {
    /// The solution x of A·x = b.
    pub x: Vec<f64>,
    /// Iterations run.
    pub iterations: usize,
    /// ‖b − A·x‖ / ‖b‖ at the end.
    pub relative_residual: f64,
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// Solve A·x = b for a symmetric positive-definite A given as the product `apply(v)` = A·v,
/// from x = 0, at most `iterations` steps or until the residual falls below `tolerance`·‖b‖.
pub fn conjugate_gradient(mut apply: impl FnMut(&[f64]) -> Vec<f64>, b: &[f64], iterations: usize, tolerance: f64) -> CgSolution {
    let n = b.len();
    let mut x = vec![0.0; n];
    let mut r = b.to_vec();
    let mut p = r.clone();
    let b_norm = dot(b, b).sqrt();
    if b_norm == 0.0 {
        return CgSolution { x, iterations: 0, relative_residual: 0.0 };
    }
    let mut rr = dot(&r, &r);
    let mut done = 0;
    for _ in 0..iterations {
        if rr.sqrt() <= tolerance * b_norm {
            break;
        }
        let ap = apply(&p);
        let pap = dot(&p, &ap);
        if !(pap > 0.0) {
            // Not positive definite along p (a too small λ on a non-convex follower): stop with
            // what has been reached rather than divide by it.
            break;
        }
        let alpha = rr / pap;
        for i in 0..n {
            x[i] += alpha * p[i];
            r[i] -= alpha * ap[i];
        }
        let rr_new = dot(&r, &r);
        let beta = rr_new / rr;
        for i in 0..n {
            p[i] = r[i] + beta * p[i];
        }
        rr = rr_new;
        done += 1;
    }
    CgSolution { x, iterations: done, relative_residual: rr.sqrt() / b_norm }
}

/// The leader's total derivative and its parts.
#[derive(Debug, Clone, PartialEq)]
pub struct TotalDerivative {
    /// ∇J: the leader's update direction (ascent).
    pub total: Vec<f64>,
    /// ∇_θ1 J1 alone (what simultaneous gradient play uses).
    pub direct: Vec<f64>,
    /// The anticipation term ∇_θ1θ2 C2 · (∇²_θ2 C2 + λI)⁻¹ · ∇_θ2 J1 (subtracted).
    pub correction: Vec<f64>,
    /// The conjugate-gradient solve of the inverse-Hessian-vector product.
    pub cg: CgSolution,
}

/// Eq. 5.4 with the implicit-map regularisation λ and `cg_iterations` of conjugate gradient.
pub fn leader_total_derivative(game: &impl StackelbergGame, theta1: &[f64], theta2: &[f64], lambda: f64, cg_iterations: usize) -> TotalDerivative {
    let (direct, g2) = game.leader_gradients(theta1, theta2);
    let cg = conjugate_gradient(
        |v| {
            let (hv, _) = game.follower_second_order(theta1, theta2, v);
            hv.iter().zip(v).map(|(h, x)| h + lambda * x).collect()
        },
        &g2,
        cg_iterations,
        1e-12,
    );
    let (_, correction) = game.follower_second_order(theta1, theta2, &cg.x);
    let total = direct.iter().zip(&correction).map(|(d, c)| d - c).collect();
    TotalDerivative { total, direct, correction, cg }
}

/// MADDPG's objective with a fixed centralised critic: J(θ1, θ2) = mean over `states` of
/// Q(s, μ_θ1(s), μ_θ2(s)), the critic's input being the state, then the leader's action, then
/// the follower's. Zero-sum as in the seed: the leader ascends J, the follower descends it
/// (C2 = J).
#[derive(Debug, Clone)]
pub struct CriticGame {
    /// Q_w: input state ⊕ a¹ ⊕ a², output one value.
    pub critic: Mlp,
    /// μ_θ1's shape (its parameters are the leader's θ1).
    pub leader: Mlp,
    /// μ_θ2's shape (θ2).
    pub follower: Mlp,
    /// The batch of states (from the replay buffer).
    pub states: Vec<Vec<f64>>,
}

impl CriticGame {
    /// J at (θ1, θ2).
    pub fn objective(&self, theta1: &[f64], theta2: &[f64]) -> f64 {
        let mut sum = 0.0;
        for s in &self.states {
            let a1 = forward(&self.leader.sizes, self.leader.output_tanh, theta1, s);
            let a2 = forward(&self.follower.sizes, self.follower.output_tanh, theta2, s);
            let x: Vec<f64> = s.iter().chain(a1.output()).chain(a2.output()).copied().collect();
            sum += forward(&self.critic.sizes, self.critic.output_tanh, &self.critic.params, &x).output()[0];
        }
        sum / self.states.len().max(1) as f64
    }

    /// (∇_θ1 J, ∇_θ2 J), in whatever `T` the parameters are given in.
    #[cfg(test)]
    fn gradients<T: Scalar>(&self, theta1: &[T], theta2: &[T]) -> (Vec<T>, Vec<T>) {
        let (l, f, c) = (&self.leader, &self.follower, &self.critic);
        let w: Vec<T> = c.params.iter().map(|&p| T::constant(p)).collect();
        let mut g1 = vec![T::default(); theta1.len()];
        let mut g2 = vec![T::default(); theta2.len()];
        let n = T::constant(1.0 / self.states.len().max(1) as f64);
        for s in &self.states {
            let st: Vec<T> = s.iter().map(|&x| T::constant(x)).collect();
            let p1 = forward(&l.sizes, l.output_tanh, theta1, &st);
            let p2 = forward(&f.sizes, f.output_tanh, theta2, &st);
            let x: Vec<T> = st.iter().chain(p1.output()).chain(p2.output()).copied().collect();
            let q = forward(&c.sizes, c.output_tanh, &w, &x);
            let d_in = q.backward(&c.sizes, c.output_tanh, &w, &[n], None);
            // The critic's input gradient: d/ds (unused), then d/da¹ and d/da².
            let (da1, da2) = d_in[st.len()..].split_at(l.output_len());
            p1.backward(&l.sizes, l.output_tanh, theta1, da1, Some(&mut g1));
            p2.backward(&f.sizes, f.output_tanh, theta2, da2, Some(&mut g2));
        }
        (g1, g2)
    }
}


/// A batch of dual numbers as two matrices (one sample per row): the values, and their
/// derivatives along one direction (none: zero).
struct DualBatch {
    re: DMatrix<f64>,
    du: Option<DMatrix<f64>>,
}

/// One network's forward pass over a batch, in dual arithmetic: its activations, kept for the
/// backward pass.
struct BatchPass {
    acts: Vec<DualBatch>,
}

/// Layer l's Wᵀ (in × out), read in place from [`Mlp`]'s row-major W (out × in).
fn weights_t<'a>(sizes: &[usize], params: &'a [f64], l: usize) -> DMatrixView<'a, f64> {
    let (wo, _) = offsets(sizes, l);
    DMatrixView::from_slice(&params[wo..wo + sizes[l] * sizes[l + 1]], sizes[l], sizes[l + 1])
}

fn add_bias(z: &mut DMatrix<f64>, b: &[f64]) {
    for (j, mut col) in z.column_iter_mut().enumerate() {
        col.add_scalar_mut(b[j]);
    }
}

/// s ⊙ (1 − a²) for the dual batches s and a (tanh's derivative, by the product rule).
fn times_tanh_derivative(g: &mut DualBatch, a: &DualBatch) {
    let one_minus = a.re.map(|x| 1.0 - x * x);
    if let Some(gdu) = g.du.as_mut() {
        gdu.component_mul_assign(&one_minus);
    }
    if let Some(adu) = &a.du {
        // d(1 − a²) = −2 a da
        let d = adu.component_mul(&a.re) * -2.0;
        let extra = g.re.component_mul(&d);
        match g.du.as_mut() {
            Some(gdu) => *gdu += extra,
            None => g.du = Some(extra),
        }
    }
    g.re.component_mul_assign(&one_minus);
}

/// The forward pass of a network of `sizes` with parameters `params` + ε·`direction` (none: no
/// direction) on the batch `x`, by matrix products (the batched twin of [`forward`]).
fn forward_batch(sizes: &[usize], output_tanh: bool, params: &[f64], direction: Option<&[f64]>, x: DualBatch) -> BatchPass {
    let layers = sizes.len() - 1;
    let mut acts = Vec::with_capacity(sizes.len());
    acts.push(x);
    for l in 0..layers {
        let (_, bo) = offsets(sizes, l);
        let n_out = sizes[l + 1];
        let input = &acts[l];
        let wt = weights_t(sizes, params, l);
        let mut re = &input.re * wt;
        add_bias(&mut re, &params[bo..bo + n_out]);
        let mut du = input.du.as_ref().map(|d| d * wt);
        if let Some(v) = direction {
            let mut dv = &input.re * weights_t(sizes, v, l);
            add_bias(&mut dv, &v[bo..bo + n_out]);
            du = Some(match du {
                Some(d) => d + dv,
                None => dv,
            });
        }
        if l + 1 < layers || output_tanh {
            re.apply(|z| *z = z.tanh());
            if let Some(d) = du.as_mut() {
                d.zip_apply(&re, |dz, a| *dz *= 1.0 - a * a);
            }
        }
        acts.push(DualBatch { re, du });
    }
    BatchPass { acts }
}

impl BatchPass {
    fn output(&self) -> &DualBatch {
        self.acts.last().expect("a pass has its input at least")
    }

    /// Back-propagate `g` (d/doutput, one row per sample): add d/dparams summed over the batch
    /// to `grads` (values, and derivatives along the direction) when given, and return d/dinput.
    fn backward(&self, sizes: &[usize], output_tanh: bool, params: &[f64], direction: Option<&[f64]>, mut g: DualBatch, mut grads: Option<(&mut [f64], &mut [f64])>) -> DualBatch {
        let layers = sizes.len() - 1;
        if output_tanh {
            times_tanh_derivative(&mut g, &self.acts[layers]);
        }
        for l in (0..layers).rev() {
            let (wo, bo) = offsets(sizes, l);
            let (n_in, n_out) = (sizes[l], sizes[l + 1]);
            let a = &self.acts[l];
            if let Some((gre, gdu)) = grads.as_mut() {
                // dWᵀ = Aᵀ·G, laid out as Wᵀ column-major, i.e. W row-major. By `gemm` on an
                // explicit transpose: nalgebra's `gemm_tr` takes dot products element by element
                // and was 38 % of an ST-MADDPG run, where `gemm` goes to matrixmultiply's kernels.
                let a_t = a.re.transpose();
                DMatrixViewMut::from_slice(&mut gre[wo..wo + n_in * n_out], n_in, n_out).gemm(1.0, &a_t, &g.re, 1.0);
                for (j, col) in g.re.column_iter().enumerate() {
                    gre[bo + j] += col.sum();
                }
                let mut dw = DMatrixViewMut::from_slice(&mut gdu[wo..wo + n_in * n_out], n_in, n_out);
                if let Some(adu) = &a.du {
                    dw.gemm(1.0, &adu.transpose(), &g.re, 1.0);
                }
                if let Some(g_du) = &g.du {
                    dw.gemm(1.0, &a_t, g_du, 1.0);
                    for (j, col) in g_du.column_iter().enumerate() {
                        gdu[bo + j] += col.sum();
                    }
                }
            }
            let w = weights_t(sizes, params, l);
            let re = &g.re * w.transpose();
            let mut du = g.du.as_ref().map(|d| d * w.transpose());
            if let Some(v) = direction {
                let dv = &g.re * weights_t(sizes, v, l).transpose();
                du = Some(match du {
                    Some(d) => d + dv,
                    None => dv,
                });
            }
            let mut g_in = DualBatch { re, du };
            if l > 0 {
                times_tanh_derivative(&mut g_in, &self.acts[l]);
            }
            g = g_in;
        }
        g
    }
}

impl CriticGame {
    /// (∇_θ1 J, ∇_θ2 J) and their derivatives along (`v1`, `v2`) (none: zero), by batched dual
    /// passes: what [`CriticGame::gradients`] computes sample by sample, with matrix products.
    /// (Profiled on ST-MADDPG in the game, the per-sample passes were 94 % of the run: 1.6 s per
    /// update at a batch of 1024.)
    #[allow(clippy::type_complexity)]
    fn gradients_batched(&self, theta1: &[f64], theta2: &[f64], v1: Option<&[f64]>, v2: Option<&[f64]>) -> ((Vec<f64>, Vec<f64>), (Vec<f64>, Vec<f64>)) {
        let (l, f, c) = (&self.leader, &self.follower, &self.critic);
        let n = self.states.len().max(1);
        let width = self.states.first().map_or(0, Vec::len);
        let s = DMatrix::from_fn(self.states.len(), width, |i, j| self.states[i][j]);
        let p1 = forward_batch(&l.sizes, l.output_tanh, theta1, v1, DualBatch { re: s.clone(), du: None });
        let p2 = forward_batch(&f.sizes, f.output_tanh, theta2, v2, DualBatch { re: s.clone(), du: None });
        let (a1, a2) = (p1.output(), p2.output());
        let rows = s.nrows();
        let (n1, n2) = (a1.re.ncols(), a2.re.ncols());
        let x = hstack(&[&s, &a1.re, &a2.re]);
        let x_du = (a1.du.is_some() || a2.du.is_some()).then(|| {
            let zero = |w: usize| DMatrix::zeros(rows, w);
            let (d1, d2) = (a1.du.clone().unwrap_or_else(|| zero(n1)), a2.du.clone().unwrap_or_else(|| zero(n2)));
            hstack(&[&zero(width), &d1, &d2])
        });
        let q = forward_batch(&c.sizes, c.output_tanh, &c.params, None, DualBatch { re: x, du: x_du });
        let d_in = q.backward(&c.sizes, c.output_tanh, &c.params, None, DualBatch { re: DMatrix::from_element(rows, 1, 1.0 / n as f64), du: None }, None);
        let split = |m: &DMatrix<f64>, at: usize, w: usize| m.columns(at, w).into_owned();
        let da1 = DualBatch { re: split(&d_in.re, width, n1), du: d_in.du.as_ref().map(|d| split(d, width, n1)) };
        let da2 = DualBatch { re: split(&d_in.re, width + n1, n2), du: d_in.du.as_ref().map(|d| split(d, width + n1, n2)) };
        let (mut g1, mut g1_du) = (vec![0.0; theta1.len()], vec![0.0; theta1.len()]);
        let (mut g2, mut g2_du) = (vec![0.0; theta2.len()], vec![0.0; theta2.len()]);
        p1.backward(&l.sizes, l.output_tanh, theta1, v1, da1, Some((&mut g1, &mut g1_du)));
        p2.backward(&f.sizes, f.output_tanh, theta2, v2, da2, Some((&mut g2, &mut g2_du)));
        ((g1, g1_du), (g2, g2_du))
    }
}

impl StackelbergGame for CriticGame {
    fn leader_gradients(&self, theta1: &[f64], theta2: &[f64]) -> (Vec<f64>, Vec<f64>) {
        let ((g1, _), (g2, _)) = self.gradients_batched(theta1, theta2, None, None);
        (g1, g2)
    }

    fn follower_gradient(&self, theta1: &[f64], theta2: &[f64]) -> Vec<f64> {
        self.leader_gradients(theta1, theta2).1
    }

    fn follower_second_order(&self, theta1: &[f64], theta2: &[f64], v: &[f64]) -> (Vec<f64>, Vec<f64>) {
        let ((_, g1_du), (_, g2_du)) = self.gradients_batched(theta1, theta2, None, Some(v));
        (g2_du, g1_du)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    #[test]
    fn the_generic_pass_is_the_network_s_own() {
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        for output_tanh in [true, false] {
            let net = Mlp::new(&[4, 6, 3], output_tanh, 1.0, &mut rng);
            let x = [0.2, -0.4, 0.9, 0.1];
            let ours = forward(&net.sizes, net.output_tanh, &net.params, &x);
            assert_eq!(ours.output(), net.evaluate(&x).as_slice());
            // And the parameter gradient equals Mlp::backward's.
            let d = [0.3, -1.0, 0.5];
            let mut mine = vec![0.0; net.params.len()];
            ours.backward(&net.sizes, net.output_tanh, &net.params, &d, Some(&mut mine));
            let mut cache = net.cache();
            net.forward(&x, &mut cache);
            let mut theirs = vec![0.0; net.params.len()];
            net.backward(&mut cache, &d, &mut theirs);
            for (a, b) in mine.iter().zip(&theirs) {
                assert!((a - b).abs() < 1e-14, "{a} vs {b}");
            }
        }
    }

    #[test]
    fn the_batched_passes_equal_the_per_sample_passes() {
        let mut rng = ChaCha8Rng::seed_from_u64(17);
        let leader = Mlp::new(&[4, 6, 5, 3], true, 1.0, &mut rng);
        let follower = Mlp::new(&[4, 7, 2], true, 1.0, &mut rng);
        let critic = Mlp::new(&[9, 8, 6, 1], false, 1.0, &mut rng);
        let states = (0..11).map(|_| (0..4).map(|_| rng.random_range(-1.0..1.0)).collect()).collect();
        let (t1, t2) = (leader.params.clone(), follower.params.clone());
        let game = CriticGame { critic, leader, follower, states };
        let v1: Vec<f64> = (0..t1.len()).map(|_| rng.random_range(-1.0..1.0)).collect();
        let v2: Vec<f64> = (0..t2.len()).map(|_| rng.random_range(-1.0..1.0)).collect();
        let d1: Vec<Dual> = t1.iter().zip(&v1).map(|(&re, &du)| Dual { re, du }).collect();
        let d2: Vec<Dual> = t2.iter().zip(&v2).map(|(&re, &du)| Dual { re, du }).collect();
        let (e1, e2) = game.gradients(&d1, &d2);
        let ((g1, g1_du), (g2, g2_du)) = game.gradients_batched(&t1, &t2, Some(&v1), Some(&v2));
        let same = |a: &[f64], b: Vec<f64>, what: &str| {
            for (i, (x, y)) in a.iter().zip(&b).enumerate() {
                assert!((x - y).abs() < 1e-12 * (1.0 + y.abs()), "{what}[{i}]: batched {x}, per sample {y}");
            }
        };
        same(&g1, e1.iter().map(|d| d.re).collect(), "∇θ1");
        same(&g1_du, e1.iter().map(|d| d.du).collect(), "∇θ1 along v");
        same(&g2, e2.iter().map(|d| d.re).collect(), "∇θ2");
        same(&g2_du, e2.iter().map(|d| d.du).collect(), "∇θ2 along v");
        // Without directions the derivatives are zero and the values the same.
        let ((h1, h1_du), (h2, _)) = game.gradients_batched(&t1, &t2, None, None);
        same(&h1, e1.iter().map(|d| d.re).collect(), "∇θ1, no direction");
        same(&h2, e2.iter().map(|d| d.re).collect(), "∇θ2, no direction");
        assert!(h1_du.iter().all(|&x| x == 0.0));
    }

    #[test]
    fn conjugate_gradient_solves_a_symmetric_positive_definite_system() {
        let a = nalgebra::DMatrix::from_row_slice(3, 3, &[4.0, 1.0, 0.5, 1.0, 3.0, 0.2, 0.5, 0.2, 2.0]);
        let b = [1.0, -2.0, 0.5];
        let cg = conjugate_gradient(|v| (&a * nalgebra::DVector::from_column_slice(v)).iter().copied().collect(), &b, 10, 1e-14);
        let exact = a.clone().cholesky().unwrap().solve(&nalgebra::DVector::from_column_slice(&b));
        assert!(cg.iterations <= 3, "exact in n steps: {}", cg.iterations);
        for (x, e) in cg.x.iter().zip(exact.iter()) {
            assert!((x - e).abs() < 1e-12);
        }
    }
}
