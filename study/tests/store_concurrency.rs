//! Two stations opening one new store at the same moment: both open it, the schema is made once,
//! and neither fails. (The schema version used to be read before the migration's transaction:
//! both found version 0, and the second failed with "table studies already exists".)

use std::sync::{Arc, Barrier};

use fencing_study::store::{schema_version, Store};

#[test]
fn stores_opened_at_once_on_a_new_file_all_open_and_migrate_once() {
    let dir = std::env::temp_dir().join(format!("fencing-store-race-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    for round in 0..20 {
        let path = dir.join(format!("round-{round}.sqlite"));
        let barrier = Arc::new(Barrier::new(4));
        let handles: Vec<_> = (0..4)
            .map(|_| {
                let (path, barrier) = (path.clone(), Arc::clone(&barrier));
                std::thread::spawn(move || {
                    barrier.wait();
                    Store::open(&path).map(|_| ()).map_err(|e| e.to_string())
                })
            })
            .collect();
        for h in handles {
            h.join().unwrap().unwrap_or_else(|e| panic!("round {round}: {e}"));
        }
        let store = Store::open(&path).unwrap();
        let version: i64 = store.connection().query_row("PRAGMA user_version", [], |r| r.get(0)).unwrap();
        assert_eq!(version, schema_version());
        assert_eq!(store.integrity_check().unwrap(), "ok");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn participants_enrolled_at_once_by_several_stations_get_distinct_numbers() {
    // The enrolment number was read (MAX + 1) and inserted in two statements outside a write
    // transaction: two stations enrolling at once took the same number and the second failed on
    // UNIQUE (study_id, enrolment_number) — seen in `fencing calibrate-participant`.
    use fencing_study::participant::ParticipantId;
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("s.sqlite");
    let study = Store::open(&path).unwrap().ensure_study("study-one", "2026-12-20T00:00:00Z").unwrap();
    let (stations, each) = (4, 25);
    let barrier = Arc::new(Barrier::new(stations));
    let handles: Vec<_> = (0..stations)
        .map(|s| {
            let (path, barrier) = (path.clone(), Arc::clone(&barrier));
            std::thread::spawn(move || {
                let store = Store::open(&path).unwrap();
                barrier.wait();
                (0..each)
                    .map(|i| {
                        let p = ParticipantId::parse(&format!("ST{s}{i:03}")).unwrap();
                        store.enrol_participant(study, &p, "2026-12-20T00:00:00Z").map_err(|e| e.to_string())
                    })
                    .collect::<Result<Vec<u64>, String>>()
            })
        })
        .collect();
    let mut numbers: Vec<u64> = handles.into_iter().flat_map(|h| h.join().unwrap().unwrap()).collect();
    numbers.sort_unstable();
    assert_eq!(numbers, (0..(stations * each) as u64).collect::<Vec<_>>(), "every enrolment got its own number");
    // Enrolling again returns the same number.
    let store = Store::open(&path).unwrap();
    assert_eq!(store.enrol_participant(study, &ParticipantId::parse("ST0000").unwrap(), "x").unwrap(), store.enrol_participant(study, &ParticipantId::parse("ST0000").unwrap(), "y").unwrap());
}
