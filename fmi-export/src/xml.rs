//! What both versions' modelDescription.xml writers share: the element writer (quick-xml),
//! the number format and the units' base units.

use quick_xml::Writer;
use quick_xml::events::{BytesDecl, BytesEnd, BytesStart, Event};

use crate::logger::log_categories;
use crate::variables::{ModelDescription, Start};

/// Formats a Real so that it reads back to the same bits and stays short; infinities as
/// XML Schema's `INF` and `-INF` (the lexical forms of xs:double).
pub fn format_real(x: f64) -> String {
    if x.is_infinite() {
        (if x > 0.0 { "INF" } else { "-INF" }).to_string()
    } else if x == 0.0 || (1e-4..1e15).contains(&x.abs()) {
        format!("{x}")
    } else {
        format!("{x:e}")
    }
}

/// The base-unit exponent of seconds for the units the models use.
fn seconds_exponent(unit: &str) -> Option<i32> {
    match unit {
        "s" => Some(1),
        "1/s" => Some(-1),
        _ => None,
    }
}

/// A start value as modelDescription.xml writes it.
pub fn format_start(start: Start) -> String {
    match start {
        Start::Real(r) => format_real(r),
        Start::Integer(i) => i.to_string(),
        Start::Boolean(b) => b.to_string(),
    }
}

pub(crate) struct Xml {
    w: Writer<Vec<u8>>,
}

impl Xml {
    /// A document with its XML declaration, indented by two spaces.
    pub(crate) fn new() -> Self {
        let mut w = Writer::new_with_indent(Vec::new(), b' ', 2);
        w.write_event(Event::Decl(BytesDecl::new("1.0", Some("UTF-8"), None)))
            .expect("writing to a Vec cannot fail");
        Self { w }
    }
    /// The document's text, ending in a newline.
    pub(crate) fn finish(self) -> String {
        let mut text = String::from_utf8(self.w.into_inner()).expect("quick-xml writes UTF-8");
        text.push('\n');
        text
    }
    pub(crate) fn start(&mut self, tag: &str, attrs: &[(&str, &str)]) {
        let mut e = BytesStart::new(tag);
        for &a in attrs {
            e.push_attribute(a);
        }
        self.w
            .write_event(Event::Start(e))
            .expect("writing to a Vec cannot fail");
    }
    pub(crate) fn empty(&mut self, tag: &str, attrs: &[(&str, &str)]) {
        let mut e = BytesStart::new(tag);
        for &a in attrs {
            e.push_attribute(a);
        }
        self.w
            .write_event(Event::Empty(e))
            .expect("writing to a Vec cannot fail");
    }
    pub(crate) fn end(&mut self, tag: &str) {
        self.w
            .write_event(Event::End(BytesEnd::new(tag)))
            .expect("writing to a Vec cannot fail");
    }

    /// UnitDefinitions, LogCategories and DefaultExperiment: the same in both versions.
    pub(crate) fn units_categories_experiment<S>(&mut self, d: &ModelDescription<S>) {
        let mut units: Vec<&str> = d.variables.iter().filter_map(|v| v.unit).collect();
        units.sort_unstable();
        units.dedup();
        if !units.is_empty() {
            self.start("UnitDefinitions", &[]);
            for unit in units {
                match seconds_exponent(unit) {
                    Some(s) => {
                        self.start("Unit", &[("name", unit)]);
                        self.empty("BaseUnit", &[("s", &s.to_string())]);
                        self.end("Unit");
                    }
                    None => self.empty("Unit", &[("name", unit)]),
                }
            }
            self.end("UnitDefinitions");
        }

        self.start("LogCategories", &[]);
        for (name, description) in log_categories(d.log_events) {
            self.empty("Category", &[("name", name), ("description", description)]);
        }
        self.end("LogCategories");

        let e = d.default_experiment;
        self.empty(
            "DefaultExperiment",
            &[
                ("startTime", &format_real(e.start_time)),
                ("stopTime", &format_real(e.stop_time)),
                ("stepSize", &format_real(e.step_size)),
            ],
        );
    }
}
