//! MADDPG's pieces against their definitions (finite differences, an exact reparametrisation,
//! Polyak's formula, the ring), and the whole update on a zero-sum game whose saddle point is
//! known: both actors must reach it, by simultaneous updates and with either agent leading.

use fencing_training::maddpg::{
    leader_view, polyak, ActorUpdate, Batch, Agent, Maddpg, MaddpgConfig, MaddpgError,
    ReplayBuffer, Transition, Widths,
};
use fencing_training::Mlp;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

const W: Widths = Widths {
    state: 2,
    protector_action: 1,
    attacker_action: 1,
};

fn transition<'a>(v: &'a [f64], r: f64, done: bool) -> Transition<'a> {
    Transition {
        state: &v[0..2],
        protector_action: &v[2..3],
        attacker_action: &v[3..4],
        reward: r,
        next_state: &v[4..6],
        done,
    }
}

#[test]
fn the_buffer_keeps_the_last_capacity_transitions_and_refuses_bad_ones_whole() {
    let mut b = ReplayBuffer::new(W, 3);
    for k in 0..5 {
        let v = [k as f64, 0.0, 0.1, 0.2, 0.3, 0.4];
        b.push(&transition(&v, k as f64, k % 2 == 0)).unwrap();
    }
    assert_eq!(b.len(), 3);
    let kept: Vec<f64> = (0..3).map(|i| b.get(i).unwrap().reward).collect();
    assert_eq!(
        kept,
        [2.0, 3.0, 4.0],
        "oldest first, the first two overwritten"
    );
    assert!(b.get(0).unwrap().done && !b.get(1).unwrap().done);
    assert_eq!(b.get(2).unwrap().state, &[4.0, 0.0]);

    let short = [0.0; 6];
    let bad = Transition {
        state: &short[0..1],
        ..transition(&short, 0.0, false)
    };
    assert_eq!(
        b.push(&bad),
        Err(MaddpgError::Width {
            field: "state",
            got: 1,
            expected: 2
        })
    );
    let nan = [0.0, 0.0, f64::NAN, 0.0, 0.0, 0.0];
    assert_eq!(
        b.push(&transition(&nan, 0.0, false)),
        Err(MaddpgError::NotFinite {
            field: "protector_action"
        })
    );
    assert_eq!(
        b.push(&transition(&short, f64::INFINITY, false)),
        Err(MaddpgError::NotFinite { field: "reward" })
    );
    assert_eq!(b.len(), 3);
    assert_eq!(
        (0..3).map(|i| b.get(i).unwrap().reward).collect::<Vec<_>>(),
        [2.0, 3.0, 4.0],
        "nothing written by a refused push"
    );

    let empty = ReplayBuffer::new(W, 10);
    assert_eq!(
        empty
            .sample(4, &mut ChaCha8Rng::seed_from_u64(1))
            .unwrap_err(),
        MaddpgError::Empty
    );
    let s1 = b.sample(16, &mut ChaCha8Rng::seed_from_u64(7)).unwrap();
    let s2 = b.sample(16, &mut ChaCha8Rng::seed_from_u64(7)).unwrap();
    assert_eq!(s1, s2, "seeded");
    assert!(s1.rewards.iter().all(|r| [2.0, 3.0, 4.0].contains(r)));
}

fn random_batch(n: usize, rng: &mut ChaCha8Rng) -> Batch {
    let mut b = ReplayBuffer::new(W, n);
    for _ in 0..n {
        let v: Vec<f64> = (0..6).map(|_| rng.random_range(-1.0..1.0)).collect();
        let done = rng.random_bool(0.3);
        b.push(&transition(&v, rng.random_range(-1.0..1.0), done))
            .unwrap();
    }
    b.sample(n, rng).unwrap()
}

#[test]
fn the_critic_gradient_matches_finite_differences_of_its_td_loss() {
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let mut m = Maddpg::new(W, &[8, 8], MaddpgConfig::default(), &mut rng);
    // Targets different from the online critic, so that the TD target is not the critic itself.
    for p in &mut m.critic.params {
        *p += rng.random_range(-0.2..0.2);
    }
    let batch = random_batch(12, &mut rng);
    let (_, g) = m.critic_loss_and_gradient(&batch);
    let h = 1e-6;
    for k in (0..m.critic.params.len()).step_by(7) {
        let mut up = m.clone();
        up.critic.params[k] += h;
        let mut down = m.clone();
        down.critic.params[k] -= h;
        let fd = (up.critic_loss_and_gradient(&batch).0 - down.critic_loss_and_gradient(&batch).0)
            / (2.0 * h);
        assert!(
            (fd - g[k]).abs() < 1e-6 * (1.0 + fd.abs()),
            "parameter {k}: analytic {} finite difference {fd}",
            g[k]
        );
    }
}

#[test]
fn the_leaders_view_of_the_critic_is_minus_q_with_the_actions_swapped() {
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let w = Widths {
        state: 3,
        protector_action: 2,
        attacker_action: 4,
    };
    let critic = Mlp::new(&[9, 6, 5, 1], false, 1.0, &mut rng);
    let view = leader_view(&critic, w);
    for _ in 0..10 {
        let x: Vec<f64> = (0..9).map(|_| rng.random_range(-1.0..1.0)).collect();
        let (s, rest) = x.split_at(3);
        let (p, a) = rest.split_at(2);
        let swapped: Vec<f64> = s.iter().chain(a).chain(p).copied().collect();
        let q = critic.evaluate(&x)[0];
        let v = view.evaluate(&swapped)[0];
        assert!((q + v).abs() < 1e-12, "Q {q}, view {v}");
    }
}

#[test]
fn polyak_moves_a_target_tau_of_the_way() {
    let mut rng = ChaCha8Rng::seed_from_u64(9);
    let online = Mlp::new(&[3, 4, 2], true, 1.0, &mut rng);
    let mut target = Mlp::new(&[3, 4, 2], true, 1.0, &mut rng);
    let before = target.params.clone();
    polyak(&mut target, &online, 0.25);
    for ((t, b), o) in target.params.iter().zip(&before).zip(&online.params) {
        assert!((t - (0.25 * o + 0.75 * b)).abs() < 1e-15);
    }
}

/// A one-step zero-sum game with a known saddle: state s = (x, 1) with x uniform in [−1, 1],
/// the protector's reward r = −(a_p − 0.5x)² + (a_a − 0.3x)². The protector's best action is
/// 0.5x whatever the attacker does, the attacker's 0.3x (it minimises r): the game is separable,
/// so its Stackelberg points, with either leader, are its Nash point.
fn train(update: ActorUpdate, seed: u64) -> (f64, f64) {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let config = MaddpgConfig {
        actor_learning_rate: 3e-3,
        critic_learning_rate: 3e-3,
        actor_update: update,
        ..MaddpgConfig::default()
    };
    let mut m = Maddpg::new(W, &[16], config, &mut rng);
    let mut buffer = ReplayBuffer::new(W, 100_000);
    let reward = |x: f64, ap: f64, aa: f64| -(ap - 0.5 * x).powi(2) + (aa - 0.3 * x).powi(2);
    let step = |m: &Maddpg, buffer: &mut ReplayBuffer, rng: &mut ChaCha8Rng, random: bool| {
        let x = rng.random_range(-1.0..1.0);
        let s = [x, 1.0];
        let (ap, aa) = if random {
            (rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0))
        } else {
            (
                Maddpg::explore(&m.protector, &s, 0.2, rng)[0],
                Maddpg::explore(&m.attacker, &s, 0.2, rng)[0],
            )
        };
        let t = Transition {
            state: &s,
            protector_action: &[ap],
            attacker_action: &[aa],
            reward: reward(x, ap, aa),
            next_state: &s,
            done: true,
        };
        buffer.push(&t).unwrap();
    };
    // Uniformly random steps first, as the seed's best-response rounds begin (5.6.3).
    for _ in 0..1000 {
        step(&m, &mut buffer, &mut rng, true);
    }
    for _ in 0..2500 {
        step(&m, &mut buffer, &mut rng, false);
        let batch = buffer.sample(64, &mut rng).unwrap();
        let stats = m.update(&batch);
        assert!(stats.critic_loss.is_finite() && stats.mean_q.is_finite());
    }
    let mut worst = (0.0f64, 0.0f64);
    for k in 0..=20 {
        let x = -1.0 + 0.1 * k as f64;
        let s = [x, 1.0];
        worst.0 = worst.0.max((m.protector.evaluate(&s)[0] - 0.5 * x).abs());
        worst.1 = worst.1.max((m.attacker.evaluate(&s)[0] - 0.3 * x).abs());
    }
    worst
}

#[test]
fn maddpg_reaches_the_saddle_of_a_zero_sum_game_with_either_update() {
    for (name, update) in [
        ("simultaneous", ActorUpdate::Simultaneous),
        (
            "protector leads",
            ActorUpdate::Stackelberg {
                leader: Agent::Protector,
                lambda: 50.0,
                cg_iterations: 5,
            },
        ),
        (
            "attacker leads",
            ActorUpdate::Stackelberg {
                leader: Agent::Attacker,
                lambda: 50.0,
                cg_iterations: 5,
            },
        ),
    ] {
        let (p, a) = train(update, 11);
        assert!(
            p < 0.1 && a < 0.1,
            "{name}: worst error of the protector {p:.3}, of the attacker {a:.3}"
        );
    }
}

#[test]
fn the_buffer_round_trips_through_its_bytes_and_a_damaged_file_is_refused() {
    let mut rng = ChaCha8Rng::seed_from_u64(21);
    for pushes in [0, 2, 3, 7] {
        let mut b = ReplayBuffer::new(W, 3);
        for _ in 0..pushes {
            let v: Vec<f64> = (0..6).map(|_| rng.random_range(-1.0..1.0)).collect();
            b.push(&transition(&v, rng.random_range(-1.0..1.0), rng.random_bool(0.5))).unwrap();
        }
        let bytes = b.to_bytes();
        let back = ReplayBuffer::from_bytes(&bytes).unwrap();
        assert_eq!(back.to_bytes(), bytes, "{pushes} pushes");
        assert_eq!(back.len(), b.len());
        for i in 0..b.len() {
            assert_eq!(back.get(i).unwrap().reward, b.get(i).unwrap().reward);
        }
        // A push after the round trip lands where it would have.
        let v = [9.0, 9.0, 0.0, 0.0, 9.0, 9.0];
        let (mut b2, mut back2) = (b.clone(), back);
        b2.push(&transition(&v, 9.0, true)).unwrap();
        back2.push(&transition(&v, 9.0, true)).unwrap();
        assert_eq!(b2.to_bytes(), back2.to_bytes());
        if !bytes.is_empty() {
            assert!(matches!(ReplayBuffer::from_bytes(&bytes[..bytes.len() - 1]), Err(MaddpgError::Bytes(_))), "truncated");
        }
    }
    assert!(matches!(ReplayBuffer::from_bytes(b"not a buffer at all, not even close to one......................"), Err(MaddpgError::Bytes(_))));
}

#[test]
fn a_best_response_moves_only_its_learner_and_restarting_keeps_the_networks() {
    let mut rng = ChaCha8Rng::seed_from_u64(31);
    let batch = random_batch(16, &mut rng);
    for learner in [Agent::Protector, Agent::Attacker] {
        let config = MaddpgConfig { actor_update: ActorUpdate::BestResponse { learner }, ..MaddpgConfig::default() };
        let fresh = Maddpg::new(W, &[8], MaddpgConfig::default(), &mut rng);
        let mut m = fresh.restarted(config);
        assert_eq!((&m.protector, &m.attacker, &m.critic, m.targets()), (&fresh.protector, &fresh.attacker, &fresh.critic, fresh.targets()));
        for _ in 0..5 {
            m.update(&batch);
        }
        let (p_moved, a_moved) = (m.protector != fresh.protector, m.attacker != fresh.attacker);
        assert_eq!((p_moved, a_moved), (learner == Agent::Protector, learner == Agent::Attacker), "{learner:?} learns, the other is held");
        assert_ne!(m.critic, fresh.critic, "the critic learns in every round");
        assert_eq!(m.updates(), 5);
        assert_eq!(m.restarted(MaddpgConfig::default()).updates(), 0);
    }
}
