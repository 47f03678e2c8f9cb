#![no_main]
libfuzzer_sys::fuzz_target!(|data: &[u8]| crankcheck_fuzz_targets::fmu_state(data));
