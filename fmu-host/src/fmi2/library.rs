//! The FMI 2.0 library: fmi-sys's `Fmi2Binding`, the FMI 2.0 model description, the
//! `binaries/linux64` (`win64`) folder and the resources folder as a file URI; and the
//! fmi2Type of each interface.

use fmi_sys::fmi2::{Fmi2Binding, fmi2Type, fmi2Type_fmi2CoSimulation, fmi2Type_fmi2ModelExchange};

use crate::archive::FMI2_PLATFORM;
use crate::fmi2::model_description::ModelDescription;
use crate::library::Interface;

/// FMI 2.0 as a [`Version`](crate::library::Version).
#[derive(Clone, Copy, Debug)]
pub struct Fmi2;

/// A loaded FMI 2.0 library.
pub type Library = crate::library::Library<Fmi2>;

version!(
    Fmi2,
    Fmi2Binding,
    ModelDescription,
    FMI2_PLATFORM,
    |archive| archive.resource_uri(),
    fmi2Type = |interface| interface.fmu_type(),
    fmi2FreeInstance
);

impl Interface {
    /// The fmi2Type fmi2Instantiate takes.
    pub fn fmu_type(self) -> fmi2Type {
        match self {
            Interface::CoSimulation => fmi2Type_fmi2CoSimulation,
            Interface::ModelExchange => fmi2Type_fmi2ModelExchange,
        }
    }
}
