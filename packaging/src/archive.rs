//! Writes the .fmu archive (a zip) with the zip crate.

use std::io::Write;
use std::path::{Path, PathBuf};

use zip::write::SimpleFileOptions;

/// The shared-library file names of the platforms cargo builds for: (prefix, suffix).
const LIBRARY_NAMING: [(&str, &str); 3] = [("lib", ".so"), ("", ".dll"), ("lib", ".dylib")];

/// The shared library of the package library `name` in `dir`, in whichever platform's
/// naming it has (exactly one must be there).
pub fn find_library(dir: &Path, name: &str) -> Result<PathBuf, String> {
    let found: Vec<PathBuf> = LIBRARY_NAMING
        .iter()
        .map(|(prefix, suffix)| dir.join(format!("{prefix}{name}{suffix}")))
        .filter(|path| path.is_file())
        .collect();
    match found.as_slice() {
        [one] => Ok(one.clone()),
        [] => Err(format!(
            "{}: no shared library of {name} (lib{name}.so, {name}.dll or lib{name}.dylib)",
            dir.display()
        )),
        _ => Err(format!(
            "{}: more than one shared library of {name}: {found:?}",
            dir.display()
        )),
    }
}

/// Writes `path` holding modelDescription.xml, `binaries/<platform>/<identifier>.<suffix>`
/// for each (platform, library file) of `libraries` (the suffix is the library's own) and
/// documentation/index.html.
pub fn write_fmu(
    path: &Path,
    identifier: &str,
    xml: &str,
    html: &str,
    libraries: &[(String, PathBuf)],
) -> Result<(), String> {
    let deflated = deflated();
    let mut entries = vec![
        (
            "modelDescription.xml".to_string(),
            xml.as_bytes().to_vec(),
            deflated,
        ),
        (
            "documentation/index.html".to_string(),
            html.as_bytes().to_vec(),
            deflated,
        ),
    ];
    for (platform, library) in libraries {
        let binary = std::fs::read(library).map_err(|e| format!("{}: {e}", library.display()))?;
        let suffix = library
            .extension()
            .and_then(|e| e.to_str())
            .ok_or(format!("{}: no file suffix", library.display()))?;
        entries.push((
            format!("binaries/{platform}/{identifier}.{suffix}"),
            binary,
            deflated,
        ));
    }
    write_zip(path, entries)
}

/// How the archives store their files, but for an .fmu inside an .ssp: deflated.
pub(crate) fn deflated() -> SimpleFileOptions {
    SimpleFileOptions::default().compression_method(zip::CompressionMethod::Deflated)
}

/// Writes the zip archive `path` holding `entries` (name, contents, how it is stored), in
/// their order.
pub(crate) fn write_zip(
    path: &Path,
    entries: Vec<(String, Vec<u8>, SimpleFileOptions)>,
) -> Result<(), String> {
    let file = std::fs::File::create(path).map_err(|e| format!("{}: {e}", path.display()))?;
    let mut zip = zip::ZipWriter::new(file);
    for (name, data, options) in entries {
        zip.start_file(name.as_str(), options)
            .and_then(|()| zip.write_all(&data).map_err(Into::into))
            .map_err(|e| format!("{}: {name}: {e}", path.display()))?;
    }
    zip.finish()
        .map_err(|e| format!("{}: {e}", path.display()))?;
    Ok(())
}
