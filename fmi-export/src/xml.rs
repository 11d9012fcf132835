//! What both versions' modelDescription.xml writers share: the element writer (quick-xml),
//! the number format and the units' base units.

use quick_xml::Writer;
use quick_xml::events::{BytesDecl, BytesEnd, BytesStart, Event};

use crate::logger::log_categories;
use crate::variables::{ModelDescription, Start, Variable};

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

/// The `unit`, `min` and `max` attributes of a variable, written alike by both versions;
/// `range` holds the text of the range ([`range_text`]) the attributes borrow.
pub(crate) fn push_unit_and_range<'a, S>(
    attrs: &mut Vec<(&'a str, &'a str)>,
    v: &'a Variable<S>,
    range: &'a Option<(String, String)>,
) {
    if let Some(u) = v.unit {
        attrs.push(("unit", u));
    }
    if let Some((min, max)) = range {
        attrs.push(("min", min));
        attrs.push(("max", max));
    }
}

/// The `min` and `max` of an Integer variable as text.
pub(crate) fn range_text<S>(v: &Variable<S>) -> Option<(String, String)> {
    v.range.map(|(min, max)| (min.to_string(), max.to_string()))
}

/// A start tag with its attributes.
fn tag_with<'a>(tag: &'a str, attrs: &[(&str, &str)]) -> BytesStart<'a> {
    let mut e = BytesStart::new(tag);
    for &a in attrs {
        e.push_attribute(a);
    }
    e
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
        self.write(Event::Start(tag_with(tag, attrs)));
    }
    pub(crate) fn empty(&mut self, tag: &str, attrs: &[(&str, &str)]) {
        self.write(Event::Empty(tag_with(tag, attrs)));
    }
    pub(crate) fn end(&mut self, tag: &str) {
        self.write(Event::End(BytesEnd::new(tag)));
    }
    fn write(&mut self, event: Event) {
        self.w
            .write_event(event)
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
