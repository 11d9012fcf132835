//! `cargo run -p packaging -- [--n N] [--out DIR] [--binaries PLATFORM=LIBDIR]...
//! [--model-descriptions DIR] [--interface FILE]`
//!
//! Builds the release shared libraries of the shipped FMUs of the list (`src/fmus.rs`) for
//! state dimension N (default 2) and writes `DIR/<modelIdentifier>.fmu` (default `dist`),
//! with the host's libraries as `binaries/linux64`. Each `--binaries PLATFORM=LIBDIR` adds (or, for
//! `linux64`, replaces) the directory `binaries/PLATFORM` with the libraries found in LIBDIR
//! (a cargo output directory of another target, e.g. from `scripts/build-cross`, built for
//! the same N): PLATFORM is the directory name the FMI version defines, and each FMU's
//! library is found by its crate's library name in any platform's naming (`lib*.so`, `*.dll`,
//! `lib*.dylib`), so nothing here depends on a platform or model list.
//! It also writes `DIR/closed_loop.ssp`, the SSP archive of the loop of the shipped FMUs
//! (for N = 2 the paper's Section V-A example). `--model-descriptions DIR` only writes their
//! modelDescription.xml files (the committed copies under `modelDescription/` are made this
//! way, for N = 2). `--interface FILE` only rewrites the generated interface tables in FILE
//! (the README's "interface at a glance", for N = 2). `--test-fmus DIR` only builds the
//! FMUs of the list that the tests use and dist/ does not ship (for N = 2). `--fmi3` writes
//! FMI 3.0 archives instead (modelDescription.xml of FMI 3.0, whose structural parameter `n`
//! starts at N; the host's libraries as `binaries/x86_64-linux`; no SSP archive): the same
//! libraries serve both versions (docs/fmi3.md).

use std::path::{Path, PathBuf};
use std::process::Command;

use fmi_export::fmi2::model_description::write_model_description;
use fmi_export::fmi3::model_description::write_model_description as write_fmi3_model_description;
use packaging::fmus::{self, Fmu};
use packaging::{archive, documentation, interface, ssp};

/// One FMU to archive: its entry in the list and the generated files.
struct Generated {
    fmu: &'static Fmu,
    identifier: &'static str,
    xml: String,
    /// The FMI 3.0 modelDescription.xml (`n` starting at N).
    xml3: String,
    html: String,
}

fn generate(fmu: &'static Fmu, n: usize) -> Generated {
    let d = (fmu.describe)(n);
    Generated {
        fmu,
        identifier: d.model_identifier,
        xml: write_model_description(&d),
        xml3: write_fmi3_model_description(&d, &(fmu.describe)(n + 1)),
        html: documentation::index_html(&d),
    }
}

/// The host's platform directory (FMI 2.0), filled from target/release.
const HOST_PLATFORM: &str = "linux64";
/// The host's platform directory in FMI 3.0 archives (its platform tuple).
const HOST_PLATFORM_FMI3: &str = "x86_64-linux";

struct Options {
    n: usize,
    out: PathBuf,
    model_descriptions_only: bool,
    interface_of: Option<PathBuf>,
    /// (binaries/ directory name, directory holding the libraries), besides the host's.
    binaries: Vec<(String, PathBuf)>,
    test_fmus_out: Option<PathBuf>,
    /// Write FMI 3.0 archives (the same libraries, FMI 3.0 descriptions and platform names).
    fmi3: bool,
}

fn parse_args() -> Result<Options, String> {
    let mut options = Options {
        n: 2,
        out: PathBuf::from("dist"),
        model_descriptions_only: false,
        interface_of: None,
        binaries: Vec::new(),
        test_fmus_out: None,
        fmi3: false,
    };
    let mut args = std::env::args().skip(1);
    while let Some(arg) = args.next() {
        let mut value = || args.next().ok_or(format!("{arg} needs a value"));
        match arg.as_str() {
            "--n" => {
                options.n = value()?
                    .parse()
                    .ok()
                    .filter(|&n| n >= 1)
                    .ok_or("--n takes an integer >= 1")?
            }
            "--out" => options.out = PathBuf::from(value()?),
            "--binaries" => {
                let spec = value()?;
                let (platform, dir) = spec
                    .split_once('=')
                    .filter(|(p, d)| !p.is_empty() && !p.contains('/') && !d.is_empty())
                    .ok_or(format!("--binaries takes PLATFORM=LIBDIR, not {spec:?}"))?;
                options.binaries.retain(|(p, _)| p != platform);
                options
                    .binaries
                    .push((platform.to_string(), PathBuf::from(dir)));
            }
            "--model-descriptions" => {
                options.out = PathBuf::from(value()?);
                options.model_descriptions_only = true;
            }
            "--interface" => options.interface_of = Some(PathBuf::from(value()?)),
            "--test-fmus" => options.test_fmus_out = Some(PathBuf::from(value()?)),
            "--fmi3" => options.fmi3 = true,
            "-h" | "--help" => {
                println!(
                    "usage: packaging [--n N] [--out DIR] [--binaries PLATFORM=LIBDIR]... \
                     [--model-descriptions DIR] [--interface FILE] [--test-fmus DIR] [--fmi3]"
                );
                std::process::exit(0);
            }
            other => return Err(format!("unknown argument {other} (try --help)")),
        }
    }
    Ok(options)
}

fn workspace_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

fn target_dir() -> PathBuf {
    std::env::var_os("CARGO_TARGET_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| workspace_root().join("target"))
}

/// Builds the FMUs' shared libraries for dimension `n`, in one cargo call so that cargo
/// builds them side by side.
fn build_libraries(packages: &[&str], n: usize) -> Result<(), String> {
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".to_string());
    let mut args = vec!["build", "--release", "--quiet"];
    for package in packages {
        args.extend(["-p", package]);
    }
    let status = Command::new(cargo)
        .args(&args)
        .current_dir(workspace_root())
        .env("FMU_STATE_DIM", n.to_string())
        .status()
        .map_err(|e| format!("cannot run cargo: {e}"))?;
    if status.success() {
        Ok(())
    } else {
        Err(format!(
            "cargo build of {} failed ({status})",
            packages.join(", ")
        ))
    }
}

/// The generated interface tables of the shipped FMUs, as they stand between the markers.
fn interface_tables(n: usize) -> String {
    let tables: Vec<String> = fmus::shipped()
        .map(|(_, fmu)| interface::markdown_table(&(fmu.describe)(n)))
        .collect();
    tables.join("\n")
}

fn write_interface(path: &Path, n: usize) -> Result<(), String> {
    let text = std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
    let text = interface::splice(&text, &interface_tables(n))
        .map_err(|e| format!("{}: {e}", path.display()))?;
    std::fs::write(path, text).map_err(|e| format!("{}: {e}", path.display()))?;
    println!("wrote the interface tables of {}", path.display());
    Ok(())
}

/// Builds `dir/<modelIdentifier>.fmu` of each test-only FMU, for dimension `n`.
fn write_test_fmus(dir: &Path, n: usize) -> Result<(), String> {
    std::fs::create_dir_all(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
    let generated: Vec<Generated> = fmus::test_only().map(|fmu| generate(fmu, n)).collect();
    let packages: Vec<&str> = generated.iter().map(|g| g.fmu.package).collect();
    build_libraries(&packages, n)?;
    let release = target_dir().join("release");
    for g in generated {
        let library = archive::find_library(&release, g.fmu.library)?;
        let path = dir.join(format!("{}.fmu", g.identifier));
        let libraries = [(HOST_PLATFORM.to_string(), library)];
        archive::write_fmu(&path, g.identifier, &g.xml, &g.html, &libraries)?;
        println!("wrote {}", path.display());
    }
    Ok(())
}

fn run(options: &Options) -> Result<(), String> {
    if let Some(path) = &options.interface_of {
        return write_interface(path, options.n);
    }
    if let Some(dir) = &options.test_fmus_out {
        return write_test_fmus(dir, options.n);
    }
    std::fs::create_dir_all(&options.out).map_err(|e| format!("{}: {e}", options.out.display()))?;
    let generated: Vec<Generated> = fmus::shipped()
        .map(|(_, fmu)| generate(fmu, options.n))
        .collect();
    if !options.model_descriptions_only {
        let packages: Vec<&str> = generated.iter().map(|g| g.fmu.package).collect();
        build_libraries(&packages, options.n)?;
    }
    for g in generated {
        if options.model_descriptions_only {
            let path = options.out.join(format!("{}.xml", g.identifier));
            std::fs::write(&path, &g.xml).map_err(|e| format!("{}: {e}", path.display()))?;
            println!("wrote {}", path.display());
            continue;
        }
        let host = if options.fmi3 {
            HOST_PLATFORM_FMI3
        } else {
            HOST_PLATFORM
        };
        let mut binaries = vec![(host.to_string(), target_dir().join("release"))];
        for (platform, dir) in &options.binaries {
            binaries.retain(|(p, _)| p != platform);
            binaries.push((platform.clone(), dir.clone()));
        }
        let libraries = binaries
            .iter()
            .map(|(platform, dir)| {
                archive::find_library(dir, g.fmu.library).map(|file| (platform.clone(), file))
            })
            .collect::<Result<Vec<_>, _>>()?;
        let path = options.out.join(format!("{}.fmu", g.identifier));
        let xml = if options.fmi3 { &g.xml3 } else { &g.xml };
        archive::write_fmu(&path, g.identifier, xml, &g.html, &libraries)?;
        let platforms: Vec<&str> = libraries.iter().map(|(p, _)| p.as_str()).collect();
        println!(
            "wrote {} (n = {}; {})",
            path.display(),
            options.n,
            platforms.join(", ")
        );
    }
    if !options.model_descriptions_only && !options.fmi3 {
        let path = options.out.join("closed_loop.ssp");
        ssp::write_ssp(&path, options.n, &options.out)?;
        println!("wrote {} (n = {})", path.display(), options.n);
    }
    Ok(())
}

fn main() {
    let result = parse_args().and_then(|options| run(&options));
    if let Err(message) = result {
        eprintln!("packaging: {message}");
        std::process::exit(1);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The README's interface tables are the generated ones (for n = 2).
    #[test]
    fn readme_interface_is_generated() {
        let path = workspace_root().join("README.md");
        let text = std::fs::read_to_string(&path).expect("README.md");
        let expected = interface::splice(&text, &interface_tables(2)).expect("markers");
        assert!(
            text == expected,
            "README.md's interface tables are out of date: run `cargo run -p packaging -- --interface README.md`"
        );
    }
}
