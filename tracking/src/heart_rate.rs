//! Heart-rate notifications on `fencing/heart_rate/<name>`.
//!
//! The payload is the Bluetooth Heart Rate Measurement characteristic (0x2A37) exactly as the
//! sensor sent it, stamped with the monotonic time it arrived and a sequence number. The
//! transport does not parse it (the study's parser does, on the receiving side), so a bridge
//! forwards what the device said and nothing is lost or reinterpreted on the way.

use iceoryx2::prelude::ZeroCopySend;

use crate::topics::{TopicPayload, TopicPublisher, TopicSubscriber};

/// Every heart-rate service's name starts with this.
pub const HEART_RATE_SERVICE_PREFIX: &str = "fencing/heart_rate/";

/// The service of the participant's chest strap, the default of `fencing heart-rate`.
pub const DEFAULT_HEART_RATE_SERVICE: &str = "fencing/heart_rate/chest";

/// Longest characteristic value carried, bytes. The default BLE ATT MTU (23) leaves 20 bytes
/// for a notification; 32 also fits the longest packet a larger MTU brings in practice (flags,
/// uint16 rate, energy and 13 RR intervals = 31 bytes).
pub const MAX_NOTIFICATION_BYTES: usize = 32;

/// One notification: plain data (`#[repr(C)]`, no padding, no enum or bool fields), so that it
/// can be shared as it is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ZeroCopySend)]
#[repr(C)]
#[type_name("fencing::HeartRateNotification.v1")]
pub struct HeartRateNotification {
    /// When it arrived, CLOCK_MONOTONIC, ns.
    pub timestamp_ns: u64,
    /// The publisher's count, from 0.
    pub sequence: u64,
    /// Bytes of `bytes` in use.
    pub len: u32,
    _reserved: u32,
    /// The characteristic's value; bytes past `len` are zero.
    pub bytes: [u8; MAX_NOTIFICATION_BYTES],
}

/// A characteristic value too long to carry.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
#[error("heart-rate notification of {0} bytes: longer than the {MAX_NOTIFICATION_BYTES} carried")]
pub struct NotificationTooLong(pub usize);

impl HeartRateNotification {
    /// A notification of `value`, arrived at `timestamp_ns`.
    pub fn new(timestamp_ns: u64, sequence: u64, value: &[u8]) -> Result<Self, NotificationTooLong> {
        if value.len() > MAX_NOTIFICATION_BYTES {
            return Err(NotificationTooLong(value.len()));
        }
        let mut bytes = [0u8; MAX_NOTIFICATION_BYTES];
        bytes[..value.len()].copy_from_slice(value);
        Ok(Self { timestamp_ns, sequence, len: value.len() as u32, _reserved: 0, bytes })
    }

    /// The characteristic's value. A `len` past the buffer (a corrupted sample) is cut to it,
    /// and the parser then judges what is left.
    pub fn value(&self) -> &[u8] {
        &self.bytes[..(self.len as usize).min(MAX_NOTIFICATION_BYTES)]
    }
}

impl TopicPayload for HeartRateNotification {
    const PREFIX: &'static str = HEART_RATE_SERVICE_PREFIX;
    const KIND: &'static str = "heart-rate";
    /// 1024 notifications, 17 minutes at the usual 1 Hz: a session drains them at the end of
    /// each step, and the longest stretch between two (a questionnaire) must not overwrite any.
    const BUFFER: usize = 1024;
    const NODES: (&'static str, &'static str) = ("fencing-heart-rate-publisher", "fencing-heart-rate-subscriber");
    fn sequence(&self) -> u64 {
        self.sequence
    }
}

/// The sensor bridge's side.
pub type HeartRatePublisher = TopicPublisher<HeartRateNotification>;
/// The session's side.
pub type HeartRateSubscriber = TopicSubscriber<HeartRateNotification>;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn values_round_trip_and_overlong_ones_are_refused() {
        let n = HeartRateNotification::new(5, 1, &[0x16, 72, 0x00, 0x04]).unwrap();
        assert_eq!(n.value(), &[0x16, 72, 0x00, 0x04]);
        assert_eq!(HeartRateNotification::new(0, 0, &[0; 33]), Err(NotificationTooLong(33)));
        assert_eq!(HeartRateNotification::new(0, 0, &[]).unwrap().value(), &[] as &[u8]);
        let mut corrupt = n;
        corrupt.len = 1000;
        assert_eq!(corrupt.value().len(), MAX_NOTIFICATION_BYTES, "never reads past the buffer");
        assert_eq!(std::mem::size_of::<HeartRateNotification>(), 8 + 8 + 4 + 4 + 32, "no padding");
    }

    #[test]
    fn names_must_be_under_fencing_heart_rate() {
        assert!(crate::topics::validate_name::<HeartRateNotification>("fencing/heart_rate/chest").is_ok());
        let e = crate::topics::validate_name::<HeartRateNotification>("fencing/tracker/bat").unwrap_err();
        assert!(e.to_string().contains("heart-rate service") && e.to_string().contains("fencing/heart_rate/<name>"), "{e}");
    }
}
