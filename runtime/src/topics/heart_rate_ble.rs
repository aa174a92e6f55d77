//! The BLE heart-rate bridge (cargo feature `ble`): a chest strap's Heart Rate Measurement
//! notifications (service 0x180D, characteristic 0x2A37) forwarded, bytes as received and
//! stamped on arrival, to an iceoryx2 service, where the session's
//! [`TopicHeartRate`](crate::topics::heart_rate::TopicHeartRate) reads them.
//!
//! A separate process, so that the BLE stack's async runtime and D-Bus (BlueZ) never share a
//! process with the 100 Hz loop, and a strap that drops its connection costs a reconnect here,
//! not a stall there. Built with btleplug (BlueZ over D-Bus on Linux: needs `libdbus-1-dev` to
//! build and a running `bluetoothd`). Not exercised against a device in CI (no radio there);
//! the parser and the topic it feeds are tested on their own.

use std::time::Duration;

use btleplug::api::bleuuid::uuid_from_u16;
use btleplug::api::{Central, Manager as _, Peripheral as _, ScanFilter};
use btleplug::platform::Manager;
use futures_util::StreamExt;

use fencing_tracking::clock::monotonic_now_ns;
use fencing_tracking::{HeartRateNotification, HeartRatePublisher};

/// The Heart Rate service.
const HEART_RATE_SERVICE: uuid::Uuid = uuid_from_u16(0x180D);
/// The Heart Rate Measurement characteristic.
const HEART_RATE_MEASUREMENT: uuid::Uuid = uuid_from_u16(0x2A37);

/// What the bridge forwarded.
#[derive(Debug, Clone, Default, serde::Serialize)]
pub struct BridgeReport {
    /// The device's name, as advertised.
    pub device: String,
    /// Notifications forwarded.
    pub forwarded: u64,
    /// Notifications too long to carry (counted, not forwarded).
    pub too_long: u64,
}

/// Find a strap advertising the Heart Rate service (its name containing `device`, if given)
/// within `scan_s`, subscribe to its measurements and forward each to `service`, until the
/// strap disconnects or SIGINT/SIGTERM.
pub fn bridge(service: &str, device: Option<&str>, scan_s: f64) -> Result<BridgeReport, String> {
    let mut publisher = HeartRatePublisher::open_handling_signals(service).map_err(|e| e.to_string())?;
    let rt = tokio::runtime::Builder::new_current_thread().enable_all().build().map_err(|e| format!("BLE: cannot start the async runtime: {e}"))?;
    rt.block_on(async {
        let ble = |what: &str, e: btleplug::Error| format!("BLE: {what}: {e}");
        let manager = Manager::new().await.map_err(|e| ble("cannot reach the Bluetooth stack (is bluetoothd running?)", e))?;
        let adapter = manager.adapters().await.map_err(|e| ble("cannot list adapters", e))?.into_iter().next().ok_or("BLE: no Bluetooth adapter")?;
        adapter.start_scan(ScanFilter { services: vec![HEART_RATE_SERVICE] }).await.map_err(|e| ble("cannot scan", e))?;
        tokio::time::sleep(Duration::from_secs_f64(scan_s.max(0.5))).await;
        let mut chosen = None;
        for p in adapter.peripherals().await.map_err(|e| ble("cannot list devices", e))? {
            let props = p.properties().await.ok().flatten();
            let name = props.as_ref().and_then(|p| p.local_name.clone()).unwrap_or_default();
            let offers = props.as_ref().is_some_and(|p| p.services.contains(&HEART_RATE_SERVICE));
            if offers && device.is_none_or(|d| name.contains(d)) {
                chosen = Some((p, name));
                break;
            }
        }
        let _ = adapter.stop_scan().await;
        let (strap, name) = chosen.ok_or_else(|| format!("BLE: no heart-rate strap{} seen within {scan_s} s", device.map(|d| format!(" named like `{d}`")).unwrap_or_default()))?;
        strap.connect().await.map_err(|e| ble(&format!("cannot connect to `{name}`"), e))?;
        strap.discover_services().await.map_err(|e| ble(&format!("`{name}`: cannot discover services"), e))?;
        let measurement = strap.characteristics().into_iter().find(|c| c.uuid == HEART_RATE_MEASUREMENT).ok_or_else(|| format!("BLE: `{name}` has no Heart Rate Measurement characteristic"))?;
        strap.subscribe(&measurement).await.map_err(|e| ble(&format!("`{name}`: cannot subscribe"), e))?;
        tracing::info!(target: "fencing", "BLE: forwarding `{name}` to {service}");
        let mut notifications = strap.notifications().await.map_err(|e| ble(&format!("`{name}`: no notification stream"), e))?;
        let mut report = BridgeReport { device: name, ..Default::default() };
        loop {
            if publisher.termination_requested() {
                break;
            }
            // Wake now and then to notice a termination request while the strap is quiet.
            match tokio::time::timeout(Duration::from_millis(500), notifications.next()).await {
                Ok(Some(n)) if n.uuid == HEART_RATE_MEASUREMENT => {
                    // Stamped on arrival, before anything else is done with it.
                    let at = monotonic_now_ns();
                    match HeartRateNotification::new(at, publisher.sent(), &n.value) {
                        Ok(sample) => {
                            publisher.publish(&sample).map_err(|e| e.to_string())?;
                            report.forwarded += 1;
                        }
                        Err(_) => report.too_long += 1,
                    }
                }
                Ok(Some(_)) => {}
                Ok(None) => {
                    tracing::info!(target: "fencing", "BLE: `{}` stopped notifying (disconnected)", report.device);
                    break;
                }
                Err(_) => {}
            }
        }
        let _ = strap.disconnect().await;
        Ok(report)
    })
}
