//! Writes the .fmu archive (a zip) with the zip crate.

use std::io::Write;
use std::path::Path;

use zip::write::SimpleFileOptions;

/// Writes `path` holding modelDescription.xml, binaries/linux64/<id>.so and
/// documentation/index.html.
pub fn write_fmu(
    path: &Path,
    identifier: &str,
    xml: &str,
    html: &str,
    library: &Path,
) -> Result<(), String> {
    let binary = std::fs::read(library).map_err(|e| format!("{}: {e}", library.display()))?;
    let file = std::fs::File::create(path).map_err(|e| format!("{}: {e}", path.display()))?;
    let mut zip = zip::ZipWriter::new(file);
    let options = SimpleFileOptions::default().compression_method(zip::CompressionMethod::Deflated);
    let entries: [(String, &[u8]); 3] = [
        ("modelDescription.xml".to_string(), xml.as_bytes()),
        (format!("binaries/linux64/{identifier}.so"), &binary),
        ("documentation/index.html".to_string(), html.as_bytes()),
    ];
    for (name, data) in entries {
        zip.start_file(name.as_str(), options)
            .and_then(|()| zip.write_all(data).map_err(Into::into))
            .map_err(|e| format!("{}: {name}: {e}", path.display()))?;
    }
    zip.finish()
        .map_err(|e| format!("{}: {e}", path.display()))?;
    Ok(())
}
