#![no_main]
libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    fencing_fuzz::ipc_payload(data);
});
