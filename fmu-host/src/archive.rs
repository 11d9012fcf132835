//! An FMU archive unzipped into a private temporary directory (FMI 2.0 section 2.3: the
//! binaries per platform, the resources folder and its file URI), removed when dropped.

use std::env::consts::DLL_SUFFIX;
use std::fs::File;
use std::path::{Path, PathBuf};

use tempfile::TempDir;

/// The `binaries/` folder of this platform (FMI 2.0 names; Linux aarch64 importers look in
/// linux64 too: docs/platforms.md).
pub const FMI2_PLATFORM: &str = if cfg!(windows) { "win64" } else { "linux64" };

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

    /// The shared library of `model_identifier` for this platform.
    pub fn binary(&self, model_identifier: &str) -> PathBuf {
        self.dir()
            .join("binaries")
            .join(FMI2_PLATFORM)
            .join(format!("{model_identifier}{DLL_SUFFIX}"))
    }

    /// The resources folder as the file URI fmi2Instantiate takes.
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
