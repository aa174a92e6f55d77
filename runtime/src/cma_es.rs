//! CMA-ES, the covariance matrix adaptation evolution strategy (Hansen 2016, "The CMA Evolution
//! Strategy: A Tutorial", arXiv:1604.00772; the defaults of its table 1, with rank-one and
//! rank-μ updates and cumulative step-size adaptation), as an ask/tell loop.
//!
//! Why our own: the one CMA-ES crate (`cmaes` 0.2.2, its last release) pins nalgebra 0.33 and
//! rand 0.8. Adding it unified features across the graph and recompiled rerun, parry and both
//! nalgebras from scratch (seen here: 23 crates rebuilt before it was stopped), for about 150
//! lines of linear algebra that nalgebra 0.35's symmetric eigendecomposition already gives us.
//! The test below checks it against functions whose minimum is known.

use nalgebra::{DMatrix, DVector, SymmetricEigen};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};

/// One CMA-ES search (minimisation), seeded.
#[derive(Debug, Clone)]
pub struct CmaEs {
    n: usize,
    lambda: usize,
    weights: Vec<f64>,
    mu_eff: f64,
    c_sigma: f64,
    d_sigma: f64,
    c_c: f64,
    c_1: f64,
    c_mu: f64,
    chi_n: f64,
    mean: DVector<f64>,
    sigma: f64,
    c: DMatrix<f64>,
    b: DMatrix<f64>,
    d: DVector<f64>,
    p_sigma: DVector<f64>,
    p_c: DVector<f64>,
    generation: u32,
    rng: ChaCha8Rng,
    /// The last generation's steps y = (x − mean) / σ, in the order asked.
    steps: Vec<DVector<f64>>,
}

impl CmaEs {
    /// A search from `mean` with step size `sigma`, `lambda` candidates a generation (at least
    /// 2), seeded with `seed`.
    pub fn new(mean: &[f64], sigma: f64, lambda: usize, seed: u64) -> Self {
        let n = mean.len().max(1);
        let lambda = lambda.max(2);
        let mu = lambda / 2;
        let raw: Vec<f64> = (0..mu).map(|i| ((mu as f64) + 0.5).ln() - ((i + 1) as f64).ln()).collect();
        let sum: f64 = raw.iter().sum();
        let weights: Vec<f64> = raw.iter().map(|w| w / sum).collect();
        let mu_eff = 1.0 / weights.iter().map(|w| w * w).sum::<f64>();
        let nf = n as f64;
        let c_sigma = (mu_eff + 2.0) / (nf + mu_eff + 5.0);
        let d_sigma = 1.0 + 2.0 * (((mu_eff - 1.0) / (nf + 1.0)).sqrt() - 1.0).max(0.0) + c_sigma;
        let c_c = (4.0 + mu_eff / nf) / (nf + 4.0 + 2.0 * mu_eff / nf);
        let c_1 = 2.0 / ((nf + 1.3).powi(2) + mu_eff);
        let c_mu = (1.0 - c_1).min(2.0 * (mu_eff - 2.0 + 1.0 / mu_eff) / ((nf + 2.0).powi(2) + mu_eff));
        let chi_n = nf.sqrt() * (1.0 - 1.0 / (4.0 * nf) + 1.0 / (21.0 * nf * nf));
        Self {
            n,
            lambda,
            weights,
            mu_eff,
            c_sigma,
            d_sigma,
            c_c,
            c_1,
            c_mu,
            chi_n,
            mean: DVector::from_column_slice(mean),
            sigma,
            c: DMatrix::identity(n, n),
            b: DMatrix::identity(n, n),
            d: DVector::from_element(n, 1.0),
            p_sigma: DVector::zeros(n),
            p_c: DVector::zeros(n),
            generation: 0,
            rng: ChaCha8Rng::seed_from_u64(seed),
            steps: Vec::new(),
        }
    }

    /// Candidates per generation.
    pub fn lambda(&self) -> usize {
        self.lambda
    }

    /// Generations told so far.
    pub fn generation(&self) -> u32 {
        self.generation
    }

    /// The distribution's mean.
    pub fn mean(&self) -> Vec<f64> {
        self.mean.iter().copied().collect()
    }

    /// The step size.
    pub fn sigma(&self) -> f64 {
        self.sigma
    }

    /// This generation's candidates: x = mean + σ·B·D·z, z standard normal.
    pub fn ask(&mut self) -> Vec<Vec<f64>> {
        self.steps.clear();
        let mut out = Vec::with_capacity(self.lambda);
        for _ in 0..self.lambda {
            let z = DVector::from_fn(self.n, |_, _| StandardNormal.sample(&mut self.rng));
            let y = &self.b * self.d.component_mul(&z);
            out.push((&self.mean + &y * self.sigma).iter().copied().collect());
            self.steps.push(y);
        }
        out
    }

    /// Learn from the values (lower is better) of the candidates [`Self::ask`] gave, in its
    /// order.
    pub fn tell(&mut self, values: &[f64]) {
        assert_eq!(values.len(), self.steps.len(), "one value per candidate asked");
        let mut order: Vec<usize> = (0..values.len()).collect();
        order.sort_by(|&a, &b| values[a].total_cmp(&values[b]));
        let mut y_w = DVector::zeros(self.n);
        for (w, &k) in self.weights.iter().zip(&order) {
            y_w += &self.steps[k] * *w;
        }
        self.mean += &y_w * self.sigma;
        // C^(-1/2) y_w = B D^-1 Bᵀ y_w.
        let inv_sqrt = &self.b * (self.b.transpose() * &y_w).component_div(&self.d);
        self.p_sigma = &self.p_sigma * (1.0 - self.c_sigma) + inv_sqrt * (self.c_sigma * (2.0 - self.c_sigma) * self.mu_eff).sqrt();
        let g = f64::from(self.generation + 1);
        let norm = self.p_sigma.norm() / (1.0 - (1.0 - self.c_sigma).powf(2.0 * g)).sqrt();
        let h_sigma = if norm < (1.4 + 2.0 / (self.n as f64 + 1.0)) * self.chi_n { 1.0 } else { 0.0 };
        self.p_c = &self.p_c * (1.0 - self.c_c) + &y_w * (h_sigma * (self.c_c * (2.0 - self.c_c) * self.mu_eff).sqrt());
        let mut rank_mu = DMatrix::zeros(self.n, self.n);
        for (w, &k) in self.weights.iter().zip(&order) {
            let y = &self.steps[k];
            rank_mu += (y * y.transpose()) * *w;
        }
        let keep = 1.0 - self.c_1 - self.c_mu + (1.0 - h_sigma) * self.c_1 * self.c_c * (2.0 - self.c_c);
        self.c = &self.c * keep + (&self.p_c * self.p_c.transpose()) * self.c_1 + rank_mu * self.c_mu;
        self.sigma *= ((self.c_sigma / self.d_sigma) * (self.p_sigma.norm() / self.chi_n - 1.0)).exp();
        // Keep C symmetric against rounding, then B and D from its eigendecomposition.
        self.c = (&self.c + self.c.transpose()) * 0.5;
        let eigen = SymmetricEigen::new(self.c.clone());
        self.b = eigen.eigenvectors;
        self.d = eigen.eigenvalues.map(|v| v.max(1e-20).sqrt());
        self.generation += 1;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn run(f: impl Fn(&[f64]) -> f64, start: &[f64], sigma: f64, generations: u32, seed: u64) -> (Vec<f64>, f64) {
        let mut es = CmaEs::new(start, sigma, 4 + (3.0 * (start.len() as f64).ln()) as usize, seed);
        let mut best = (start.to_vec(), f(start));
        for _ in 0..generations {
            let xs = es.ask();
            let values: Vec<f64> = xs.iter().map(|x| f(x)).collect();
            for (x, v) in xs.iter().zip(&values) {
                if *v < best.1 {
                    best = (x.clone(), *v);
                }
            }
            es.tell(&values);
        }
        best
    }

    #[test]
    fn it_finds_the_minimum_of_an_ill_conditioned_rotated_ellipsoid() {
        // f(x) = Σ 10^(6 i/(n-1)) (Qx)_i², with Q a fixed rotation of the plane of x0 and x1 and
        // the minimum shifted to (1, 2, …): condition number 10^6, which only an adapted
        // covariance solves in a few hundred generations.
        let n = 6;
        let f = |x: &[f64]| {
            let s: Vec<f64> = x.iter().enumerate().map(|(i, v)| v - (i + 1) as f64).collect();
            let (c, sn) = (0.6f64, 0.8f64);
            let q = [c * s[0] - sn * s[1], sn * s[0] + c * s[1]];
            (0..n).map(|i| {
                let v = if i < 2 { q[i] } else { s[i] };
                10f64.powf(6.0 * i as f64 / (n - 1) as f64) * v * v
            }).sum()
        };
        let (x, v) = run(f, &[0.0; 6], 1.0, 600, 3);
        assert!(v < 1e-10, "f = {v} at {x:?}");
        for (i, xi) in x.iter().enumerate() {
            assert!((xi - (i + 1) as f64).abs() < 1e-3, "{x:?}");
        }
    }

    #[test]
    fn it_solves_rosenbrock_and_is_deterministic_by_seed() {
        let rosen = |x: &[f64]| (0..x.len() - 1).map(|i| 100.0 * (x[i + 1] - x[i] * x[i]).powi(2) + (1.0 - x[i]).powi(2)).sum::<f64>();
        let (x, v) = run(rosen, &[-1.0, 1.0, -1.0, 1.0], 0.5, 800, 11);
        assert!(v < 1e-8, "f = {v} at {x:?}");
        assert_eq!(run(rosen, &[-1.0, 1.0, -1.0, 1.0], 0.5, 30, 5), run(rosen, &[-1.0, 1.0, -1.0, 1.0], 0.5, 30, 5));
        assert_ne!(run(rosen, &[-1.0, 1.0, -1.0, 1.0], 0.5, 30, 5), run(rosen, &[-1.0, 1.0, -1.0, 1.0], 0.5, 30, 6));
    }
}
