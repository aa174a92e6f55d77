#![no_main]
libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    fencing_fuzz::onnx_policy(data);
});
