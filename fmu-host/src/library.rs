//! One loaded FMU shared library of either FMI version: its C function table (every entry
//! point resolved once at load), the model description it belongs to and the resources
//! argument of its instantiation. What differs between the versions (the table, the
//! description's schema, the platform folder, the form of the resources argument) is a
//! [`Version`]; `fmi2::library` and `fmi3::library` name theirs.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use crate::archive::{Archive, model_description_xml};

/// Which interface an instance is made for.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Interface {
    CoSimulation,
    ModelExchange,
}

impl Interface {
    pub fn name(self) -> &'static str {
        match self {
            Interface::CoSimulation => "Co-Simulation",
            Interface::ModelExchange => "Model Exchange",
        }
    }
}

/// What one FMI version's library is made of.
pub trait Version {
    /// fmi-sys's function table.
    type Table;
    type ModelDescription;
    /// The `binaries/` folder of this platform.
    const PLATFORM: &'static str;

    /// Loads the table of the library at `path`.
    ///
    /// # Safety
    /// Loading runs the library's initializers: `path` must be an FMU binary.
    unsafe fn open(path: &Path) -> Result<Self::Table, String>;
    fn parse(xml: &str) -> Result<Self::ModelDescription, String>;
    /// The modelIdentifiers of Co-Simulation and Model Exchange, where the FMU offers them.
    fn model_identifiers(md: &Self::ModelDescription) -> [Option<&str>; 2];
    /// The modelIdentifier of `interface`, if the FMU offers it.
    fn model_identifier(md: &Self::ModelDescription, interface: Interface) -> Option<&str> {
        let [co_simulation, model_exchange] = Self::model_identifiers(md);
        match interface {
            Interface::CoSimulation => co_simulation,
            Interface::ModelExchange => model_exchange,
        }
    }
    /// The resources argument of instantiation for an unzipped FMU.
    fn resources(archive: &Archive) -> String;
    /// What instantiation is told of the interface, and an instance keeps.
    type InterfaceArgument: Copy;
    /// The argument that asks for `interface`.
    fn interface_argument(interface: Interface) -> Self::InterfaceArgument;
    /// fmi2FreeInstance or fmi3FreeInstance.
    ///
    /// # Safety
    /// `instance` came from an instantiation of this table's library and is freed once.
    unsafe fn free_instance(table: &Self::Table, instance: *mut std::ffi::c_void);
}

/// A loaded library and its model description.
pub struct Library<V: Version> {
    /// The C function table.
    pub table: V::Table,
    pub md: V::ModelDescription,
    /// What instantiation is given as the resources folder.
    pub resources: String,
    pub path: PathBuf,
    /// The unzipped FMU the library was loaded from, if it was: kept as long as the library.
    _archive: Option<Archive>,
}

// SAFETY: the table is function pointers plus the library handle; calling them is governed by
// the instances' own rules (one thread at a time per instance).
unsafe impl<V: Version> Send for Library<V> {}
unsafe impl<V: Version> Sync for Library<V> {}

impl<V: Version> Library<V> {
    /// Loads the shared library at `path` for the model described by `md`.
    ///
    /// # Safety
    /// Loading runs the library's initializers: `path` must be an FMU binary.
    pub unsafe fn load(
        path: &Path,
        md: V::ModelDescription,
        resources: String,
    ) -> Result<Self, String> {
        // SAFETY: the caller's contract.
        let table =
            unsafe { V::open(path) }.map_err(|e| format!("cannot load {}: {e}", path.display()))?;
        Ok(Self {
            table,
            md,
            resources,
            path: path.to_path_buf(),
            _archive: None,
        })
    }

    /// Loads the shared library at `binary` for the model described in the FMU archive
    /// `fmu` (read without unzipping it).
    ///
    /// # Safety
    /// As [`Library::load`].
    pub unsafe fn load_described(
        binary: &Path,
        fmu: &Path,
        resources: String,
    ) -> Result<Self, String> {
        let md = V::parse(&model_description_xml(fmu)?)
            .map_err(|e| format!("{}: {e}", fmu.display()))?;
        // SAFETY: the caller's contract.
        unsafe { Self::load(binary, md, resources) }
    }

    /// Unzips the FMU at `path` and loads its binary of `interface` for this platform.
    pub fn import(path: &Path, interface: Interface) -> Result<Arc<Self>, String> {
        let archive = Archive::unzip(path)?;
        let md = V::parse(&archive.model_description_xml()?)
            .map_err(|e| format!("{}: {e}", path.display()))?;
        let id = V::model_identifier(&md, interface)
            .ok_or_else(|| format!("{} does not support {}", path.display(), interface.name()))?;
        let binary = archive.binary(V::PLATFORM, id);
        let resources = V::resources(&archive);
        // SAFETY: the FMU's own binary for this platform.
        let mut lib = unsafe { Self::load(&binary, md, resources) }?;
        lib._archive = Some(archive);
        Ok(Arc::new(lib))
    }
}

/// `version!(Name, Table, ModelDescription, PLATFORM, |archive| resources,
/// InterfaceArgument = |interface| argument, FreeInstance)`: the [`Version`] of one FMI
/// version, whose model description has `co_simulation` and `model_exchange` elements with a
/// `model_identifier` each.
macro_rules! version {
    (
        $name:ident,
        $table:ty,
        $md:ty,
        $platform:expr,
        |$archive:ident| $resources:expr,
        $interface:ty = |$asked:ident| $argument:expr,
        $free:ident
    ) => {
        impl $crate::library::Version for $name {
            type Table = $table;
            type ModelDescription = $md;
            type InterfaceArgument = $interface;
            const PLATFORM: &'static str = $platform;

            unsafe fn open(path: &std::path::Path) -> Result<$table, String> {
                // SAFETY: the caller's contract.
                unsafe { <$table>::new(path) }.map_err(|e| e.to_string())
            }
            fn parse(xml: &str) -> Result<$md, String> {
                <$md>::parse(xml)
            }
            fn model_identifiers(md: &$md) -> [Option<&str>; 2] {
                let cs = md
                    .co_simulation
                    .as_ref()
                    .map(|cs| cs.model_identifier.as_str());
                [
                    cs,
                    md.model_exchange
                        .as_ref()
                        .map(|me| me.model_identifier.as_str()),
                ]
            }
            fn resources($archive: &$crate::archive::Archive) -> String {
                $resources
            }
            fn interface_argument($asked: $crate::library::Interface) -> $interface {
                $argument
            }
            unsafe fn free_instance(table: &$table, instance: *mut std::ffi::c_void) {
                // SAFETY: the caller's contract.
                unsafe { table.$free(instance) }
            }
        }
    };
}
