//! The parts of an FMI 2.0 modelDescription.xml an importer acts on (FMI 2.0 section 2.2): the
//! GUID, the interfaces with their model identifiers and capability flags, the default
//! experiment, the scalar variables, the outputs' dependencies (ModelStructure/Outputs) and the
//! continuous states (ModelStructure/Derivatives), read with quick-xml.

use crate::fmi2::library::Fmi2;
use crate::variable::{AttributeValue, Schema, first_unknown_vr, named};
pub use crate::variable::{Initial, Variability};
use crate::xml_elements::{Attributes, Element, walk};

attribute_values! {
    /// The base type of a scalar variable (its type element).
    VarType { Real = "Real", Integer = "Integer", Enumeration = "Enumeration", Boolean = "Boolean", String = "String" }
}

attribute_values! {
    /// The `causality` attribute (default `local`).
    Causality { Parameter = "parameter", CalculatedParameter = "calculatedParameter", Input = "input", Output = "output", Local = "local", Independent = "independent" }
}

impl Schema for Fmi2 {
    type Type = VarType;
    type Causality = Causality;
    /// `continuous`, whatever the type (FMI 2.0 section 2.2.7).
    fn default_variability(_: VarType) -> Variability {
        Variability::Continuous
    }
}

/// A scalar variable.
pub type Variable = crate::variable::Variable<Fmi2>;

impl Variable {
    pub fn is_real(&self) -> bool {
        self.ty == VarType::Real
    }

    /// Accessed through fmi2Get/SetInteger (Integer and Enumeration).
    pub fn is_integer_access(&self) -> bool {
        matches!(self.ty, VarType::Integer | VarType::Enumeration)
    }

    /// The start value of a Real (xs:double, INF and -INF included).
    pub fn real_start(&self) -> Option<f64> {
        if self.ty != VarType::Real {
            return None;
        }
        self.start.as_deref().and_then(|s| s.trim().parse().ok())
    }
}

/// The `<CoSimulation>` element.
#[derive(Clone, Debug, Default)]
pub struct CoSimulation {
    pub model_identifier: String,
    pub can_interpolate_inputs: bool,
    pub max_output_derivative_order: u32,
    pub can_get_and_set_fmu_state: bool,
}

/// The `<ModelExchange>` element.
#[derive(Clone, Debug, Default)]
pub struct ModelExchange {
    pub model_identifier: String,
    pub can_get_and_set_fmu_state: bool,
}

/// The `<DefaultExperiment>` element.
#[derive(Clone, Debug, Default)]
pub struct DefaultExperiment {
    /// startTime [s].
    pub start_time: Option<f64>,
    /// stopTime [s].
    pub stop_time: Option<f64>,
    /// The relative tolerance.
    pub tolerance: Option<f64>,
    /// stepSize [s]: the communication step a Co-Simulation master is advised to take.
    pub step_size: Option<f64>,
}

/// What modelDescription.xml declares.
#[derive(Clone, Debug, Default)]
pub struct ModelDescription {
    /// fmiVersion ("2.0").
    pub fmi_version: String,
    pub model_name: String,
    /// The GUID fmi2Instantiate is to be given.
    pub guid: String,
    /// numberOfEventIndicators (0 when absent).
    pub number_of_event_indicators: usize,
    /// None when the FMU does not support the interface.
    pub co_simulation: Option<CoSimulation>,
    pub model_exchange: Option<ModelExchange>,
    pub default_experiment: DefaultExperiment,
    /// In declaration order (position i has index i + 1 in ModelStructure).
    pub variables: Vec<Variable>,
    /// ModelStructure/Outputs, in their order.
    pub outputs: Vec<Unknown>,
    /// ModelStructure/Derivatives: the 1-based indices of the state derivatives.
    pub derivatives: Vec<usize>,
}

/// An `<Unknown>` of ModelStructure: the variable's 1-based index and the 1-based indices of
/// the knowns it depends on (FMI 2.0 section 2.2.8). None: the attribute is absent, so it may
/// depend on every known.
#[derive(Clone, Debug, Default)]
pub struct Unknown {
    pub index: usize,
    pub dependencies: Option<Vec<usize>>,
}

impl ModelDescription {
    /// Parses the text of a modelDescription.xml.
    pub fn parse(xml: &str) -> Result<Self, String> {
        let mut md = Self::default();
        // the variable whose type element comes next, and the ModelStructure list we are in
        let mut open_variable: Option<Attributes> = None;
        let mut in_derivatives = false;
        let mut in_outputs = false;
        walk(xml, |element| {
            match element {
                Element::Open {
                    name: element,
                    attributes: a,
                    empty,
                } => match element {
                    "fmiModelDescription" => {
                        md.fmi_version = a.required(element, "fmiVersion")?.to_owned();
                        md.model_name = a.required(element, "modelName")?.to_owned();
                        md.guid = a.required(element, "guid")?.to_owned();
                        md.number_of_event_indicators =
                            a.number("numberOfEventIndicators")?.unwrap_or(0);
                    }
                    "CoSimulation" => {
                        md.co_simulation = Some(CoSimulation {
                            model_identifier: a.required(element, "modelIdentifier")?.to_owned(),
                            can_interpolate_inputs: a.flag("canInterpolateInputs"),
                            max_output_derivative_order: a
                                .number("maxOutputDerivativeOrder")?
                                .unwrap_or(0),
                            can_get_and_set_fmu_state: a.flag("canGetAndSetFMUstate"),
                        })
                    }
                    "ModelExchange" => {
                        md.model_exchange = Some(ModelExchange {
                            model_identifier: a.required(element, "modelIdentifier")?.to_owned(),
                            can_get_and_set_fmu_state: a.flag("canGetAndSetFMUstate"),
                        })
                    }
                    "DefaultExperiment" => {
                        md.default_experiment = DefaultExperiment {
                            start_time: a.number("startTime")?,
                            stop_time: a.number("stopTime")?,
                            tolerance: a.number("tolerance")?,
                            step_size: a.number("stepSize")?,
                        }
                    }
                    "ScalarVariable" => {
                        if empty {
                            return Err(untyped(&a));
                        }
                        open_variable = Some(a);
                    }
                    "Derivatives" => in_derivatives = !empty,
                    "Outputs" => in_outputs = !empty,
                    "Unknown" if in_derivatives => md
                        .derivatives
                        .push(a.number("index")?.ok_or("<Unknown> without an index")?),
                    "Unknown" if in_outputs => md.outputs.push(unknown(&a)?),
                    _ => {
                        if let Some(v) = open_variable.take() {
                            let ty = VarType::parse("type element", element)?;
                            md.variables
                                .push(Variable::read("ScalarVariable", &v, ty, &a)?);
                        }
                    }
                },
                Element::Close("Derivatives") => in_derivatives = false,
                Element::Close("Outputs") => in_outputs = false,
                Element::Close("ScalarVariable") => {
                    if let Some(v) = open_variable.take() {
                        return Err(untyped(&v));
                    }
                }
                Element::Close(_) => {}
            }
            Ok(())
        })?;
        Ok(md)
    }

    /// The variable called `name`.
    pub fn variable(&self, name: &str) -> Option<&Variable> {
        named(&self.variables, name)
    }

    /// The variables `f` picks, in declaration order.
    pub fn filter(&self, f: impl Fn(&Variable) -> bool) -> Vec<&Variable> {
        self.variables.iter().filter(|v| f(v)).collect()
    }

    /// The value references of every Real variable, in declaration order.
    pub fn real_vrs(&self) -> Vec<u32> {
        self.variables
            .iter()
            .filter(|v| v.is_real())
            .map(|v| v.vr)
            .collect()
    }

    /// One past the largest value reference: the first unknown one.
    pub fn unknown_vr(&self) -> u32 {
        first_unknown_vr(&self.variables)
    }

    /// The number of continuous states.
    pub fn number_of_states(&self) -> usize {
        self.derivatives.len()
    }
}

fn unknown(a: &Attributes) -> Result<Unknown, String> {
    let index = a.number("index")?.ok_or("<Unknown> without an index")?;
    let dependencies = a
        .get("dependencies")
        .map(|text| {
            text.split_whitespace()
                .map(|k| {
                    k.parse()
                        .map_err(|_| format!("<Unknown index=\"{index}\">: dependencies=\"{text}\" is not a list of indices"))
                })
                .collect::<Result<Vec<usize>, String>>()
        })
        .transpose()?;
    Ok(Unknown {
        index,
        dependencies,
    })
}

fn untyped(a: &Attributes) -> String {
    format!(
        "<ScalarVariable name=\"{}\"> without a type element",
        a.get("name").unwrap_or_default()
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    const XML: &str = r#"<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="m" guid="{g}" numberOfEventIndicators="2">
  <ModelExchange modelIdentifier="m_me"/>
  <CoSimulation modelIdentifier="m_cs" canInterpolateInputs="true" maxOutputDerivativeOrder="1"/>
  <DefaultExperiment startTime="0" stopTime="3" stepSize="1e-3"/>
  <ModelVariables>
    <ScalarVariable name="x" valueReference="0" causality="output" initial="exact"><Real start="1.5"/></ScalarVariable>
    <ScalarVariable name="der(x)" valueReference="1"><Real derivative="1"/></ScalarVariable>
    <ScalarVariable name="uMax" valueReference="2" causality="parameter" variability="tunable"><Real start="INF"/></ScalarVariable>
    <ScalarVariable name="mode" valueReference="3" variability="discrete"><Enumeration declaredType="M" start="1"/></ScalarVariable>
    <ScalarVariable name="on" valueReference="4" causality="input" variability="discrete"><Boolean start="true"/></ScalarVariable>
    <ScalarVariable name="a &amp; b" valueReference="5" causality="parameter" variability="fixed"><String start="s"/></ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs><Unknown index="1"/></Outputs>
    <Derivatives><Unknown index="2"/></Derivatives>
    <InitialUnknowns><Unknown index="1"/></InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>"#;

    #[test]
    fn reads_the_header_interfaces_and_experiment() {
        let md = ModelDescription::parse(XML).unwrap();
        assert_eq!(
            (md.fmi_version.as_str(), md.model_name.as_str()),
            ("2.0", "m")
        );
        assert_eq!(md.guid, "{g}");
        assert_eq!(md.number_of_event_indicators, 2);
        let cs = md.co_simulation.as_ref().unwrap();
        assert_eq!(cs.model_identifier, "m_cs");
        assert!(cs.can_interpolate_inputs);
        assert_eq!(cs.max_output_derivative_order, 1);
        assert_eq!(md.model_exchange.as_ref().unwrap().model_identifier, "m_me");
        assert_eq!(md.default_experiment.step_size, Some(1e-3));
        assert_eq!(md.default_experiment.tolerance, None);
    }

    #[test]
    fn reads_the_outputs_dependencies() {
        let md = ModelDescription::parse(XML).unwrap();
        assert_eq!(md.outputs.len(), 1);
        assert_eq!(
            (md.outputs[0].index, md.outputs[0].dependencies.as_ref()),
            (1, None)
        );
        let listed = XML.replace(
            r#"<Outputs><Unknown index="1"/></Outputs>"#,
            r#"<Outputs><Unknown index="1" dependencies="5 2"/><Unknown index="2" dependencies=""/></Outputs>"#,
        );
        let md = ModelDescription::parse(&listed).unwrap();
        let deps: Vec<_> = md.outputs.iter().map(|o| o.dependencies.clone()).collect();
        assert_eq!(deps, [Some(vec![5, 2]), Some(vec![])]);
        let bad = XML.replace(
            r#"<Unknown index="1"/></Outputs>"#,
            r#"<Unknown index="1" dependencies="x"/></Outputs>"#,
        );
        assert!(
            ModelDescription::parse(&bad)
                .unwrap_err()
                .contains("dependencies=\"x\"")
        );
    }

    #[test]
    fn reads_variables_with_the_standard_defaults() {
        let md = ModelDescription::parse(XML).unwrap();
        let names: Vec<&str> = md.variables.iter().map(|v| v.name.as_str()).collect();
        assert_eq!(names, ["x", "der(x)", "uMax", "mode", "on", "a & b"]);
        let der = md.variable("der(x)").unwrap();
        assert_eq!(der.causality, Causality::Local);
        assert_eq!(der.variability, Variability::Continuous);
        assert_eq!(md.variable("x").unwrap().real_start(), Some(1.5));
        assert_eq!(
            md.variable("uMax").unwrap().real_start(),
            Some(f64::INFINITY)
        );
        assert_eq!(md.variable("mode").unwrap().ty, VarType::Enumeration);
        assert!(md.variable("mode").unwrap().is_integer_access());
        assert_eq!(md.variable("on").unwrap().causality, Causality::Input);
        assert_eq!(
            md.variable("a & b").unwrap().variability,
            Variability::Fixed
        );
        assert_eq!(md.derivatives, [2]);
        assert_eq!(md.number_of_states(), 1);
        assert_eq!(md.unknown_vr(), 6);
    }

    #[test]
    fn refuses_unknown_attribute_values_and_missing_types() {
        let bad = XML.replace("causality=\"output\"", "causality=\"out\"");
        assert!(
            ModelDescription::parse(&bad)
                .unwrap_err()
                .contains("causality=\"out\"")
        );
        let untyped = XML.replace(
            "<Real derivative=\"1\"/></ScalarVariable>",
            "</ScalarVariable>",
        );
        assert!(ModelDescription::parse(&untyped).is_err());
        assert!(ModelDescription::parse("<a/>").is_err());
    }
}
