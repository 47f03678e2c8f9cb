//! Compiles the C shim that implements the variadic FMI 2.0 logger callback.

fn main() {
    println!("cargo:rerun-if-changed=csrc/logger.c");
    cc::Build::new()
        .file("csrc/logger.c")
        .warnings(true)
        .compile("crankcheck_fmi2_logger");
}
