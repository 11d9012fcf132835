//! Writes the FMI 2.0 modelDescription.xml from the variable table.

use crate::variables::{Causality, Initial, ModelDescription, VarType};
use crate::xml::{Xml, format_start, push_unit_and_range, range_text};

/// The complete modelDescription.xml for a model.
pub fn write_model_description<S>(d: &ModelDescription<S>) -> String {
    let mut x = Xml::new();
    x.start(
        "fmiModelDescription",
        &[
            ("fmiVersion", "2.0"),
            ("modelName", d.model_name),
            ("guid", &d.guid),
            ("description", d.description),
            ("version", d.version),
            (
                "generationTool",
                concat!("fmi-export ", env!("CARGO_PKG_VERSION")),
            ),
            ("variableNamingConvention", "structured"),
            ("numberOfEventIndicators", &d.event_indicators.to_string()),
        ],
    );
    if d.model_exchange {
        x.empty(
            "ModelExchange",
            &[
                ("modelIdentifier", d.model_identifier),
                ("needsExecutionTool", "false"),
                ("completedIntegratorStepNotNeeded", "true"),
                ("canBeInstantiatedOnlyOncePerProcess", "false"),
                ("canNotUseMemoryManagementFunctions", "true"),
                ("canGetAndSetFMUstate", "true"),
                ("canSerializeFMUstate", "true"),
                (
                    "providesDirectionalDerivative",
                    if d.provides_directional_derivative {
                        "true"
                    } else {
                        "false"
                    },
                ),
            ],
        );
    }
    let order = d.max_output_derivative_order.to_string();
    x.empty(
        "CoSimulation",
        &[
            ("modelIdentifier", d.model_identifier),
            ("needsExecutionTool", "false"),
            ("canHandleVariableCommunicationStepSize", "true"),
            (
                "canInterpolateInputs",
                if d.can_interpolate_inputs {
                    "true"
                } else {
                    "false"
                },
            ),
            ("maxOutputDerivativeOrder", &order),
            ("canRunAsynchronuously", "false"),
            ("canBeInstantiatedOnlyOncePerProcess", "false"),
            ("canNotUseMemoryManagementFunctions", "true"),
            ("canGetAndSetFMUstate", "true"),
            ("canSerializeFMUstate", "true"),
            ("providesDirectionalDerivative", "false"),
        ],
    );

    x.units_categories_experiment(d);

    x.start("ModelVariables", &[]);
    for (vr, v) in d.variables.iter().enumerate() {
        let vr = vr.to_string();
        let mut attrs: Vec<(&str, &str)> = vec![("name", &v.name), ("valueReference", &vr)];
        if !v.description.is_empty() {
            attrs.push(("description", &v.description));
        }
        attrs.push(("causality", v.causality.name()));
        attrs.push(("variability", v.variability.name()));
        if let Some(i) = v.initial {
            attrs.push(("initial", i.name()));
        }
        x.start("ScalarVariable", &attrs);
        let start = v.start.map(format_start);
        let tag = match v.ty {
            VarType::Real => "Real",
            VarType::Integer => "Integer",
            VarType::Boolean => "Boolean",
        };
        let mut type_attrs: Vec<(&str, &str)> = Vec::new();
        let range = range_text(v);
        push_unit_and_range(&mut type_attrs, v, &range);
        let state_index = v.derivative_of.map(|state| (state + 1).to_string());
        if let Some(i) = &state_index {
            type_attrs.push(("derivative", i));
        }
        if let Some(s) = &start {
            type_attrs.push(("start", s));
        }
        x.empty(tag, &type_attrs);
        x.end("ScalarVariable");
    }
    x.end("ModelVariables");

    // ModelStructure: indices are 1-based positions in ModelVariables (= vr + 1).
    x.start("ModelStructure", &[]);
    let outputs: Vec<usize> = (0..d.variables.len())
        .filter(|&i| d.variables[i].causality == Causality::Output)
        .collect();
    if !outputs.is_empty() {
        x.start("Outputs", &[]);
        for &i in &outputs {
            let index = (i + 1).to_string();
            match &d.output_dependencies(i) {
                Some(deps) => {
                    let deps: Vec<String> = deps.iter().map(|vr| (vr + 1).to_string()).collect();
                    x.empty(
                        "Unknown",
                        &[("index", &index), ("dependencies", &deps.join(" "))],
                    );
                }
                None => x.empty("Unknown", &[("index", &index)]),
            }
        }
        x.end("Outputs");
    }
    let states: Vec<(u32, u32)> = d.continuous_states().collect();
    if !states.is_empty() {
        x.start("Derivatives", &[]);
        for &(_, derivative) in &states {
            x.empty("Unknown", &[("index", &(derivative + 1).to_string())]);
        }
        x.end("Derivatives");
    }
    let calculated = |v: &crate::variables::Variable<S>| {
        matches!(v.initial, Some(Initial::Approx | Initial::Calculated))
    };
    let state_or_derivative = |i: usize| {
        states
            .iter()
            .any(|&(s, der)| s as usize == i || der as usize == i)
    };
    let initial_unknowns: Vec<usize> = (0..d.variables.len())
        .filter(|&i| {
            let v = &d.variables[i];
            (v.causality == Causality::Output && calculated(v))
                || v.causality == Causality::CalculatedParameter
                || (state_or_derivative(i) && calculated(v))
        })
        .collect();
    if !initial_unknowns.is_empty() {
        x.start("InitialUnknowns", &[]);
        for i in initial_unknowns {
            x.empty("Unknown", &[("index", &(i + 1).to_string())]);
        }
        x.end("InitialUnknowns");
    }
    x.end("ModelStructure");
    x.end("fmiModelDescription");
    x.finish()
}
