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
