//! Compiles the variadic logger shim (C-variadic functions cannot be defined in stable Rust).
fn main() {
    println!("cargo:rerun-if-changed=csrc/logger_shim.c");
    cc::Build::new()
        .file("csrc/logger_shim.c")
        .warnings(true)
        .compile("reliability_logger_shim");
}
