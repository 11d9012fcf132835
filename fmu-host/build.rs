//! Compiles the FMI 2.0 logger callback (C-variadic functions cannot be defined in stable Rust).
fn main() {
    println!("cargo:rerun-if-changed=csrc/fmi2_logger.c");
    cc::Build::new()
        .file("csrc/fmi2_logger.c")
        .warnings(true)
        .compile("fmu_host_fmi2_logger");
}
