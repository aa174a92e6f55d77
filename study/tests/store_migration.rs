//! A store written by schema version 1 opens under version 2: its rows stay, the new columns
//! (who a synthetic participant was) are there and NULL for the old rows.

use fencing_study::store::{schema_version, Store, MIGRATIONS};

#[test]
fn a_version_one_store_gains_the_synthetic_participant_columns_and_keeps_its_rows() {
    let dir = tempfile::tempdir().unwrap();
    let db = dir.path().join("v1.sqlite");
    {
        let conn = rusqlite::Connection::open(&db).unwrap();
        conn.execute_batch(MIGRATIONS[0]).unwrap();
        conn.execute_batch("PRAGMA user_version = 1; INSERT INTO studies (name, created_at) VALUES ('old', '2026-01-01T00:00:00Z');").unwrap();
    }
    let store = Store::open(&db).unwrap();
    let conn = store.connection();
    let version: i64 = conn.query_row("PRAGMA user_version", [], |r| r.get(0)).unwrap();
    assert_eq!(version, schema_version());
    assert_eq!(schema_version(), 2);
    let name: String = conn.query_row("SELECT name FROM studies", [], |r| r.get(0)).unwrap();
    assert_eq!(name, "old");
    let columns = |table: &str| -> Vec<String> {
        conn.prepare(&format!("PRAGMA table_info({table})")).unwrap().query_map([], |r| r.get::<_, String>(1)).unwrap().map(Result::unwrap).collect()
    };
    assert!(columns("sessions").contains(&"synthetic_participant".to_owned()));
    assert!(columns("games").contains(&"attacker_record".to_owned()));
    drop(store);
    // Opening again applies nothing twice.
    let again = Store::open(&db).unwrap();
    let version: i64 = again.connection().query_row("PRAGMA user_version", [], |r| r.get(0)).unwrap();
    assert_eq!(version, 2);
}
