//! modelDescription.xml is generated from the variable tables: the committed copies under
//! `modelDescription/` must match what the code generates (regenerate them with
//! `cargo run -p packaging -- --model-descriptions modelDescription`), and the generated
//! XML must be well formed with value references equal to positions.

use etsmc::fmu::{ControllerFmu, PlantFmu};
use fmi2_export::Model;
use fmi2_export::model_description::write_model_description;
use quick_xml::Reader;
use quick_xml::events::Event;

fn committed(name: &str) -> String {
    let path = format!("{}/modelDescription/{name}.xml", env!("CARGO_MANIFEST_DIR"));
    std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{path}: {e}"))
}

#[test]
fn committed_model_descriptions_are_up_to_date() {
    for (name, xml) in [
        (
            "etsmc",
            write_model_description(&ControllerFmu::describe(2)),
        ),
        ("lti_plant", write_model_description(&PlantFmu::describe(2))),
    ] {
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
        for xml in [
            write_model_description(&ControllerFmu::describe(n)),
            write_model_description(&PlantFmu::describe(n)),
        ] {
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
    let g2 = ControllerFmu::describe(2).guid;
    assert_eq!(g2, ControllerFmu::describe(2).guid, "deterministic");
    assert_ne!(g2, ControllerFmu::describe(3).guid);
    assert_ne!(g2, PlantFmu::describe(2).guid);
}
