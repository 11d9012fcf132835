//! Writes the FMI 3.0 modelDescription.xml: the model's variables grouped into arrays
//! ([`Layout`]), each dimension that grows with the state dimension referring to the
//! structural parameter `n`.

use super::MAX_DIMENSION;
use super::layout::{DIMENSION_VR, Grouped, Layout};
use crate::guid::fingerprint_as;
use crate::variables::{Causality, Initial, ModelDescription, VarType, Variable};
use crate::xml::{Xml, format_start, push_unit_and_range, range_text};

/// The instantiationToken of the FMI 3.0 description whose `n` starts at `d.dimension`.
/// The clocks are part of it (the FMI 2.0 GUID leaves them out, as its description does).
pub fn instantiation_token<S>(d: &ModelDescription<S>) -> String {
    let mut interface = format!("FMI 3.0, n in 1..={MAX_DIMENSION}");
    for c in &d.clocks {
        interface.push_str(&format!("|clock {}", c.name));
    }
    fingerprint_as(&interface, d)
}

fn type_name(ty: VarType) -> &'static str {
    match ty {
        VarType::Real => "Float64",
        VarType::Integer => "Int32",
        VarType::Boolean => "Boolean",
    }
}

/// The FMI 3.0 causality: the same names as FMI 2.0's.
fn causality<S>(v: &Variable<S>) -> &'static str {
    v.causality.name()
}

/// The complete FMI 3.0 modelDescription.xml for `d` (the start values of its dimension,
/// the start of `n`); `d_next`, the same model one dimension larger, tells which array
/// dimensions are n.
pub fn write_model_description<S>(d: &ModelDescription<S>, d_next: &ModelDescription<S>) -> String {
    let layout = Layout::of(d);
    let next = Layout::of(d_next);
    let token = instantiation_token(d);
    let mut x = Xml::new();
    x.start(
        "fmiModelDescription",
        &[
            ("fmiVersion", "3.0"),
            ("modelName", d.model_name),
            ("instantiationToken", &token),
            ("description", d.description),
            ("version", d.version),
            (
                "generationTool",
                concat!("fmi-export ", env!("CARGO_PKG_VERSION")),
            ),
            ("variableNamingConvention", "structured"),
        ],
    );
    let common = [
        ("modelIdentifier", d.model_identifier),
        ("needsExecutionTool", "false"),
        ("canBeInstantiatedOnlyOncePerProcess", "false"),
        ("canGetAndSetFMUState", "true"),
        ("canSerializeFMUState", "true"),
        ("providesDirectionalDerivative", "false"),
        ("providesAdjointDerivatives", "false"),
    ];
    let order = d.max_output_derivative_order.to_string();
    let mut cs = common.to_vec();
    cs.extend([
        ("canHandleVariableCommunicationStepSize", "true"),
        ("maxOutputDerivativeOrder", order.as_str()),
        ("hasEventMode", "true"),
        ("providesIntermediateUpdate", "false"),
    ]);
    if d.model_exchange {
        let mut me = common.to_vec();
        if d.provides_directional_derivative {
            for (attribute, value) in me.iter_mut() {
                if *attribute == "providesDirectionalDerivative" {
                    *value = "true";
                }
            }
        }
        me.extend([
            ("needsCompletedIntegratorStep", "false"),
            ("providesEvaluateDiscreteStates", "false"),
        ]);
        x.empty("ModelExchange", &me);
    }
    x.empty("CoSimulation", &cs);
    x.units_categories_experiment(d);

    x.start("ModelVariables", &[]);
    let dimension_vr = DIMENSION_VR.to_string();
    x.empty(
        "UInt64",
        &[
            ("name", "n"),
            ("valueReference", &dimension_vr),
            (
                "description",
                "state dimension: the number of elements of x and the other per-state arrays (set in configuration mode)",
            ),
            ("causality", "structuralParameter"),
            ("variability", "fixed"),
            ("start", &d.dimension.to_string()),
            ("min", "1"),
            ("max", &MAX_DIMENSION.to_string()),
        ],
    );
    for (k, g) in layout.variables.iter().enumerate() {
        let grown = &next.variables[k];
        write_variable(&mut x, d, &layout, k as u32 + 1, g, grown);
    }
    x.empty(
        "Float64",
        &[
            ("name", "time"),
            ("valueReference", &layout.time_vr().to_string()),
            ("description", "simulation time"),
            ("causality", "independent"),
            ("variability", "continuous"),
        ],
    );
    let indicators_vr = layout.event_indicators_vr().to_string();
    let has_indicators = d.model_exchange && d.event_indicators > 0;
    if has_indicators {
        x.start(
            "Float64",
            &[
                ("name", "eventIndicators"),
                ("valueReference", &indicators_vr),
                (
                    "description",
                    "the event indicators of Model Exchange (a zero crossing is an event)",
                ),
                ("causality", "local"),
                ("variability", "continuous"),
                ("initial", "calculated"),
            ],
        );
        x.empty("Dimension", &[("start", &d.event_indicators.to_string())]);
        x.end("Float64");
    }
    for (k, c) in d.clocks.iter().enumerate() {
        x.empty(
            "Clock",
            &[
                ("name", &c.name),
                ("valueReference", &layout.clock_vr(k).to_string()),
                ("description", &c.description),
                ("causality", "output"),
                ("intervalVariability", "triggered"),
            ],
        );
    }
    x.end("ModelVariables");

    x.start("ModelStructure", &[]);
    let groups = || {
        layout
            .variables
            .iter()
            .enumerate()
            .map(|(k, g)| (k as u32 + 1, g, layout.row(d, g)))
    };
    for (vr, g, v) in groups() {
        if v.causality != Causality::Output {
            continue;
        }
        let vr = vr.to_string();
        match &d.output_dependencies(g.elements[0] as usize) {
            Some(deps) => x.empty(
                "Output",
                &[
                    ("valueReference", &vr),
                    ("dependencies", &dependency_list(&layout, deps)),
                ],
            ),
            None => x.empty("Output", &[("valueReference", &vr)]),
        }
    }
    for (k, c) in d.clocks.iter().enumerate() {
        x.empty(
            "Output",
            &[
                ("valueReference", &layout.clock_vr(k).to_string()),
                ("dependencies", &dependency_list(&layout, &c.dependencies)),
            ],
        );
    }
    if d.model_exchange {
        for (vr, _, v) in groups() {
            if v.derivative_of.is_some() {
                x.empty(
                    "ContinuousStateDerivative",
                    &[("valueReference", &vr.to_string())],
                );
            }
        }
    }
    // the continuous states and their derivatives (Model Exchange), as FMI 2.0's writer
    let states: Vec<u32> = d
        .continuous_states()
        .flat_map(|(state, derivative)| [layout.group_of(state), layout.group_of(derivative)])
        .collect();
    for (vr, _, v) in groups() {
        let calculated = matches!(v.initial, Some(Initial::Approx | Initial::Calculated));
        if (v.causality == Causality::Output && calculated)
            || v.causality == Causality::CalculatedParameter
            || (d.model_exchange && states.contains(&vr) && calculated)
        {
            x.empty("InitialUnknown", &[("valueReference", &vr.to_string())]);
        }
    }
    // An output clock among the initial unknowns: fmpy's validate_fmu derives
    // initial="calculated" for it from the defaults of a discrete output and expects it
    // here; the standard gives a Clock no initial attribute (docs/fmi3.md, "The clock").
    for k in 0..d.clocks.len() {
        x.empty(
            "InitialUnknown",
            &[("valueReference", &layout.clock_vr(k).to_string())],
        );
    }
    if has_indicators {
        x.empty("EventIndicator", &[("valueReference", &indicators_vr)]);
    }
    x.end("ModelStructure");
    x.end("fmiModelDescription");
    x.finish()
}

/// The FMI 3.0 variables holding the scalar value references `deps` (in table order), as
/// the `dependencies` attribute lists them.
fn dependency_list(layout: &Layout, deps: &[u32]) -> String {
    let mut groups: Vec<u32> = deps.iter().map(|&s| layout.group_of(s)).collect();
    groups.dedup();
    let deps: Vec<String> = groups.iter().map(u32::to_string).collect();
    deps.join(" ")
}

/// One variable, with a `<Dimension>` per array dimension: `n` where the extent grows
/// with the state dimension (`grown` is the variable one dimension larger), else fixed.
fn write_variable<S>(
    x: &mut Xml,
    d: &ModelDescription<S>,
    layout: &Layout,
    vr: u32,
    g: &Grouped,
    grown: &Grouped,
) {
    let v = layout.row(d, g);
    let vr = vr.to_string();
    let mut attrs: Vec<(&str, &str)> = vec![("name", &g.name), ("valueReference", &vr)];
    if !v.description.is_empty() {
        attrs.push(("description", &v.description));
    }
    attrs.push(("causality", causality(v)));
    attrs.push(("variability", v.variability.name()));
    if let Some(i) = v.initial {
        attrs.push(("initial", i.name()));
    }
    let range = range_text(v);
    push_unit_and_range(&mut attrs, v, &range);
    let starts: Vec<String> = g
        .elements
        .iter()
        .filter_map(|&s| d.variables[s as usize].start.map(format_start))
        .collect();
    let start = starts.join(" ");
    if !starts.is_empty() {
        attrs.push(("start", &start));
    }
    let derivative = v
        .derivative_of
        .map(|state| layout.group_of(state).to_string());
    if let Some(state) = &derivative {
        attrs.push(("derivative", state));
    }
    let tag = type_name(v.ty);
    if g.shape.is_empty() {
        x.empty(tag, &attrs);
        return;
    }
    x.start(tag, &attrs);
    for (extent, grown_extent) in g.shape.iter().zip(&grown.shape) {
        if grown_extent > extent {
            x.empty(
                "Dimension",
                &[("valueReference", &DIMENSION_VR.to_string())],
            );
        } else {
            x.empty("Dimension", &[("start", &extent.to_string())]);
        }
    }
    x.end(tag);
}
