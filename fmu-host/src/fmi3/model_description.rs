//! The parts of an FMI 3.0 modelDescription.xml an importer acts on (FMI 3.0 section 2.4):
//! the instantiationToken, the interfaces with their model identifiers and capability flags,
//! the variables with their types, causality, variability, start values and dimensions
//! (structural parameters or fixed sizes), and the ModelStructure's continuous-state
//! derivatives and event indicators, read with quick-xml.

use crate::fmi3::library::Fmi3;
use crate::variable::{AttributeValue, Schema, first_unknown_vr, named};
pub use crate::variable::{Dimension, Initial, Variability};
use crate::xml_elements::{Element, walk};

attribute_values! {
    /// The type elements of FMI 3.0 variables (section 2.4.7).
    VarType {
        Float32 = "Float32", Float64 = "Float64",
        Int8 = "Int8", UInt8 = "UInt8", Int16 = "Int16", UInt16 = "UInt16",
        Int32 = "Int32", UInt32 = "UInt32", Int64 = "Int64", UInt64 = "UInt64",
        Boolean = "Boolean", String = "String", Binary = "Binary",
        Enumeration = "Enumeration", Clock = "Clock",
    }
}

attribute_values! {
    /// The `causality` attribute (default `local`).
    Causality {
        StructuralParameter = "structuralParameter", Parameter = "parameter",
        CalculatedParameter = "calculatedParameter", Input = "input", Output = "output",
        Local = "local", Independent = "independent",
    }
}

impl Schema for Fmi3 {
    type Type = VarType;
    type Causality = Causality;
    /// `continuous` for the Float types, else `discrete` (FMI 3.0 section 2.4.7.4).
    fn default_variability(ty: VarType) -> Variability {
        if matches!(ty, VarType::Float32 | VarType::Float64) {
            Variability::Continuous
        } else {
            Variability::Discrete
        }
    }
}

/// A variable (a scalar or an array).
pub type Variable = crate::variable::Variable<Fmi3>;

impl Variable {
    /// A parameter the importer may set (`parameter` or `structuralParameter`, not fixed
    /// by `constant`).
    pub fn is_settable_parameter(&self) -> bool {
        matches!(
            self.causality,
            Causality::Parameter | Causality::StructuralParameter
        )
    }
}

/// The `<CoSimulation>` element.
#[derive(Clone, Debug, Default)]
pub struct CoSimulation {
    pub model_identifier: String,
    pub has_event_mode: bool,
    pub can_get_and_set_fmu_state: bool,
    pub can_serialize_fmu_state: bool,
}

/// The `<ModelExchange>` element.
#[derive(Clone, Debug, Default)]
pub struct ModelExchange {
    pub model_identifier: String,
    pub can_get_and_set_fmu_state: bool,
    pub can_serialize_fmu_state: bool,
}

/// What modelDescription.xml declares.
#[derive(Clone, Debug, Default)]
pub struct ModelDescription {
    /// fmiVersion ("3.0").
    pub fmi_version: String,
    pub model_name: String,
    /// The instantiationToken fmi3Instantiate* is to be given.
    pub instantiation_token: String,
    /// None when the FMU does not support the interface.
    pub co_simulation: Option<CoSimulation>,
    pub model_exchange: Option<ModelExchange>,
    /// In declaration order.
    pub variables: Vec<Variable>,
    pub structure: ModelStructure,
}

/// The parts of the `<ModelStructure>` element an importer acts on.
#[derive(Clone, Debug, Default)]
pub struct ModelStructure {
    /// The `<ContinuousStateDerivative>` value references.
    pub derivatives: Vec<u32>,
    /// The `<EventIndicator>` value references.
    pub event_indicators: Vec<u32>,
}

impl ModelDescription {
    /// Parses the text of a modelDescription.xml.
    pub fn parse(xml: &str) -> Result<Self, String> {
        let mut md = Self::default();
        let mut in_variables = false;
        walk(xml, |element| {
            let Element::Open {
                name: element,
                attributes: a,
                empty,
            } = element
            else {
                in_variables &= !matches!(element, Element::Close("ModelVariables"));
                return Ok(());
            };
            match element {
                "fmiModelDescription" => {
                    md.fmi_version = a.required(element, "fmiVersion")?.to_owned();
                    md.model_name = a.required(element, "modelName")?.to_owned();
                    md.instantiation_token = a.required(element, "instantiationToken")?.to_owned();
                }
                "CoSimulation" => {
                    md.co_simulation = Some(CoSimulation {
                        model_identifier: a.required(element, "modelIdentifier")?.to_owned(),
                        has_event_mode: a.flag("hasEventMode"),
                        can_get_and_set_fmu_state: a.flag("canGetAndSetFMUState"),
                        can_serialize_fmu_state: a.flag("canSerializeFMUState"),
                    })
                }
                "ModelExchange" => {
                    md.model_exchange = Some(ModelExchange {
                        model_identifier: a.required(element, "modelIdentifier")?.to_owned(),
                        can_get_and_set_fmu_state: a.flag("canGetAndSetFMUState"),
                        can_serialize_fmu_state: a.flag("canSerializeFMUState"),
                    })
                }
                "ModelVariables" => in_variables = !empty,
                "Dimension" if in_variables => {
                    let d = match (a.number("valueReference")?, a.number("start")?) {
                        (Some(vr), _) => Dimension::Structural(vr),
                        (None, Some(n)) => Dimension::Fixed(n),
                        (None, None) => {
                            return Err("<Dimension> without valueReference or start".into());
                        }
                    };
                    md.variables
                        .last_mut()
                        .ok_or("<Dimension> outside a variable")?
                        .dimensions
                        .push(d);
                }
                element if in_variables => {
                    if let Some(ty) = VarType::from_text(element) {
                        md.variables.push(Variable::read(element, &a, ty, &a)?)
                    }
                }
                "ContinuousStateDerivative" => md.structure.derivatives.push(
                    a.number("valueReference")?
                        .ok_or("<ContinuousStateDerivative> without a valueReference")?,
                ),
                "EventIndicator" => md.structure.event_indicators.push(
                    a.number("valueReference")?
                        .ok_or("<EventIndicator> without a valueReference")?,
                ),
                _ => {}
            }
            Ok(())
        })?;
        Ok(md)
    }

    /// The variable called `name`.
    pub fn variable(&self, name: &str) -> Option<&Variable> {
        named(&self.variables, name)
    }

    /// The variable of value reference `vr`.
    pub fn by_vr(&self, vr: u32) -> Option<&Variable> {
        self.variables.iter().find(|v| v.vr == vr)
    }

    /// One past the largest value reference: the first unknown one.
    pub fn unknown_vr(&self) -> u32 {
        first_unknown_vr(&self.variables)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const XML: &str = r#"<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="3.0" modelName="m" instantiationToken="{t}">
  <ModelExchange modelIdentifier="m_me" canGetAndSetFMUState="true"/>
  <CoSimulation modelIdentifier="m_cs" hasEventMode="false" canSerializeFMUState="true"/>
  <ModelVariables>
    <UInt64 name="n" valueReference="0" causality="structuralParameter" variability="fixed" start="2" min="1" max="16"/>
    <Float64 name="A" valueReference="1" causality="parameter" variability="fixed" start="0 1 -2 -3">
      <Dimension valueReference="0"/>
      <Dimension valueReference="0"/>
    </Float64>
    <Float64 name="x" valueReference="2" causality="output"><Dimension valueReference="0"/></Float64>
    <Float64 name="der(x)" valueReference="3" derivative="2"><Dimension valueReference="0"/></Float64>
    <Int32 name="k" valueReference="4" causality="input" start="3"/>
    <Float64 name="z" valueReference="5"><Dimension start="3"/></Float64>
  </ModelVariables>
  <ModelStructure>
    <Output valueReference="2"/>
    <ContinuousStateDerivative valueReference="3"/>
    <EventIndicator valueReference="5"/>
  </ModelStructure>
</fmiModelDescription>"#;

    #[test]
    fn reads_the_header_interfaces_and_structure() {
        let md = ModelDescription::parse(XML).unwrap();
        assert_eq!(
            (md.fmi_version.as_str(), md.model_name.as_str()),
            ("3.0", "m")
        );
        assert_eq!(md.instantiation_token, "{t}");
        let cs = md.co_simulation.as_ref().unwrap();
        assert_eq!(cs.model_identifier, "m_cs");
        assert!(!cs.has_event_mode && cs.can_serialize_fmu_state && !cs.can_get_and_set_fmu_state);
        let me = md.model_exchange.as_ref().unwrap();
        assert!(me.can_get_and_set_fmu_state && !me.can_serialize_fmu_state);
        assert_eq!(md.structure.derivatives, [3]);
        assert_eq!(md.structure.event_indicators, [5]);
        assert_eq!(md.unknown_vr(), 6);
    }

    #[test]
    fn reads_arrays_their_dimensions_and_the_defaults() {
        let md = ModelDescription::parse(XML).unwrap();
        let names: Vec<&str> = md.variables.iter().map(|v| v.name.as_str()).collect();
        assert_eq!(names, ["n", "A", "x", "der(x)", "k", "z"]);
        let a = md.variable("A").unwrap();
        assert_eq!(
            a.dimensions,
            [Dimension::Structural(0), Dimension::Structural(0)]
        );
        assert_eq!(a.elements(|_| 3), 9);
        assert_eq!(md.variable("z").unwrap().elements(|_| 7), 3);
        let n = md.by_vr(0).unwrap();
        assert_eq!((n.ty, n.max.as_deref()), (VarType::UInt64, Some("16")));
        assert!(n.is_settable_parameter() && !n.is_array());
        let k = md.variable("k").unwrap();
        assert_eq!(
            (k.causality, k.variability),
            (Causality::Input, Variability::Discrete)
        );
        let x = md.variable("der(x)").unwrap();
        assert_eq!(
            (x.causality, x.variability),
            (Causality::Local, Variability::Continuous)
        );
    }

    #[test]
    fn refuses_what_is_not_a_model_description() {
        assert!(ModelDescription::parse("<a/>").is_err());
        let no_token = XML.replace(" instantiationToken=\"{t}\"", "");
        assert!(
            ModelDescription::parse(&no_token)
                .unwrap_err()
                .contains("instantiationToken")
        );
        let bad = XML.replace("<Dimension start=\"3\"/>", "<Dimension/>");
        assert!(ModelDescription::parse(&bad).is_err());
    }
}
