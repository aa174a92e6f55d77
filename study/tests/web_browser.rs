//! The participant's page in a real browser: headless Chromium, driven through ChromeDriver,
//! fills the TAM; a 6 on a 5-point item and a missing required item are refused with the
//! problems shown and nothing stored; the corrected form is stored, item by item.
//!
//! Needs Debian's `chromium` and `chromium-driver` (`.ci/run` installs them). Without them the
//! test says so and passes only outside CI; under CI (`CI` set) it fails.

mod common;

use std::path::Path;
use std::process::{Child, Command as Process, Stdio};
use std::time::{Duration, Instant};

use fantoccini::{ClientBuilder, Locator};
use fencing_study::participant::ParticipantId;
use fencing_study::session::{run_session, SessionStatus};
use fencing_study::store::Store;

use common::{spawn_guarded, tam_only, web_session, ScriptedGame};

fn find(env: &str, default: &str) -> Option<String> {
    let path = std::env::var(env).unwrap_or_else(|_| default.to_owned());
    Path::new(&path).exists().then_some(path)
}

struct Driver(Child);

impl Drop for Driver {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

fn free_port() -> u16 {
    std::net::TcpListener::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port()
}

async fn click(client: &fantoccini::Client, css: &str) {
    client.find(Locator::Css(css)).await.unwrap().click().await.unwrap();
}

fn stored(db: &Path) -> Vec<(String, String)> {
    let conn = rusqlite::Connection::open(db).unwrap();
    let mut stmt = conn
        .prepare("SELECT item, value_text FROM questionnaire_answers ORDER BY id")
        .unwrap();
    stmt.query_map([], |r| Ok((r.get(0)?, r.get(1)?)))
        .unwrap()
        .collect::<Result<_, _>>()
        .unwrap()
}

#[test]
fn chromium_fills_the_tam_and_invalid_answers_are_refused() {
    let (Some(chromium), Some(chromedriver)) = (
        find("FENCING_CHROMIUM", "/usr/bin/chromium"),
        find("FENCING_CHROMEDRIVER", "/usr/bin/chromedriver"),
    ) else {
        assert!(
            std::env::var_os("CI").is_none(),
            "CI: chromium or chromedriver missing (apt-get install chromium chromium-driver)"
        );
        eprintln!("skipped: /usr/bin/chromium or /usr/bin/chromedriver not installed");
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let db = dir.path().join("s.sqlite");
    let protocol = tam_only();
    let participant = ParticipantId::parse("B01").unwrap();
    let (options, console) = web_session(&protocol, &participant, 3, true);
    let page = console.participant_url();
    let mut store = Store::open(&db).unwrap();

    let port = free_port();
    let _driver = Driver(
        Process::new(&chromedriver)
            .arg(format!("--port={port}"))
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .unwrap(),
    );
    let profile = dir.path().join("chromium-profile");
    let mut caps = serde_json::Map::new();
    caps.insert(
        "goog:chromeOptions".into(),
        serde_json::json!({
            "binary": chromium,
            "args": [
                "--headless=new", "--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage",
                "--disable-quic", "--no-first-run", "--disable-background-networking",
                "--disable-component-update", "--disable-sync",
                format!("--user-data-dir={}", profile.display()),
            ]
        }),
    );
    let db_for_browser = db.clone();
    // The browser works on a thread of its own; the session runs on this one.
    let aborter = console.aborter();
    let browser = spawn_guarded(aborter, move || {
        let db = db_for_browser;
        let rt = tokio::runtime::Builder::new_multi_thread()
            .worker_threads(1)
            .enable_all()
            .build()
            .unwrap();
        rt.block_on(async {
            // ChromeDriver takes a moment to listen.
            let started = Instant::now();
            let client = loop {
                let connector = hyper_util::client::legacy::connect::HttpConnector::new();
                match ClientBuilder::new(connector)
                    .capabilities(caps.clone())
                    .connect(&format!("http://127.0.0.1:{port}"))
                    .await
                {
                    Ok(c) => break c,
                    Err(e) if started.elapsed() < Duration::from_secs(20) => {
                        let _ = e;
                        tokio::time::sleep(Duration::from_millis(200)).await;
                    }
                    Err(e) => panic!("chromedriver on port {port}: {e}"),
                }
            };
            // The page waits (and refreshes itself) until the TAM is up.
            let started = Instant::now();
            loop {
                client.goto(&page).await.unwrap();
                if client.find(Locator::Css("form#answers")).await.is_ok() {
                    break;
                }
                assert!(
                    started.elapsed() < Duration::from_secs(30),
                    "no questionnaire on the page"
                );
                tokio::time::sleep(Duration::from_millis(100)).await;
            }
            let fieldsets = client
                .find_all(Locator::Css("fieldset[data-item]"))
                .await
                .unwrap();
            let mut items = Vec::new();
            for f in &fieldsets {
                items.push(f.attr("data-item").await.unwrap().unwrap());
            }
            assert_eq!(
                items.len(),
                7,
                "the modified TAM of Table 4.2 has seven items: {items:?}"
            );
            assert!(items.iter().all(|i| i.starts_with("tam.")), "{items:?}");
            let radio =
                |item: &str, v: &str| format!("input[type=radio][name=\"{item}\"][value=\"{v}\"]");
            // Everything 4 but the last item (left out); the first item's 5 is turned into a 6,
            // as a tampered or broken client might send.
            for item in &items[..items.len() - 1] {
                click(&client, &radio(item, "4")).await;
            }
            client
                .execute(
                    "const r = document.querySelector(arguments[0]); r.value = '6'; r.click();",
                    vec![serde_json::json!(radio(&items[0], "5"))],
                )
                .await
                .unwrap();
            click(&client, "#submit").await;
            client
                .wait()
                .for_element(Locator::Css("#errors"))
                .await
                .unwrap();
            let invalid = client
                .find_all(Locator::Css("fieldset.invalid"))
                .await
                .unwrap();
            let mut marked = Vec::new();
            for f in &invalid {
                marked.push(f.attr("data-item").await.unwrap().unwrap());
            }
            assert_eq!(
                marked,
                vec![items[0].clone(), items[items.len() - 1].clone()]
            );
            let text = client
                .find(Locator::Css("body"))
                .await
                .unwrap()
                .text()
                .await
                .unwrap();
            assert!(text.contains("not on the 5-point scale"), "{text}");
            assert!(text.contains("required"), "{text}");
            assert!(
                stored(&db).is_empty(),
                "nothing of a refused form is stored"
            );
            // The valid answers are still ticked; correct the two and submit.
            assert!(client
                .find(Locator::Css(&radio(&items[1], "4")))
                .await
                .unwrap()
                .prop("checked")
                .await
                .unwrap()
                .is_some_and(|v| v == "true"));
            click(&client, &radio(&items[0], "2")).await;
            click(&client, &radio(&items[items.len() - 1], "3")).await;
            click(&client, "#submit").await;
            client
                .wait()
                .for_element(Locator::Css("#waiting, #ended"))
                .await
                .unwrap();
            client.close().await.unwrap();
            items
        })
    });
    let report = run_session(
        &protocol,
        &participant,
        &mut store,
        &mut ScriptedGame::default(),
        options,
    )
    .unwrap();
    let items: Vec<String> = browser.join().unwrap();
    assert_eq!(report.status, SessionStatus::Completed);
    let rows = stored(&db);
    assert_eq!(rows.len(), items.len(), "{rows:?}");
    for (n, (item, value)) in rows.iter().enumerate() {
        assert_eq!(item, &items[n]);
        let expected = if n == 0 {
            "2"
        } else if n == items.len() - 1 {
            "3"
        } else {
            "4"
        };
        assert_eq!(value, expected, "{item}");
    }
    console.stop().unwrap();
}
