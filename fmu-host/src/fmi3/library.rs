//! One loaded FMI 3.0 shared library: its C function table (fmi-sys's `Fmi3Binding`, every
//! fmi3* entry point resolved once at load) and the model description it belongs to. A
//! library that exports both versions may be loaded as an FMI 2.0
//! [`Library`](crate::fmi2::library::Library) too: the system loads it once, so both tables
//! reach the same instances.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use fmi_sys::fmi3::Fmi3Binding;

use crate::archive::{Archive, FMI3_PLATFORM};
use crate::fmi3::model_description::ModelDescription;

/// Which FMI 3.0 interface an instance is made for (fmi3InstantiateCoSimulation or
/// fmi3InstantiateModelExchange).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Interface {
    CoSimulation,
    ModelExchange,
}

/// A loaded library and its model description.
pub struct Library {
    /// The C function table.
    pub table: Fmi3Binding,
    pub md: ModelDescription,
    /// The resources folder passed to fmi3Instantiate* (a path, FMI 3.0 section 2.3.1).
    pub resource_path: String,
    pub path: PathBuf,
    /// The unzipped FMU the library was loaded from, if it was: kept as long as the library.
    _archive: Option<Archive>,
}

// SAFETY: the table is function pointers plus the library handle; calling them is governed by
// the instances' own rules (one thread at a time per instance).
unsafe impl Send for Library {}
unsafe impl Sync for Library {}

impl Library {
    /// Loads the shared library at `path` for the model described by `md`.
    ///
    /// # Safety
    /// Loading runs the library's initializers: `path` must be an FMU binary.
    pub unsafe fn load(
        path: &Path,
        md: ModelDescription,
        resource_path: String,
    ) -> Result<Self, String> {
        // SAFETY: the caller's contract.
        let table = unsafe { Fmi3Binding::new(path) }
            .map_err(|e| format!("cannot load {}: {e}", path.display()))?;
        Ok(Self {
            table,
            md,
            resource_path,
            path: path.to_path_buf(),
            _archive: None,
        })
    }

    /// Unzips the FMU at `path` and loads its binary of `interface` for this platform.
    pub fn import(path: &Path, interface: Interface) -> Result<Arc<Self>, String> {
        let archive = Archive::unzip(path)?;
        let md = ModelDescription::parse(&archive.model_description_xml()?)
            .map_err(|e| format!("{}: {e}", path.display()))?;
        let id = match interface {
            Interface::CoSimulation => md.co_simulation.as_ref().map(|cs| &cs.model_identifier),
            Interface::ModelExchange => md.model_exchange.as_ref().map(|me| &me.model_identifier),
        }
        .ok_or_else(|| format!("{} does not support {interface:?}", path.display()))?;
        let binary = archive.binary(FMI3_PLATFORM, id);
        let resources = format!("{}/", archive.dir().join("resources").display());
        // SAFETY: the FMU's own binary for this platform.
        let mut lib = unsafe { Self::load(&binary, md, resources) }?;
        lib._archive = Some(archive);
        Ok(Arc::new(lib))
    }
}
