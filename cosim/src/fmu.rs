//! One FMI 2.0 FMU imported for Co-Simulation or Model Exchange (through `fmu-host`): its
//! modelDescription's variables by name, the capabilities the loops use, and its instances.

use std::collections::HashMap;
use std::path::Path;
use std::sync::Arc;

use fmu_host::fmi2::checked::CheckedInstance;
use fmu_host::fmi2::library::Library;
use fmu_host::fmi2::model_description::{self, Causality, Variability};
use fmu_host::library::Interface;

/// The FMI 2.0 type a variable is exchanged as (an Enumeration as an Integer).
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
    pub variability: Variability,
    /// Whether setting an input may change its value: false only for an output whose
    /// ModelStructure/Outputs entry lists its dependencies and none of them is an input.
    pub feeds_through: bool,
}

/// An imported (unzipped, parsed, loaded) FMU.
pub struct Fmu {
    lib: Arc<Library>,
    /// The role in the loop, used in messages ("controller", "plant").
    pub role: String,
    pub model_name: String,
    pub interface: Interface,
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
    /// Unzips, parses and loads the FMU at `path` for `interface`.
    pub fn load(path: impl AsRef<Path>, role: &str, interface: Interface) -> Result<Self, String> {
        let lib = Library::import(path.as_ref(), interface)
            .map_err(|e| format!("{role}: cannot import {e}"))?;
        let md = &lib.md;
        let (can_interpolate_inputs, max_output_derivative_order) = match interface {
            Interface::CoSimulation => md.co_simulation.as_ref().map_or((false, 0), |cs| {
                (cs.can_interpolate_inputs, cs.max_output_derivative_order)
            }),
            Interface::ModelExchange => (false, 0),
        };
        let feeds_through = |index: usize| {
            md.outputs
                .iter()
                .find(|o| o.index == index)
                .is_none_or(|o| {
                    o.dependencies.as_ref().is_none_or(|deps| {
                        deps.iter().any(|&k| {
                            md.variables
                                .get(k.wrapping_sub(1))
                                .is_none_or(|d| d.causality == Causality::Input)
                        })
                    })
                })
        };
        let vars = md
            .variables
            .iter()
            .enumerate()
            .map(|(position, v)| {
                let ty = match v.ty {
                    model_description::VarType::Real => VarType::Real,
                    model_description::VarType::Integer
                    | model_description::VarType::Enumeration => VarType::Integer,
                    model_description::VarType::Boolean => VarType::Boolean,
                    model_description::VarType::String => VarType::String,
                };
                let var = Var {
                    name: v.name.clone(),
                    vr: v.vr,
                    ty,
                    causality: v.causality,
                    variability: v.variability,
                    feeds_through: feeds_through(position + 1),
                };
                (v.name.clone(), var)
            })
            .collect();
        Ok(Self {
            role: role.to_owned(),
            model_name: md.model_name.clone(),
            interface,
            can_interpolate_inputs,
            max_output_derivative_order,
            states: md.number_of_states(),
            event_indicators: md.number_of_event_indicators,
            vars,
            lib,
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
    pub fn instantiate(&self, instance_name: &str) -> Result<CheckedInstance, String> {
        CheckedInstance::instantiate(self.lib.clone(), &self.role, instance_name, self.interface)
    }
}
