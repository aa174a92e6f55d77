//! A tick-by-tick trace of the person model against a defender, for looking into how it plays
//! (this is how the README's "the belief of the invisible target drifted" was found):
//!
//! ```sh
//! cargo run --release --example person_trace -- OUT.csv [PERSONS] [SPEED_SCALE] [DEFENDER] [POPULATION.toml|-] [TACTIC]
//! python3 runtime/scripts/person_trace_summary.py OUT.csv
//! ```
//!
//! Each person (traits from seed 100 + p) plays ten games in a row against the defender (default
//! the heuristic) on the simulated arm at the speed scale (default 1), drawn from the population
//! file (default the shipped one, also for `-`). With TACTIC (stab, slash, feint, evasive, wait,
//! lure) the same persons are devoted to that tactic (`PersonTraits::devoted_to`: they play it on
//! every turn). The mean score over every game goes to stderr last. One row per played tick: the true bats' ends, the official
//! (tracker-estimated) and true contacts, the score change, and what the person was doing: its
//! phase, tactic and where its planned motion ends. Each game's score and the person's record
//! (traits, learned state) go to stderr.

use std::io::Write;
use std::sync::{Arc, Mutex};

use fencing_game::{Arena, BatEnds, Rules, TickEvents, Vec3};
use fencing_policies::attackers::person::{OpeningSeen, Tactic};
use fencing_policies::attackers::{PersonModel, PersonPopulation};
use fencing_policies::{Action, Library, Observation, Policy, PolicyError, Role};
use fencing_runtime::game_loop::setup::{derive_seed, policies, simulated_game, streams, SimulationSettings, SIMULATION_START_NS};
use fencing_runtime::game_loop::{play, BufferSink, SimulatedClock};
use fencing_runtime::simulate::game_seed;

type Log = Arc<Mutex<Vec<(&'static str, &'static str, Vec3, OpeningSeen)>>>;

/// The person model, noting its phase, tactic and planned goal after every act.
struct Traced {
    inner: PersonModel,
    log: Log,
}

impl Policy for Traced {
    fn name(&self) -> &str {
        self.inner.name()
    }
    fn role(&self) -> Role {
        Role::Attacker
    }
    fn reset(&mut self, seed: u64) {
        self.inner.reset(seed)
    }
    fn act(&mut self, o: &Observation) -> Result<Action, PolicyError> {
        let a = self.inner.act(o);
        if let Ok(mut log) = self.log.lock() {
            log.push((self.inner.phase_name(), self.inner.tactic().name(), self.inner.planned_goal().0, self.inner.last_opening()));
        }
        a
    }
    fn start_bat(&self) -> Option<BatEnds> {
        self.inner.start_bat()
    }
    fn hear(&mut self, e: &TickEvents) {
        self.inner.hear(e)
    }
    fn record(&self) -> Option<serde_json::Value> {
        self.inner.record()
    }
}

fn main() -> Result<(), String> {
    let args: Vec<String> = std::env::args().collect();
    let usage = "usage: person_trace OUT.csv [PERSONS] [SPEED_SCALE] [DEFENDER] [POPULATION.toml|-] [TACTIC]";
    let out_path = args.get(1).ok_or(usage)?;
    let persons: u64 = args.get(2).map(|s| s.parse().map_err(|e| format!("PERSONS {s:?}: {e}"))).transpose()?.unwrap_or(3);
    let speed: f64 = args.get(3).map(|s| s.parse().map_err(|e| format!("SPEED_SCALE {s:?}: {e}"))).transpose()?.unwrap_or(1.0);
    let defender_name = args.get(4).cloned().unwrap_or_else(|| "heuristic".into());
    let population = match args.get(5).filter(|f| f.as_str() != "-") {
        Some(f) => PersonPopulation::load(std::path::Path::new(f)).map_err(|e| e.to_string())?,
        None => PersonPopulation::fitted(),
    };
    let devoted = match args.get(6) {
        Some(name) => Some(Tactic::ALL.into_iter().find(|t| t.name() == name).ok_or_else(|| format!("TACTIC {name:?}: one of stab, slash, feint, evasive, wait, lure"))?),
        None => None,
    };
    let library = Library::shipped();
    let mut settings = SimulationSettings::new(Arena::default(), Rules::default());
    settings.speed_scale = speed;
    let file = std::fs::File::create(out_path).map_err(|e| format!("{out_path}: {e}"))?;
    let mut out = std::io::BufWriter::new(file);
    let io = |e: std::io::Error| format!("{out_path}: {e}");
    writeln!(out, "person,game,tick,atx,aty,atz,agx,agy,agz,dtx,dty,dtz,dgx,dgy,dgz,a_in,d_in,touch,delta,tin,ttouch,phase,tactic,gx,gy,gz,op_at,op_clear,op_clear_need,op_margin,op_margin_need,op_open,op_impatient").map_err(io)?;
    let mut totals = Vec::new();
    for p in 0..persons {
        let (mut defender, _) = policies(&library, &settings, &defender_name, "person").map_err(|e| e.to_string())?;
        let log: Log = Arc::new(Mutex::new(Vec::new()));
        let tick_s = settings.rules.tick_s as f32;
        let inner = match devoted {
            // The person the first game's reset would draw (its attacker seed), devoted.
            Some(t) => PersonModel::with_traits(&settings.arena, population.draw(derive_seed(game_seed(100 + p, 0), streams::ATTACKER)).devoted_to(t), tick_s),
            None => PersonModel::new(&settings.arena, &population, tick_s),
        };
        let mut attacker: Box<dyn Policy> = Box::new(Traced { inner, log: log.clone() });
        for g in 0..10u32 {
            let seed = game_seed(100 + p, g);
            log.lock().map_err(|e| e.to_string())?.clear();
            let mut game = simulated_game(&settings, defender, attacker, seed).map_err(|e| e.to_string())?;
            let mut clock = SimulatedClock::starting_at(SIMULATION_START_NS);
            let mut sink = BufferSink::with_capacity(4096);
            let summary = play(&mut game, &mut clock, &mut sink);
            let acts = log.lock().map_err(|e| e.to_string())?.clone();
            // The person acts once per loop tick, paused or not; a paused tick is not played.
            for (k, r) in sink.records.iter().enumerate() {
                if r.paused {
                    continue;
                }
                let (phase, tactic, goal, op) = acts.get(k).copied().unwrap_or(("none", "none", Vec3::NAN, OpeningSeen::default()));
                let f = &r.frame;
                let a = r.true_attacker.map_or(f.attacker.ends, |b| b.ends);
                let tc = r.true_contacts.unwrap_or(f.contacts);
                let d = f.defender.ends;
                writeln!(
                    out,
                    "{p},{g},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{phase},{tactic},{},{},{},{},{},{},{},{},{},{}",
                    f.tick, a.tip.x, a.tip.y, a.tip.z, a.grip.x, a.grip.y, a.grip.z, d.tip.x, d.tip.y, d.tip.z, d.grip.x, d.grip.y, d.grip.z,
                    u8::from(f.contacts.attacker_in_target), u8::from(f.contacts.defender_in_target), u8::from(f.contacts.bats_touch), f.events.delta,
                    u8::from(tc.attacker_in_target), u8::from(tc.bats_touch), goal.x, goal.y, goal.z,
                    op.at_s, op.clearance_m, op.clearance_needed_m, op.margin_s, op.margin_needed_s, u8::from(op.open), u8::from(op.impatient)
                )
                .map_err(io)?;
            }
            eprintln!("person {p} game {g}: {}", summary.score.total);
            totals.push(summary.score.total);
            let (_, d, a) = game.finish();
            defender = d;
            attacker = a.ok_or("a simulated game hands its attacker back")?;
            if let Some(record) = attacker.record() {
                eprintln!("  record {record}");
            }
        }
    }
    let mean = totals.iter().sum::<i64>() as f64 / totals.len().max(1) as f64;
    eprintln!("mean score {mean:.1} over {} games{}", totals.len(), devoted.map_or(String::new(), |t| format!(", every turn {}", t.name())));
    out.flush().map_err(io)
}
