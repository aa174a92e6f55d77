//! ST-MADDPG's leader update (seed eq. 5.4): every product of MADDPG's objective against finite
//! differences, conjugate gradient against a dense solve, and a two-player quadratic game in
//! which the leader's total derivative reaches the Stackelberg point where simultaneous
//! gradient play reaches Nash.

use fencing_training::stackelberg::{conjugate_gradient, leader_total_derivative, CriticGame, StackelbergGame};
use fencing_training::Mlp;
use nalgebra::{DMatrix, DVector};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// A small MADDPG objective: a 3-d state, 2-d actions, a 7 → 8 → 1 critic.
fn small_game(seed: u64) -> (CriticGame, Vec<f64>, Vec<f64>) {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let leader = Mlp::new(&[3, 4, 2], true, 1.0, &mut rng);
    let follower = Mlp::new(&[3, 5, 2], true, 1.0, &mut rng);
    let critic = Mlp::new(&[7, 8, 1], false, 1.0, &mut rng);
    let states = (0..6).map(|_| (0..3).map(|_| rng.random_range(-1.0..1.0)).collect()).collect();
    let (t1, t2) = (leader.params.clone(), follower.params.clone());
    (CriticGame { critic, leader, follower, states }, t1, t2)
}

fn direction(n: usize, seed: u64) -> Vec<f64> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    (0..n).map(|_| rng.random_range(-1.0..1.0)).collect()
}

fn along(x: &[f64], v: &[f64], h: f64) -> Vec<f64> {
    x.iter().zip(v).map(|(a, b)| a + h * b).collect()
}

fn close(a: &[f64], b: &[f64], tol: f64, what: &str) {
    let scale = b.iter().map(|x| x.abs()).fold(1e-3, f64::max);
    for (i, (x, y)) in a.iter().zip(b).enumerate() {
        assert!((x - y).abs() <= tol * scale, "{what}[{i}]: {x} vs {y} (scale {scale})");
    }
}

#[test]
fn the_gradients_match_finite_differences_of_the_objective() {
    let (game, t1, t2) = small_game(1);
    let (g1, g2) = game.leader_gradients(&t1, &t2);
    let h = 1e-6;
    for i in 0..t1.len() {
        let mut p = t1.clone();
        p[i] += h;
        let mut m = t1.clone();
        m[i] -= h;
        let fd = (game.objective(&p, &t2) - game.objective(&m, &t2)) / (2.0 * h);
        assert!((fd - g1[i]).abs() < 1e-8, "θ1[{i}]: {} vs {fd}", g1[i]);
    }
    for i in 0..t2.len() {
        let mut p = t2.clone();
        p[i] += h;
        let mut m = t2.clone();
        m[i] -= h;
        let fd = (game.objective(&t1, &p) - game.objective(&t1, &m)) / (2.0 * h);
        assert!((fd - g2[i]).abs() < 1e-8, "θ2[{i}]: {} vs {fd}", g2[i]);
    }
    assert_eq!(game.follower_gradient(&t1, &t2), g2);
}

#[test]
fn the_hessian_and_mixed_products_match_finite_differences_of_the_gradients() {
    for seed in 1..4 {
        let (game, t1, t2) = small_game(seed);
        let v = direction(t2.len(), 10 + seed);
        let (hv, cross) = game.follower_second_order(&t1, &t2, &v);
        // Central differences of the gradients along v, θ2 moved.
        let h = 1e-5;
        let (g1p, g2p) = game.leader_gradients(&t1, &along(&t2, &v, h));
        let (g1m, g2m) = game.leader_gradients(&t1, &along(&t2, &v, -h));
        let fd_hv: Vec<f64> = g2p.iter().zip(&g2m).map(|(a, b)| (a - b) / (2.0 * h)).collect();
        let fd_cross: Vec<f64> = g1p.iter().zip(&g1m).map(|(a, b)| (a - b) / (2.0 * h)).collect();
        close(&hv, &fd_hv, 1e-7, "∇²θ2 J·v");
        close(&cross, &fd_cross, 1e-7, "∇θ1θ2 J·v");
        // The dual pass's values are the plain pass's.
        let w = direction(t2.len(), 20 + seed);
        let (hw, _) = game.follower_second_order(&t1, &t2, &w);
        // A Hessian is symmetric: vᵀ H w = wᵀ H v.
        let vhw: f64 = v.iter().zip(&hw).map(|(a, b)| a * b).sum();
        let whv: f64 = w.iter().zip(&hv).map(|(a, b)| a * b).sum();
        assert!((vhw - whv).abs() < 1e-10 * (1.0 + vhw.abs()), "vᵀHw {vhw} vs wᵀHv {whv}");
    }
}

#[test]
fn conjugate_gradient_on_the_hessian_agrees_with_a_dense_solve() {
    let (game, t1, t2) = small_game(5);
    let n = t2.len();
    // The dense Hessian, column by column.
    let mut hess = DMatrix::zeros(n, n);
    for j in 0..n {
        let mut e = vec![0.0; n];
        e[j] = 1.0;
        let (hv, _) = game.follower_second_order(&t1, &t2, &e);
        for i in 0..n {
            hess[(i, j)] = hv[i];
        }
    }
    // λ above the most negative eigenvalue makes H + λI positive definite.
    let min_eig = hess.clone().symmetric_eigenvalues().min();
    let lambda = (-min_eig).max(0.0) + 0.5;
    let a = &hess + DMatrix::identity(n, n) * lambda;
    let (_, b) = game.leader_gradients(&t1, &t2);
    let exact = a.clone().cholesky().expect("positive definite").solve(&DVector::from_column_slice(&b));
    let apply = |v: &[f64]| -> Vec<f64> {
        let (hv, _) = game.follower_second_order(&t1, &t2, v);
        hv.iter().zip(v).map(|(h, x)| h + lambda * x).collect()
    };
    let full = conjugate_gradient(apply, &b, 4 * n, 1e-13);
    close(&full.x, exact.as_slice(), 1e-8, "CG vs dense");
    // The seed's five iterations: a residual that has fallen, reported.
    let five = conjugate_gradient(apply, &b, 5, 0.0);
    assert_eq!(five.iterations, 5);
    assert!(five.relative_residual < 1.0 && five.relative_residual > full.relative_residual);
    // And the total derivative uses that solve: direct − cross·x.
    let td = leader_total_derivative(&game, &t1, &t2, lambda, 4 * n);
    let (_, cross_x) = game.follower_second_order(&t1, &t2, exact.as_slice());
    let expected: Vec<f64> = td.direct.iter().zip(&cross_x).map(|(d, c)| d - c).collect();
    close(&td.total, &expected, 1e-7, "total derivative");
}

/// A general-sum quadratic game: the leader x maximises J1 = −x²/2 − (y − 2)²/2, the follower y
/// minimises C2 = (y − x)²/2 (it copies the leader). Nash: the leader ignores the response and
/// stops at x = 0 (y = 0). Stackelberg: knowing y = x, the leader maximises −x²/2 − (x − 2)²/2,
/// at x = 1 (y = 1). With the regularisation λ, its fixed point is x = 2 / (2 + λ).
struct FollowTheLeader;

impl StackelbergGame for FollowTheLeader {
    fn leader_gradients(&self, t1: &[f64], t2: &[f64]) -> (Vec<f64>, Vec<f64>) {
        (vec![-t1[0]], vec![-(t2[0] - 2.0)])
    }
    fn follower_gradient(&self, t1: &[f64], t2: &[f64]) -> Vec<f64> {
        vec![t2[0] - t1[0]]
    }
    fn follower_second_order(&self, _: &[f64], _: &[f64], v: &[f64]) -> (Vec<f64>, Vec<f64>) {
        (vec![v[0]], vec![-v[0]])
    }
}

fn play(stackelberg: bool, lambda: f64) -> (f64, f64) {
    let game = FollowTheLeader;
    let (mut x, mut y) = (vec![-1.5], vec![0.7]);
    for _ in 0..4000 {
        let step = if stackelberg { leader_total_derivative(&game, &x, &y, lambda, 5).total } else { game.leader_gradients(&x, &y).0 };
        let gy = game.follower_gradient(&x, &y);
        // Simultaneous updates: the leader ascends, the follower descends (eq. 5.2, 5.3).
        x[0] += 0.01 * step[0];
        y[0] -= 0.05 * gy[0];
    }
    (x[0], y[0])
}

#[test]
fn the_leader_reaches_the_stackelberg_point_where_gradient_play_reaches_nash() {
    let (x, y) = play(false, 0.0);
    assert!(x.abs() < 1e-6 && y.abs() < 1e-6, "gradient play: Nash (0, 0), got ({x}, {y})");
    let (x, y) = play(true, 0.0);
    assert!((x - 1.0).abs() < 1e-6 && (y - 1.0).abs() < 1e-6, "Stackelberg (1, 1), got ({x}, {y})");
    // λ bridges the two (seed 5.2.1): the fixed point moves from 1 toward 0 as λ grows.
    for lambda in [0.5, 2.0, 50.0] {
        let (x, _) = play(true, lambda);
        assert!((x - 2.0 / (2.0 + lambda)).abs() < 1e-6, "λ = {lambda}: x = {x}");
    }
}
