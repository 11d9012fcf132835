//! An FMU archive unzipped into a private temporary directory (FMI 2.0 section 2.3, FMI 3.0
//! section 2.5: the binaries per platform, the resources folder and its file URI), removed
//! when dropped; and modelDescription.xml read from an archive without unzipping it.

use std::env::consts::DLL_SUFFIX;
use std::fs::File;
use std::io::Read;
use std::path::{Path, PathBuf};

use tempfile::TempDir;

/// The `binaries/` folder of this platform (FMI 2.0 names; Linux aarch64 importers look in
/// linux64 too: docs/platforms.md).
pub const FMI2_PLATFORM: &str = if cfg!(windows) { "win64" } else { "linux64" };

/// The `binaries/` folder of this platform in FMI 3.0's platform tuples.
pub const FMI3_PLATFORM: &str = if cfg!(windows) {
    "x86_64-windows"
} else if cfg!(target_arch = "aarch64") {
    "aarch64-linux"
} else {
    "x86_64-linux"
};

/// The text of modelDescription.xml in the FMU archive at `path`.
pub fn model_description_xml(path: &Path) -> Result<String, String> {
    let fail = |e: &dyn std::fmt::Display| format!("{}: modelDescription.xml: {e}", path.display());
    let file = File::open(path).map_err(|e| fail(&e))?;
    let mut zip = zip::ZipArchive::new(file).map_err(|e| fail(&e))?;
    let mut entry = zip.by_name("modelDescription.xml").map_err(|e| fail(&e))?;
    let mut xml = String::new();
    entry.read_to_string(&mut xml).map_err(|e| fail(&e))?;
    Ok(xml)
}

/// An unzipped FMU.
pub struct Archive {
    dir: TempDir,
    /// The .fmu file it came from, for messages.
    pub source: PathBuf,
}

impl Archive {
    /// Unzips the FMU at `path`.
    pub fn unzip(path: &Path) -> Result<Self, String> {
        let fail = |e: &dyn std::fmt::Display| format!("{}: {e}", path.display());
        let file = File::open(path).map_err(|e| fail(&e))?;
        let mut zip = zip::ZipArchive::new(file).map_err(|e| fail(&e))?;
        let dir = tempfile::Builder::new()
            .prefix("fmu-host")
            .tempdir()
            .map_err(|e| fail(&e))?;
        zip.extract(dir.path()).map_err(|e| fail(&e))?;
        Ok(Self {
            dir,
            source: path.to_path_buf(),
        })
    }

    pub fn dir(&self) -> &Path {
        self.dir.path()
    }

    pub fn model_description_xml(&self) -> Result<String, String> {
        let p = self.dir().join("modelDescription.xml");
        std::fs::read_to_string(&p).map_err(|e| format!("{}: {e}", self.source.display()))
    }

    /// The shared library of `model_identifier` in the folder `platform` (
    /// [`FMI2_PLATFORM`] or [`FMI3_PLATFORM`]).
    pub fn binary(&self, platform: &str, model_identifier: &str) -> PathBuf {
        self.dir()
            .join("binaries")
            .join(platform)
            .join(format!("{model_identifier}{DLL_SUFFIX}"))
    }

    /// The resources folder as the file URI fmi2Instantiate takes (FMI 3.0 takes the path).
    pub fn resource_uri(&self) -> String {
        let p = self.dir().join("resources");
        let s = p.to_string_lossy().replace('\\', "/");
        if s.starts_with('/') {
            format!("file://{s}")
        } else {
            format!("file:///{s}")
        }
    }
}
