//! A small fully connected network with tanh hidden layers, its forward pass and its gradient.
//!
//! Written here rather than taken from a deep-learning crate: the networks are a few thousand
//! parameters (25 → 64 → 64 → 6), trained on the CPU one sample at a time between rollouts, and
//! the one operation needed beyond the forward pass is the gradient of a scalar loss. A
//! framework (candle, burn, tch) would add minutes of build and hundreds of crates for ~100
//! lines of arithmetic; the gradient is checked against finite differences in the tests.
//!
//! Layout of `params`: for each layer l, its weights W_l (out × in, row-major), then its bias
//! b_l (out). Layer l computes y = W_l x + b_l, then tanh for every hidden layer and, when
//! `output_tanh`, for the last one.

use nalgebra::{DMatrix, DMatrixView, DMatrixViewMut};
use rand::Rng;
use rand_distr::{Distribution, StandardNormal};
use serde::{Deserialize, Serialize};

/// The network.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Mlp {
    /// Widths, input first: [25, 64, 64, 6].
    pub sizes: Vec<usize>,
    /// Every weight and bias, in the layout above.
    pub params: Vec<f64>,
    /// Whether the output layer is squashed by tanh (policies) or left linear (value functions).
    pub output_tanh: bool,
}

/// The activations of one forward pass, kept for the backward pass (reused between samples).
#[derive(Debug, Clone, Default)]
pub struct Cache {
    /// acts[0] is the input, acts[l + 1] the output of layer l (after its activation).
    acts: Vec<Vec<f64>>,
    grad: Vec<Vec<f64>>,
}

impl Mlp {
    /// A network of `sizes`, weights drawn N(0, 1/fan_in) (tanh's usual scale), zero biases,
    /// and the last layer's weights multiplied by `output_scale` (small for a policy, so that
    /// it starts near the zero action).
    pub fn new(sizes: &[usize], output_tanh: bool, output_scale: f64, rng: &mut impl Rng) -> Self {
        assert!(sizes.len() >= 2, "a network needs an input and an output width");
        let mut params = Vec::new();
        let layers = sizes.len() - 1;
        for l in 0..layers {
            let (n_in, n_out) = (sizes[l], sizes[l + 1]);
            let scale = (1.0 / n_in as f64).sqrt() * if l + 1 == layers { output_scale } else { 1.0 };
            for _ in 0..n_in * n_out {
                let z: f64 = StandardNormal.sample(rng);
                params.push(z * scale);
            }
            params.extend(std::iter::repeat_n(0.0, n_out));
        }
        Self { sizes: sizes.to_vec(), params, output_tanh }
    }

    /// Input width.
    pub fn input_len(&self) -> usize {
        self.sizes[0]
    }

    /// Output width.
    pub fn output_len(&self) -> usize {
        *self.sizes.last().expect("sizes has at least two entries")
    }

    /// Number of layers (affine maps).
    pub fn layers(&self) -> usize {
        self.sizes.len() - 1
    }

    /// (offset of W_l, offset of b_l) in `params`.
    fn offsets(&self, l: usize) -> (usize, usize) {
        let mut o = 0;
        for k in 0..l {
            o += self.sizes[k] * self.sizes[k + 1] + self.sizes[k + 1];
        }
        (o, o + self.sizes[l] * self.sizes[l + 1])
    }

    /// Layer l's weights (out × in, row-major) and bias.
    pub fn layer(&self, l: usize) -> (&[f64], &[f64]) {
        let (w, b) = self.offsets(l);
        let n_out = self.sizes[l + 1];
        (&self.params[w..b], &self.params[b..b + n_out])
    }

    /// A cache shaped for this network.
    pub fn cache(&self) -> Cache {
        Cache { acts: self.sizes.iter().map(|&n| vec![0.0; n]).collect(), grad: self.sizes.iter().map(|&n| vec![0.0; n]).collect() }
    }

    /// The output for `x`, keeping the activations in `cache`.
    pub fn forward<'c>(&self, x: &[f64], cache: &'c mut Cache) -> &'c [f64] {
        assert_eq!(x.len(), self.input_len(), "input width");
        if cache.acts.len() != self.sizes.len() {
            *cache = self.cache();
        }
        cache.acts[0].copy_from_slice(x);
        let last = self.layers() - 1;
        for l in 0..self.layers() {
            let (w, b) = self.layer(l);
            let (n_in, n_out) = (self.sizes[l], self.sizes[l + 1]);
            let (before, after) = cache.acts.split_at_mut(l + 1);
            let input = &before[l];
            let out = &mut after[0];
            for j in 0..n_out {
                let row = &w[j * n_in..(j + 1) * n_in];
                let z = b[j] + row.iter().zip(input).map(|(a, b)| a * b).sum::<f64>();
                out[j] = if l < last || self.output_tanh { z.tanh() } else { z };
            }
        }
        &cache.acts[self.layers()]
    }

    /// The output for `x` (no cache kept).
    pub fn evaluate(&self, x: &[f64]) -> Vec<f64> {
        let mut cache = self.cache();
        self.forward(x, &mut cache).to_vec()
    }

    /// Add d(loss)/d(params) to `grads`, given d(loss)/d(output) of the forward pass in `cache`.
    pub fn backward(&self, cache: &mut Cache, d_output: &[f64], grads: &mut [f64]) {
        assert_eq!(grads.len(), self.params.len(), "gradient length");
        let layers = self.layers();
        let Cache { acts, grad } = cache;
        grad[layers].copy_from_slice(d_output);
        if self.output_tanh {
            for (g, a) in grad[layers].iter_mut().zip(&acts[layers]) {
                *g *= 1.0 - a * a;
            }
        }
        for l in (0..layers).rev() {
            let (wo, bo) = self.offsets(l);
            let (n_in, n_out) = (self.sizes[l], self.sizes[l + 1]);
            let (lower, upper) = grad.split_at_mut(l + 1);
            let g_out = &upper[0];
            let g_in = &mut lower[l];
            g_in.fill(0.0);
            for j in 0..n_out {
                let gj = g_out[j];
                if gj == 0.0 {
                    continue;
                }
                grads[bo + j] += gj;
                let row = wo + j * n_in;
                for i in 0..n_in {
                    grads[row + i] += gj * acts[l][i];
                    g_in[i] += gj * self.params[row + i];
                }
            }
            if l > 0 {
                for (g, a) in g_in.iter_mut().zip(&acts[l]) {
                    *g *= 1.0 - a * a;
                }
            }
        }
    }
}

/// The matrices side by side (every one with the rows of the first).
pub(crate) fn hstack(parts: &[&DMatrix<f64>]) -> DMatrix<f64> {
    let rows = parts[0].nrows();
    let cols = parts.iter().map(|p| p.ncols()).sum();
    let mut m = DMatrix::zeros(rows, cols);
    let mut c = 0;
    for p in parts {
        m.view_mut((0, c), (rows, p.ncols())).copy_from(*p);
        c += p.ncols();
    }
    m
}

/// The activations of a forward pass over a batch (one row per sample), for the backward pass.
#[derive(Debug, Clone, Default)]
pub struct BatchCache {
    /// acts[0] is the input batch, acts[l + 1] the output of layer l (after its activation).
    acts: Vec<DMatrix<f64>>,
}

impl Mlp {
    /// Layer l's weights as the (in × out) matrix Wᵀ, read in place: `params` holds W row-major
    /// (out × in), which is Wᵀ column-major, nalgebra's layout.
    fn weights_t(&self, l: usize) -> DMatrixView<'_, f64> {
        let (wo, _) = self.offsets(l);
        DMatrixView::from_slice(&self.params[wo..wo + self.sizes[l] * self.sizes[l + 1]], self.sizes[l], self.sizes[l + 1])
    }

    /// The outputs for a batch of inputs (`x`: one sample per row), by matrix products: what
    /// PPO's minibatches use (the per-sample [`Mlp::forward`] serves the rollouts).
    pub fn forward_batch<'c>(&self, x: DMatrix<f64>, cache: &'c mut BatchCache) -> &'c DMatrix<f64> {
        assert_eq!(x.ncols(), self.input_len(), "input width");
        cache.acts.clear();
        cache.acts.push(x);
        let last = self.layers() - 1;
        for l in 0..self.layers() {
            let (_, bo) = self.offsets(l);
            let mut z = &cache.acts[l] * self.weights_t(l);
            let b = &self.params[bo..bo + self.sizes[l + 1]];
            for (j, mut col) in z.column_iter_mut().enumerate() {
                let squash = l < last || self.output_tanh;
                col.apply(|v| {
                    *v += b[j];
                    if squash {
                        *v = v.tanh();
                    }
                });
            }
            cache.acts.push(z);
        }
        &cache.acts[self.layers()]
    }

    /// Accumulate into `grads` the gradient of Σ over the batch of a scalar loss whose
    /// derivative with respect to the batch's outputs is `d_output` (one row per sample), after
    /// [`Mlp::forward_batch`] on the same batch. Equal to the sum of the per-sample
    /// [`Mlp::backward`] (a test checks it).
    pub fn backward_batch(&self, cache: &BatchCache, d_output: DMatrix<f64>, grads: &mut [f64]) {
        assert_eq!(grads.len(), self.params.len(), "gradient length");
        let layers = self.layers();
        let mut g = d_output;
        if self.output_tanh {
            g.zip_apply(&cache.acts[layers], |d, a| *d *= 1.0 - a * a);
        }
        for l in (0..layers).rev() {
            let (wo, bo) = self.offsets(l);
            let (n_in, n_out) = (self.sizes[l], self.sizes[l + 1]);
            // dWᵀ = Aₗᵀ · dZ, laid out as Wᵀ column-major, i.e. W row-major.
            let mut dw = DMatrixViewMut::from_slice(&mut grads[wo..wo + n_in * n_out], n_in, n_out);
            dw.gemm_tr(1.0, &cache.acts[l], &g, 1.0);
            for (j, col) in g.column_iter().enumerate() {
                grads[bo + j] += col.sum();
            }
            if l > 0 {
                let mut below = &g * self.weights_t(l).transpose();
                below.zip_apply(&cache.acts[l], |d, a| *d *= 1.0 - a * a);
                g = below;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    #[test]
    fn the_batch_passes_equal_the_per_sample_passes() {
        let mut rng = ChaCha8Rng::seed_from_u64(11);
        for output_tanh in [true, false] {
            let net = Mlp::new(&[5, 7, 4, 3], output_tanh, 1.0, &mut rng);
            let n = 9;
            let x = DMatrix::from_fn(n, 5, |i, j| ((i * 5 + j) as f64 * 0.37).sin());
            let d = DMatrix::from_fn(n, 3, |i, j| ((i * 3 + j) as f64 * 0.71).cos());
            let mut bc = BatchCache::default();
            let out = net.forward_batch(x.clone(), &mut bc).clone();
            let mut batch_grads = vec![0.0; net.params.len()];
            net.backward_batch(&bc, d.clone(), &mut batch_grads);
            let mut sample_grads = vec![0.0; net.params.len()];
            let mut cache = net.cache();
            for i in 0..n {
                let xi: Vec<f64> = x.row(i).iter().copied().collect();
                let o = net.forward(&xi, &mut cache).to_vec();
                for k in 0..3 {
                    assert!((o[k] - out[(i, k)]).abs() < 1e-12);
                }
                let di: Vec<f64> = d.row(i).iter().copied().collect();
                net.backward(&mut cache, &di, &mut sample_grads);
            }
            for (a, b) in batch_grads.iter().zip(&sample_grads) {
                assert!((a - b).abs() < 1e-10 * (1.0 + b.abs()), "batch {a} vs per sample {b}");
            }
        }
    }


    /// The analytic gradient of a scalar function of the output matches central differences.
    #[test]
    fn gradient_matches_finite_differences() {
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        for output_tanh in [true, false] {
            let net = Mlp::new(&[5, 7, 4, 3], output_tanh, 1.0, &mut rng);
            let x = [0.3, -0.7, 0.1, 0.9, -0.2];
            let weights = [0.5, -1.3, 2.0];
            // loss = Σ w_k out_k²
            let loss = |n: &Mlp| n.evaluate(&x).iter().zip(&weights).map(|(o, w)| w * o * o).sum::<f64>();
            let mut cache = net.cache();
            let out = net.forward(&x, &mut cache).to_vec();
            let d_out: Vec<f64> = out.iter().zip(&weights).map(|(o, w)| 2.0 * w * o).collect();
            let mut grads = vec![0.0; net.params.len()];
            net.backward(&mut cache, &d_out, &mut grads);
            let h = 1e-6;
            for i in 0..net.params.len() {
                let mut plus = net.clone();
                plus.params[i] += h;
                let mut minus = net.clone();
                minus.params[i] -= h;
                let numeric = (loss(&plus) - loss(&minus)) / (2.0 * h);
                assert!((numeric - grads[i]).abs() < 1e-6 * (1.0 + numeric.abs()), "param {i}: analytic {} numeric {numeric}", grads[i]);
            }
        }
    }

    #[test]
    fn layout_is_row_major_out_by_in() {
        let mut net = Mlp::new(&[2, 3], false, 1.0, &mut ChaCha8Rng::seed_from_u64(1));
        net.params = vec![1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 0.5, -0.5, 1.0];
        // y_j = Σ_i W[j, i] x_i + b_j
        assert_eq!(net.evaluate(&[1.0, 10.0]), vec![21.5, 42.5, 66.0]);
    }
}
