//! The FMI 3.0 library: fmi-sys's `Fmi3Binding`, the FMI 3.0 model description, the
//! platform-tuple folder (`binaries/x86_64-linux`) and the resources folder as a path (FMI 3.0
//! section 2.3.1). A library that exports both versions may be loaded as an FMI 2.0 library
//! too: the system loads it once, so both tables reach the same instances.

use fmi_sys::fmi3::Fmi3Binding;

use crate::archive::FMI3_PLATFORM;
use crate::fmi3::model_description::ModelDescription;
use crate::library::Interface;

/// FMI 3.0 as a [`Version`](crate::library::Version).
#[derive(Clone, Copy, Debug)]
pub struct Fmi3;

/// A loaded FMI 3.0 library.
pub type Library = crate::library::Library<Fmi3>;

version!(
    Fmi3,
    Fmi3Binding,
    ModelDescription,
    FMI3_PLATFORM,
    |archive| format!("{}/", archive.dir().join("resources").display()),
    Interface = |interface| interface,
    fmi3FreeInstance
);
