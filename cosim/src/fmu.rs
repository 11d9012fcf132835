//! One FMI 2.0 FMU, imported for Co-Simulation or Model Exchange: its modelDescription's
//! variables by name, and instances driven through the raw C functions of its shared library
//! (the calls both interfaces share; the Model Exchange ones are in `me_calls`).
//!
//! The `unsafe` of this crate is the calls into the FMU's C API (here and in `me_calls`) and
//! the calls into CVODE (`cvode`).

use std::collections::HashMap;
use std::ffi::CString;
use std::path::Path;

use fmi::fmi2::binding::{self, Fmi2Binding};
use fmi::fmi2::import::Fmi2Import;
use fmi::fmi2::schema::{Causality, ScalarVariableElement, Variability};
use fmi::traits::FmiImport;

use crate::log_capture;

/// FMI 2.0 base type of a variable (an Enumeration is exchanged as an Integer).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum VarType {
    Real,
    Integer,
    Boolean,
    String,
}

/// A variable of the modelDescription.
#[derive(Clone, Debug)]
pub struct Var {
    pub name: String,
    pub vr: u32,
    pub ty: VarType,
    pub causality: Causality,
    pub variability: Option<Variability>,
}

/// Which FMI 2.0 interface an FMU is imported for.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Interface {
    CoSimulation,
    ModelExchange,
}

/// An imported (unzipped, parsed) FMU.
pub struct Fmu {
    import: Fmi2Import,
    /// The role in the loop, used in messages ("controller", "plant").
    pub role: String,
    pub model_name: String,
    pub interface: Interface,
    model_identifier: String,
    vars: HashMap<String, Var>,
    /// Co-Simulation: canInterpolateInputs (false in Model Exchange).
    pub can_interpolate_inputs: bool,
    /// Co-Simulation: maxOutputDerivativeOrder (0 in Model Exchange).
    pub max_output_derivative_order: u32,
    /// Model Exchange: the number of continuous states (ModelStructure/Derivatives).
    pub states: usize,
    /// Model Exchange: numberOfEventIndicators.
    pub event_indicators: usize,
}

impl Fmu {
    /// Unzips and parses the FMU at `path` for `interface`.
    pub fn load(path: impl AsRef<Path>, role: &str, interface: Interface) -> Result<Self, String> {
        let path = path.as_ref();
        let import = fmi::import::from_path::<Fmi2Import>(path)
            .map_err(|e| format!("{role}: cannot import {}: {e}", path.display()))?;
        let md = import.model_description();
        let (model_identifier, can_interpolate_inputs, max_output_derivative_order) =
            match interface {
                Interface::CoSimulation => {
                    let cs = md.co_simulation.as_ref().ok_or_else(|| {
                        format!("{role}: {} does not support Co-Simulation", path.display())
                    })?;
                    (
                        cs.model_identifier.clone(),
                        cs.can_interpolate_inputs.unwrap_or(false),
                        cs.max_output_derivative_order.unwrap_or(0),
                    )
                }
                Interface::ModelExchange => {
                    let me = md.model_exchange.as_ref().ok_or_else(|| {
                        format!("{role}: {} does not support Model Exchange", path.display())
                    })?;
                    (me.model_identifier.clone(), false, 0)
                }
            };
        let vars = md
            .get_model_variables()
            .map(|v| {
                let ty = match v.elem {
                    ScalarVariableElement::Real(_) => VarType::Real,
                    ScalarVariableElement::Integer(_) | ScalarVariableElement::Enumeration => {
                        VarType::Integer
                    }
                    ScalarVariableElement::Boolean(_) => VarType::Boolean,
                    ScalarVariableElement::String => VarType::String,
                };
                let var = Var {
                    name: v.name.clone(),
                    vr: v.value_reference,
                    ty,
                    causality: v.causality.clone(),
                    variability: v.variability,
                };
                (v.name.clone(), var)
            })
            .collect();
        Ok(Self {
            role: role.to_owned(),
            model_name: md.model_name.clone(),
            interface,
            model_identifier,
            can_interpolate_inputs,
            max_output_derivative_order,
            states: md.num_states(),
            event_indicators: md.num_event_indicators(),
            vars,
            import,
        })
    }

    /// The variable called `name`, or a message naming the FMU and the variable.
    pub fn var(&self, name: &str) -> Result<&Var, String> {
        self.vars.get(name).ok_or_else(|| {
            format!(
                "{} ({}) has no variable {name:?}",
                self.role, self.model_name
            )
        })
    }

    /// A new instance named `instance_name`, of the interface the FMU was imported for.
    pub fn instantiate(&self, instance_name: &str) -> Result<Instance, String> {
        log_capture::install();
        let lib = self
            .import
            .binding(&self.model_identifier)
            .map_err(|e| format!("{}: cannot load its shared library: {e}", self.role))?;
        let callbacks = Box::<fmi::fmi2::CallbackFunctions>::default();
        let name = CString::new(instance_name).map_err(|e| e.to_string())?;
        let guid = CString::new(self.import.model_description().guid.as_bytes())
            .map_err(|e| e.to_string())?;
        let resources = CString::new(self.import.canonical_resource_path_string())
            .map_err(|e| e.to_string())?;
        let fmu_type = match self.interface {
            Interface::CoSimulation => binding::fmi2Type_fmi2CoSimulation,
            Interface::ModelExchange => binding::fmi2Type_fmi2ModelExchange,
        };
        // SAFETY: NUL-terminated strings that outlive the call, and a callbacks struct that
        // lives as long as the instance (boxed, moved into the Instance, freed after it).
        let c = unsafe {
            lib.fmi2Instantiate(
                name.as_ptr(),
                fmu_type,
                guid.as_ptr(),
                resources.as_ptr(),
                &*callbacks as *const _ as *const binding::fmi2CallbackFunctions,
                0,
                0,
            )
        };
        if c.is_null() {
            return Err(failure(
                &self.role,
                instance_name,
                "fmi2Instantiate returned NULL".into(),
            ));
        }
        Ok(Instance {
            lib,
            c,
            role: self.role.clone(),
            name: instance_name.to_owned(),
            _callbacks: callbacks,
        })
    }
}

/// An error sentence: what failed, and what the FMU logged about it.
fn failure(role: &str, instance: &str, what: String) -> String {
    let said = log_capture::problems_of(instance);
    if said.is_empty() {
        format!("{role}: {what}")
    } else {
        format!("{role}: {what}: {}", said.join(" | "))
    }
}

/// An instance (a Co-Simulation slave or a Model Exchange model). Every call returns `Err`
/// with a sentence (the call, its status and the FMU's logged messages) unless the status is
/// fmi2OK or fmi2Warning.
pub struct Instance {
    pub(crate) lib: Fmi2Binding,
    pub(crate) c: binding::fmi2Component,
    role: String,
    name: String,
    _callbacks: Box<fmi::fmi2::CallbackFunctions>,
}

// SAFETY: FMI 2.0 requires only that calls on one instance are not concurrent; an Instance is
// called through `&mut self` alone, so moving it to another thread between calls is sound
// (importers such as fmpy do the same). Its callbacks struct has no thread affinity.
unsafe impl Send for Instance {}

const STATUS: [&str; 6] = ["OK", "Warning", "Discard", "Error", "Fatal", "Pending"];

/// Whether an instance that returned this status is beyond fmi2Reset (only
/// fmi2FreeInstance is allowed after fmi2Fatal).
pub fn is_fatal(message: &str) -> bool {
    message.contains("returned Fatal")
}

impl Instance {
    #[inline]
    pub(crate) fn check(
        &self,
        status: binding::fmi2Status,
        what: impl FnOnce() -> String,
    ) -> Result<(), String> {
        if status == binding::fmi2Status_fmi2OK || status == binding::fmi2Status_fmi2Warning {
            Ok(())
        } else {
            let s = STATUS
                .get(status as usize)
                .copied()
                .unwrap_or("an unknown status");
            Err(failure(
                &self.role,
                &self.name,
                format!("{} returned {s}", what()),
            ))
        }
    }

    /// fmi2SetupExperiment with the start time, an optional stop time and an optional
    /// tolerance (Model Exchange: the importer's relative tolerance).
    pub fn setup_experiment(
        &mut self,
        t0: f64,
        stop: Option<f64>,
        tolerance: Option<f64>,
    ) -> Result<(), String> {
        // SAFETY: a live component of this library.
        let s = unsafe {
            self.lib.fmi2SetupExperiment(
                self.c,
                tolerance.is_some() as i32,
                tolerance.unwrap_or(0.0),
                t0,
                stop.is_some() as i32,
                stop.unwrap_or(0.0),
            )
        };
        self.check(s, || "fmi2SetupExperiment".into())
    }

    pub fn enter_initialization_mode(&mut self) -> Result<(), String> {
        // SAFETY: a live component.
        let s = unsafe { self.lib.fmi2EnterInitializationMode(self.c) };
        self.check(s, || "fmi2EnterInitializationMode".into())
    }

    pub fn exit_initialization_mode(&mut self) -> Result<(), String> {
        // SAFETY: a live component.
        let s = unsafe { self.lib.fmi2ExitInitializationMode(self.c) };
        self.check(s, || "fmi2ExitInitializationMode".into())
    }

    pub fn reset(&mut self) -> Result<(), String> {
        // SAFETY: a live component.
        let s = unsafe { self.lib.fmi2Reset(self.c) };
        self.check(s, || "fmi2Reset".into())
    }

    #[inline]
    pub fn set_real(&mut self, vrs: &[u32], vals: &[f64]) -> Result<(), String> {
        assert_eq!(vrs.len(), vals.len());
        // SAFETY: two slices of equal length.
        let s = unsafe {
            self.lib
                .fmi2SetReal(self.c, vrs.as_ptr(), vrs.len(), vals.as_ptr())
        };
        self.check(s, || format!("fmi2SetReal(vr {vrs:?} = {vals:?})"))
    }

    #[inline]
    pub fn get_real(&mut self, vrs: &[u32], vals: &mut [f64]) -> Result<(), String> {
        assert_eq!(vrs.len(), vals.len());
        // SAFETY: two slices of equal length.
        let s = unsafe {
            self.lib
                .fmi2GetReal(self.c, vrs.as_ptr(), vrs.len(), vals.as_mut_ptr())
        };
        self.check(s, || format!("fmi2GetReal(vr {vrs:?})"))
    }

    #[inline]
    pub fn set_integer(&mut self, vrs: &[u32], vals: &[i32]) -> Result<(), String> {
        assert_eq!(vrs.len(), vals.len());
        // SAFETY: two slices of equal length.
        let s = unsafe {
            self.lib
                .fmi2SetInteger(self.c, vrs.as_ptr(), vrs.len(), vals.as_ptr())
        };
        self.check(s, || format!("fmi2SetInteger(vr {vrs:?} = {vals:?})"))
    }

    #[inline]
    pub fn get_integer(&mut self, vrs: &[u32], vals: &mut [i32]) -> Result<(), String> {
        assert_eq!(vrs.len(), vals.len());
        // SAFETY: two slices of equal length.
        let s = unsafe {
            self.lib
                .fmi2GetInteger(self.c, vrs.as_ptr(), vrs.len(), vals.as_mut_ptr())
        };
        self.check(s, || format!("fmi2GetInteger(vr {vrs:?})"))
    }

    /// fmi2SetBoolean; values are fmi2Boolean (0 or 1).
    #[inline]
    pub fn set_boolean(&mut self, vrs: &[u32], vals: &[i32]) -> Result<(), String> {
        assert_eq!(vrs.len(), vals.len());
        // SAFETY: two slices of equal length.
        let s = unsafe {
            self.lib
                .fmi2SetBoolean(self.c, vrs.as_ptr(), vrs.len(), vals.as_ptr())
        };
        self.check(s, || format!("fmi2SetBoolean(vr {vrs:?} = {vals:?})"))
    }

    #[inline]
    pub fn get_boolean(&mut self, vrs: &[u32], vals: &mut [i32]) -> Result<(), String> {
        assert_eq!(vrs.len(), vals.len());
        // SAFETY: two slices of equal length.
        let s = unsafe {
            self.lib
                .fmi2GetBoolean(self.c, vrs.as_ptr(), vrs.len(), vals.as_mut_ptr())
        };
        self.check(s, || format!("fmi2GetBoolean(vr {vrs:?})"))
    }

    pub fn set_string(&mut self, vr: u32, val: &str) -> Result<(), String> {
        let v = CString::new(val).map_err(|e| e.to_string())?;
        let p = v.as_ptr();
        // SAFETY: one value reference and one NUL-terminated string that outlives the call.
        let s = unsafe { self.lib.fmi2SetString(self.c, &vr, 1, &p) };
        self.check(s, || format!("fmi2SetString(vr {vr} = {val:?})"))
    }

    /// fmi2SetRealInputDerivatives of order 1.
    #[inline]
    pub fn set_input_derivatives(
        &mut self,
        vrs: &[u32],
        orders: &[i32],
        vals: &[f64],
    ) -> Result<(), String> {
        assert!(vrs.len() == vals.len() && vrs.len() == orders.len());
        // SAFETY: three slices of equal length.
        let s = unsafe {
            self.lib.fmi2SetRealInputDerivatives(
                self.c,
                vrs.as_ptr(),
                vrs.len(),
                orders.as_ptr(),
                vals.as_ptr(),
            )
        };
        self.check(s, || {
            format!("fmi2SetRealInputDerivatives(vr {vrs:?} = {vals:?})")
        })
    }

    #[inline]
    pub fn get_output_derivatives(
        &mut self,
        vrs: &[u32],
        orders: &[i32],
        vals: &mut [f64],
    ) -> Result<(), String> {
        assert!(vrs.len() == vals.len() && vrs.len() == orders.len());
        // SAFETY: three slices of equal length.
        let s = unsafe {
            self.lib.fmi2GetRealOutputDerivatives(
                self.c,
                vrs.as_ptr(),
                vrs.len(),
                orders.as_ptr(),
                vals.as_mut_ptr(),
            )
        };
        self.check(s, || format!("fmi2GetRealOutputDerivatives(vr {vrs:?})"))
    }

    #[inline]
    pub fn do_step(&mut self, t: f64, h: f64) -> Result<(), String> {
        // SAFETY: a live component.
        let s = unsafe { self.lib.fmi2DoStep(self.c, t, h, 1) };
        self.check(s, || format!("fmi2DoStep(t = {t}, h = {h})"))
    }
}

impl Drop for Instance {
    fn drop(&mut self) {
        // SAFETY: the component came from fmi2Instantiate of this library and is freed once.
        // fmi2Terminate may refuse (e.g. not initialized, or after an error): that is fine,
        // fmi2FreeInstance is allowed in every state.
        unsafe {
            self.lib.fmi2Terminate(self.c);
            self.lib.fmi2FreeInstance(self.c);
        }
    }
}
