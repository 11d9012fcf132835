//! Loads and drives FMI 2.0 and FMI 3.0 FMUs from Rust, for the native runner (`cosim`), the
//! benchmarks (`bench`) and the reliability harnesses (`reliability`):
//!
//! - [`archive`]: an .fmu unzipped into a private temporary directory (binaries, resources);
//! - [`status`]: the status values both versions share; [`log_capture`]: where an instance's
//!   logger callback records, whichever version calls it;
//! - [`variable`]: a model variable as both versions declare it, read with the defaults;
//! - [`fmi2::model_description`]: what modelDescription.xml declares, read with quick-xml;
//! - [`fmi2::library`]: a loaded shared library with its C function table (fmi-sys's
//!   `Fmi2Binding`) and its model description;
//! - [`instance`]: what an instance of either version holds, made and freed alike;
//! - [`fmi2::instance`] and [`fmi2::me_calls`]: an instance and the fmi2* calls of
//!   Co-Simulation and Model Exchange, each returning the FMU's status unchecked;
//! - [`fmi2::checked`]: the same calls for a master, as `Result`s whose error sentence holds
//!   what the FMU logged;
//! - [`fmi2::logger`]: the callbacks, with a logger that records each instance's messages in
//!   that instance's own capture (its componentEnvironment);
//! - [`fmi3`]: the same for FMI 3.0 (fmi-sys's `Fmi3Binding`; the model description's arrays
//!   and structural parameters; configuration, event and step mode; a Rust logMessage
//!   callback recording into the instance's capture, its instanceEnvironment).
//!
//! Why not the `fmi` crate (rust-fmi 0.8): its instances own their component and free it when
//! dropped, take typed arguments and keep FMU states as handles of their own, so the calls the
//! reliability harnesses make on purpose (on a freed instance, with another instance's or a
//! forged FMU state, with a NULL component, slices of the wrong length) cannot be expressed
//! through it; its logger hands every message to the process-wide `log` logger, so messages
//! cannot be told apart per instance when two instances share a name or a thread; and its
//! model description types are not the ones the masters here need (tunable parameters,
//! `initial`, the ModelStructure's derivatives). It would add a second XML reader beside
//! quick-xml. Its foundation, fmi-sys (the C headers' bindings and the function table), is
//! what this crate is built on.

// The FMU-state calls take any state pointer and leave the check to the FMU (FMI 2.0 requires
// an FMU to refuse foreign and freed states; the harnesses test that it does).
#![allow(clippy::not_unsafe_ptr_arg_deref)]

#[macro_use]
mod calls;
#[macro_use]
pub mod variable;
#[macro_use]
pub mod library;
pub mod archive;
pub mod fmi2;
pub mod fmi3;
pub mod instance;
pub mod log_capture;
pub mod status;
mod xml_elements;
