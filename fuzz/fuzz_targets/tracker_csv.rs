#![no_main]
libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    fencing_fuzz::tracker_csv(data);
});
