//! One loaded FMI 2.0 shared library: its C function table (fmi-sys's `Fmi2Binding`, every
//! fmi2* entry point resolved once at load) and the model description it belongs to.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use fmi_sys::fmi2::{Fmi2Binding, fmi2Type, fmi2Type_fmi2CoSimulation, fmi2Type_fmi2ModelExchange};

use crate::archive::{Archive, FMI2_PLATFORM};
use crate::fmi2::model_description::ModelDescription;

/// Which FMI 2.0 interface an instance is made for.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Interface {
    CoSimulation,
    ModelExchange,
}

impl Interface {
    /// The fmi2Type fmi2Instantiate takes.
    pub fn fmu_type(self) -> fmi2Type {
        match self {
            Interface::CoSimulation => fmi2Type_fmi2CoSimulation,
            Interface::ModelExchange => fmi2Type_fmi2ModelExchange,
        }
    }
}

/// A loaded library and its model description.
pub struct Library {
    /// The C function table.
    pub table: Fmi2Binding,
    pub md: ModelDescription,
    /// The file URI of the resources folder passed to fmi2Instantiate.
    pub resource_uri: String,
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
        resource_uri: String,
    ) -> Result<Self, String> {
        // SAFETY: the caller's contract.
        let table = unsafe { Fmi2Binding::new(path) }
            .map_err(|e| format!("cannot load {}: {e}", path.display()))?;
        Ok(Self {
            table,
            md,
            resource_uri,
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
        .ok_or_else(|| {
            let what = match interface {
                Interface::CoSimulation => "Co-Simulation",
                Interface::ModelExchange => "Model Exchange",
            };
            format!("{} does not support {what}", path.display())
        })?;
        let binary = archive.binary(FMI2_PLATFORM, id);
        let uri = archive.resource_uri();
        // SAFETY: the FMU's own binary for this platform.
        let mut lib = unsafe { Self::load(&binary, md, uri) }?;
        lib._archive = Some(archive);
        Ok(Arc::new(lib))
    }
}
