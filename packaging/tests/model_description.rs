//! modelDescription.xml is generated from the variable tables: the committed copies under
//! `modelDescription/` must match what the code generates (regenerate them with
//! `cargo run -p packaging -- --model-descriptions modelDescription`), and the generated
//! XML must be well formed with value references equal to positions.

use fmi_export::fmi2::model_description::write_model_description;
use packaging::fmus::{FMUS, shipped};
use quick_xml::Reader;
use quick_xml::events::Event;

fn committed(name: &str) -> String {
    let path = format!(
        "{}/../modelDescription/{name}.xml",
        env!("CARGO_MANIFEST_DIR")
    );
    std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{path}: {e}"))
}

#[test]
fn committed_model_descriptions_are_up_to_date() {
    for (_, fmu) in shipped() {
        let d = (fmu.describe)(2);
        let (name, xml) = (d.model_identifier, write_model_description(&d));
        assert!(
            committed(name) == xml,
            "modelDescription/{name}.xml is out of date: run `cargo run -p packaging -- --model-descriptions modelDescription`"
        );
    }
}

/// (name, valueReference) of every ScalarVariable, read back with quick-xml.
fn scalar_variables(xml: &str) -> Vec<(String, u32)> {
    let mut reader = Reader::from_str(xml);
    let mut out = Vec::new();
    loop {
        match reader.read_event().expect("well-formed XML") {
            Event::Start(e) | Event::Empty(e) if e.name().as_ref() == b"ScalarVariable" => {
                let attr = |key: &[u8]| {
                    e.attributes()
                        .map(|a| a.expect("attribute"))
                        .find(|a| a.key.as_ref() == key)
                        .map(|a| String::from_utf8(a.value.to_vec()).expect("utf-8"))
                        .expect("attribute present")
                };
                out.push((
                    attr(b"name"),
                    attr(b"valueReference").parse().expect("integer"),
                ));
            }
            Event::Eof => break,
            _ => {}
        }
    }
    out
}

#[test]
fn value_references_are_positions_and_names_are_unique_for_any_n() {
    for n in [1, 2, 3, 6] {
        for (_, fmu) in shipped() {
            let xml = write_model_description(&(fmu.describe)(n));
            let vars = scalar_variables(&xml);
            for (i, (_, vr)) in vars.iter().enumerate() {
                assert_eq!(*vr as usize, i);
            }
            let mut names: Vec<&String> = vars.iter().map(|(n, _)| n).collect();
            names.sort();
            names.dedup();
            assert_eq!(names.len(), vars.len(), "duplicate variable names");
            assert!(vars.iter().any(|(name, _)| name == &format!("x[{n}]")));
        }
    }
}

#[test]
fn guid_changes_with_the_interface() {
    for fmu in FMUS {
        let g2 = (fmu.describe)(2).guid;
        assert_eq!(g2, (fmu.describe)(2).guid, "deterministic");
        for other in FMUS.iter().filter(|other| other.package != fmu.package) {
            assert_ne!(g2, (other.describe)(2).guid);
        }
    }
    let (_, first) = shipped().next().expect("a shipped FMU");
    assert_ne!((first.describe)(2).guid, (first.describe)(3).guid);
}
