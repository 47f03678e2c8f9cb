#![no_main]
libfuzzer_sys::fuzz_target!(|data: &[u8]| crankcheck_fuzz_targets::model_description(data));
