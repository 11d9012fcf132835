//! Build script shared by the FMU shared libraries: picks the state dimension n from
//! `FMU_STATE_DIM` (default 2) and limits the exported symbols to `fmi2*` and `fmi3*`.

fn main() {
    println!("cargo:rerun-if-env-changed=FMU_STATE_DIM");
    let n = std::env::var("FMU_STATE_DIM").unwrap_or_else(|_| "2".to_string());
    match n.parse::<usize>() {
        Ok(n) if n >= 1 => println!("cargo:rustc-env=FMU_STATE_DIM={n}"),
        _ => panic!("FMU_STATE_DIM = {n:?} must be an integer >= 1"),
    }
    // The version script is a GNU-style ELF linker's (lld: rustup's host linker, and the
    // aarch64 cross build's, see scripts/build-cross). On Windows rustc's own .def file
    // already lists the exports.
    if std::env::var("CARGO_CFG_TARGET_OS").as_deref() == Ok("linux") {
        let manifest = std::env::var("CARGO_MANIFEST_DIR").expect("cargo sets CARGO_MANIFEST_DIR");
        let map = std::path::Path::new(&manifest).join("../exports.map");
        println!("cargo:rerun-if-changed={}", map.display());
        println!(
            "cargo:rustc-cdylib-link-arg=-Wl,--version-script={}",
            map.display()
        );
    }
}
