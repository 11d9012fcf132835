//! Writes the SSP 1.0 archive of the closed loop: `SystemStructure.ssd` with the shipped
//! FMUs of the list (`fmus.rs`) as components, their connections, the parameter values of
//! each as inline ParameterBindings, and the FMUs under `resources/`. For n = 2 the loop is
//! the paper's Section V-A example (semantics section 8): every parameter value is the FMUs'
//! default.

use std::path::Path;

use fmi_export::xml::format_real;
use fmi_export::{Causality, ModelDescription, Start, VarType};
use quick_xml::Writer;
use quick_xml::events::{BytesDecl, BytesEnd, BytesStart, Event};
use zip::write::SimpleFileOptions;

use crate::archive::{deflated, write_zip};
use crate::fmus;

const SSD: &str = "http://ssp-standard.org/SSP1/SystemStructureDescription";
const SSC: &str = "http://ssp-standard.org/SSP1/SystemStructureCommon";
const SSV: &str = "http://ssp-standard.org/SSP1/SystemStructureParameterValues";
/// The Open Simulation Platform's annotations, which libcosim reads for its algorithm.
const OSP: &str = "http://opensimulationplatform.com/SSP/OSPAnnotations";

/// One connector of a component: a variable of its FMU.
struct Connector {
    name: String,
    kind: &'static str,
    ty: &'static str,
}

/// One component of the system, with what the SSD says about it.
struct Component {
    name: &'static str,
    identifier: &'static str,
    connectors: Vec<Connector>,
    parameters: Vec<(String, Start)>,
}

/// The SSP type element of an FMI type.
fn type_name(ty: VarType) -> &'static str {
    match ty {
        VarType::Real => "Real",
        VarType::Integer => "Integer",
        VarType::Boolean => "Boolean",
    }
}

/// A component: every output is a connector; an input is one only when one of the `others`
/// has an output of the same name to feed it (fmpy's SSP master requires every input
/// connector to be connected); every parameter is bound to its start value.
fn component(
    name: &'static str,
    md: &ModelDescription<()>,
    others: &[&ModelDescription<()>],
) -> Component {
    let fed = |input: &str| {
        others.iter().any(|other| {
            other
                .variables
                .iter()
                .any(|o| o.causality == Causality::Output && o.name == input)
        })
    };
    let connectors = md
        .variables
        .iter()
        .filter_map(|v| {
            let kind = match v.causality {
                Causality::Output => "output",
                Causality::Input if fed(&v.name) => "input",
                _ => return None,
            };
            Some(Connector {
                name: v.name.clone(),
                kind,
                ty: type_name(v.ty),
            })
        })
        .collect();
    let parameters = md
        .variables
        .iter()
        .filter(|v| v.causality == Causality::Parameter)
        .filter_map(|v| v.start.map(|s| (v.name.clone(), s)))
        // An infinite start (uMin, uMax: no actuator limit) is left to the FMU's default:
        // libcosim's SSP reader refuses INF as a value.
        .filter(|(_, s)| !matches!(s, Start::Real(v) if v.is_infinite()))
        .collect();
    Component {
        name,
        identifier: md.model_identifier,
        connectors,
        parameters,
    }
}

/// The connections: each input connector from the output of the same name of the other
/// component (plant x[i], y -> controller x[i], y; controller u -> plant u).
fn connections(components: &[Component]) -> Vec<[&str; 4]> {
    let mut out = Vec::new();
    for end in components {
        for input in end.connectors.iter().filter(|c| c.kind == "input") {
            for start in components.iter().filter(|c| c.name != end.name) {
                if start
                    .connectors
                    .iter()
                    .any(|c| c.kind == "output" && c.name == input.name)
                {
                    out.push([
                        start.name,
                        input.name.as_str(),
                        end.name,
                        input.name.as_str(),
                    ]);
                }
            }
        }
    }
    out
}

struct Xml {
    w: Writer<Vec<u8>>,
}

impl Xml {
    fn element(tag: &str, attrs: &[(&str, &str)]) -> BytesStart<'static> {
        let mut e = BytesStart::new(tag.to_string());
        for &a in attrs {
            e.push_attribute(a);
        }
        e
    }
    fn write(&mut self, event: Event) {
        self.w
            .write_event(event)
            .expect("writing to a Vec cannot fail");
    }
    fn start(&mut self, tag: &str, attrs: &[(&str, &str)]) {
        self.write(Event::Start(Self::element(tag, attrs)));
    }
    fn empty(&mut self, tag: &str, attrs: &[(&str, &str)]) {
        self.write(Event::Empty(Self::element(tag, attrs)));
    }
    fn end(&mut self, tag: &str) {
        self.write(Event::End(BytesEnd::new(tag.to_string())));
    }
}

fn write_parameter(x: &mut Xml, name: &str, value: Start) {
    x.start("ssv:Parameter", &[("name", name)]);
    match value {
        Start::Real(v) => x.empty("ssv:Real", &[("value", &format_real(v))]),
        Start::Integer(v) => x.empty("ssv:Integer", &[("value", &v.to_string())]),
        Start::Boolean(v) => x.empty("ssv:Boolean", &[("value", &v.to_string())]),
    }
    x.end("ssv:Parameter");
}

/// Where the archive holds a component's FMU.
fn resource(identifier: &str) -> String {
    format!("resources/{identifier}.fmu")
}

fn write_component(x: &mut Xml, c: &Component) {
    x.start(
        "ssd:Component",
        &[
            ("name", c.name),
            ("type", "application/x-fmu-sharedlibrary"),
            ("source", &resource(c.identifier)),
        ],
    );
    x.start("ssd:Connectors", &[]);
    for k in &c.connectors {
        x.start("ssd:Connector", &[("name", &k.name), ("kind", k.kind)]);
        x.empty(&format!("ssc:{}", k.ty), &[]);
        x.end("ssd:Connector");
    }
    x.end("ssd:Connectors");
    x.start("ssd:ParameterBindings", &[]);
    x.start("ssd:ParameterBinding", &[]);
    x.start("ssd:ParameterValues", &[]);
    let set = format!("{}Parameters", c.name);
    x.start("ssv:ParameterSet", &[("version", "1.0"), ("name", &set)]);
    x.start("ssv:Parameters", &[]);
    for (name, value) in &c.parameters {
        write_parameter(x, name, *value);
    }
    x.end("ssv:Parameters");
    x.end("ssv:ParameterSet");
    x.end("ssd:ParameterValues");
    x.end("ssd:ParameterBinding");
    x.end("ssd:ParameterBindings");
    x.end("ssd:Component");
}

/// SystemStructure.ssd of the loop for state dimension `n`, and its components.
fn system_structure(n: usize) -> (String, Vec<Component>) {
    let members: Vec<(&'static str, ModelDescription<()>)> = fmus::shipped()
        .map(|(name, fmu)| (name, (fmu.describe)(n)))
        .collect();
    let components: Vec<Component> = members
        .iter()
        .enumerate()
        .map(|(i, (name, md))| {
            let others: Vec<&ModelDescription<()>> = members
                .iter()
                .enumerate()
                .filter(|&(j, _)| j != i)
                .map(|(_, (_, other))| other)
                .collect();
            component(name, md, &others)
        })
        .collect();
    // The loop's clock: the first component's default experiment (the controller's).
    let e = members[0].1.default_experiment;
    let mut x = Xml {
        w: Writer::new_with_indent(Vec::new(), b' ', 2),
    };
    x.write(Event::Decl(BytesDecl::new("1.0", Some("UTF-8"), None)));
    x.start(
        "ssd:SystemStructureDescription",
        &[
            ("xmlns:ssd", SSD),
            ("xmlns:ssc", SSC),
            ("xmlns:ssv", SSV),
            ("xmlns:osp", OSP),
            ("version", "1.0"),
            ("name", "etsmc_closed_loop"),
            (
                "generationTool",
                concat!("etsmc packaging ", env!("CARGO_PKG_VERSION")),
            ),
        ],
    );
    let description = fmus::closed_loop_description(n, &format_real(e.step_size));
    x.start(
        "ssd:System",
        &[("name", "closedLoop"), ("description", &description)],
    );
    x.start("ssd:Elements", &[]);
    for c in &components {
        write_component(&mut x, c);
    }
    x.end("ssd:Elements");
    x.start("ssd:Connections", &[]);
    for [start_element, start_connector, end_element, end_connector] in connections(&components) {
        x.empty(
            "ssd:Connection",
            &[
                ("startElement", start_element),
                ("startConnector", start_connector),
                ("endElement", end_element),
                ("endConnector", end_connector),
            ],
        );
    }
    x.end("ssd:Connections");
    x.end("ssd:System");
    // SSP 1.0 has no step size: libcosim takes its fixed-step algorithm from this annotation.
    x.start(
        "ssd:DefaultExperiment",
        &[
            ("startTime", &format_real(e.start_time)),
            ("stopTime", &format_real(e.stop_time)),
        ],
    );
    x.start("ssd:Annotations", &[]);
    x.start("ssc:Annotation", &[("type", "com.opensimulationplatform")]);
    x.start("osp:Algorithm", &[]);
    x.empty(
        "osp:FixedStepAlgorithm",
        &[("baseStepSize", &format_real(e.step_size))],
    );
    x.end("osp:Algorithm");
    x.end("ssc:Annotation");
    x.end("ssd:Annotations");
    x.end("ssd:DefaultExperiment");
    x.end("ssd:SystemStructureDescription");
    let mut text = String::from_utf8(x.w.into_inner()).expect("quick-xml writes UTF-8");
    text.push('\n');
    (text, components)
}

/// Writes the .ssp archive (a zip) of the loop for state dimension `n`: SystemStructure.ssd
/// and the FMUs `fmu_dir/<modelIdentifier>.fmu` as `resources/<modelIdentifier>.fmu`.
pub fn write_ssp(path: &Path, n: usize, fmu_dir: &Path) -> Result<(), String> {
    let (ssd, components) = system_structure(n);
    // An .fmu is already a zip: stored as it is.
    let stored = SimpleFileOptions::default().compression_method(zip::CompressionMethod::Stored);
    let mut entries = vec![(
        "SystemStructure.ssd".to_string(),
        ssd.into_bytes(),
        deflated(),
    )];
    for c in &components {
        let fmu = fmu_dir.join(format!("{}.fmu", c.identifier));
        let bytes = std::fs::read(&fmu).map_err(|e| format!("{}: {e}", fmu.display()))?;
        entries.push((resource(c.identifier), bytes, stored));
    }
    write_zip(path, entries)
}
