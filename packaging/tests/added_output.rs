//! Adding an output is one row of a model's `variables!` table: a small model declared twice,
//! the second time with one more row, gains the output in modelDescription.xml (after every
//! earlier value reference, which keep theirs), in get, in the FMU state's round trip, in
//! its documentation page and in the interface table, with no other edit.

use fmi_export::codec::{DecodeError, Reader, Writer};
use fmi_export::fmi2::model_description::write_model_description;
use fmi_export::fmi3::model_description::write_model_description as write_fmi3_model_description;
use fmi_export::{Documentation, Log, Model, ModelDescription, ModelResult, StepResult};
use model_glue::about::About;
use model_glue::inputs::finite_input;
use packaging::{documentation, interface};

/// A gain on the sum of an input vector, declared with the rows given after the base rows
/// (the receiver's `self` comes with them, so that both sets of rows name the same one).
macro_rules! gain_model {
    ($model:ident, $slot:ident, |$this:tt| { $( $extra:tt )* }) => {
        #[derive(Clone, Debug)]
        struct $model {
            gain: f64,
            x: Vec<f64>,
        }

        model_glue::variables! {
            enum $slot for $model($this, n = $this.x.len()) {
                Gain: parameter Real "gain" .tunable() = $this.gain, set |v| $this.gain = v;
                    "gain k of y = k sum(x)";
                X(i < n): input Real "x" = $this.x[i], set |v| $this.x[i] = finite_input(v)?;
                    "input vector";
                Y: output(X) Real "y" = $this.gain * $this.x.iter().sum::<f64>();
                    "y = k sum(x)";
                $( $extra )*
            }
        }

        impl Model for $model {
            model_glue::declared_items!($slot, ABOUT, no_checkpoint);

            fn new(n: usize) -> Self {
                Self {
                    gain: 2.0,
                    x: vec![0.0; n],
                }
            }

            fn calculate_initial_values(&mut self, _start_time: f64) -> ModelResult<()> {
                Ok(())
            }

            fn do_step(&mut self, _t: f64, _h: f64, _d: &[f64], _log: &Log) -> StepResult {
                Ok(())
            }

            fn output_derivative(&self, _slot: $slot, _order: i32) -> ModelResult<f64> {
                Err("no output derivatives".into())
            }

            fn encode(&self, w: &mut Writer) {
                self.encode_declared(w);
            }

            fn decode(&mut self, r: &mut Reader) -> Result<(), DecodeError> {
                self.decode_declared(r)
            }
        }
    };
}

const ABOUT: About = About {
    identifier: "gain",
    description: "y = k sum(x)",
    stop_time: 1.0,
    event_indicators: 0,
    directional_derivatives: false,
    log_events: "nothing",
    documentation: Documentation {
        model_html: "",
        example: "",
    },
};

gain_model!(Base, BaseSlot, |self| {});

// The one edit: a row.
gain_model!(Grown, GrownSlot, |self| {
    Peak: output(X) Real "peak" .with_unit("m") = self.x.iter().fold(f64::MIN, |a, &b| a.max(b));
        "largest element of x";
});

const N: usize = 3;

/// The slot of a variable by name.
fn slot<S: Copy>(d: &ModelDescription<S>, name: &str) -> S {
    d.variables
        .iter()
        .find(|v| v.name == name)
        .unwrap_or_else(|| panic!("no variable {name}"))
        .slot
}

#[test]
fn the_added_output_is_in_the_model_description_after_the_others() {
    let base = write_model_description(&Base::describe(N));
    let grown = write_model_description(&Grown::describe(N));
    let vr = Base::describe(N).variables.len();
    assert_eq!(vr, 1 + N + 1);
    assert!(!base.contains(r#"name="peak""#));
    assert!(grown.contains(&format!(
        r#"<ScalarVariable name="peak" valueReference="{vr}" description="largest element of x" causality="output" variability="continuous" initial="calculated">"#
    )));
    assert!(grown.contains(r#"<Real unit="m"/>"#));
    // and in the FMI 3.0 description, from the same row
    let base3 = write_fmi3_model_description(&Base::describe(N), &Base::describe(N + 1));
    let grown3 = write_fmi3_model_description(&Grown::describe(N), &Grown::describe(N + 1));
    assert!(!base3.contains(r#"name="peak""#));
    assert!(grown3.contains(r#"<Float64 name="peak""#), "{grown3}");
    // the new output depends on every x, as its row says
    let deps = (1..=N)
        .map(|k| (k + 1).to_string())
        .collect::<Vec<_>>()
        .join(" ");
    assert!(grown.contains(&format!(
        r#"<Unknown index="{}" dependencies="{deps}"/>"#,
        vr + 1
    )));
    for (b, g) in Base::describe(N)
        .variables
        .iter()
        .zip(&Grown::describe(N).variables)
    {
        assert_eq!(
            (b.name.as_str(), b.causality),
            (g.name.as_str(), g.causality)
        );
    }
    assert_ne!(Base::describe(N).guid, Grown::describe(N).guid);
}

#[test]
fn the_added_output_reads_and_survives_the_fmu_state() {
    let d = Grown::describe(N);
    let mut m = Grown::new(N);
    for (k, value) in [1.5, -4.0, 0.25].into_iter().enumerate() {
        m.set_real(slot(&d, &format!("x[{}]", k + 1)), value)
            .unwrap();
    }
    m.set_real(slot(&d, "gain"), 3.0).unwrap();
    assert_eq!(m.get_real(slot(&d, "peak")), 1.5);
    assert_eq!(m.get_real(slot(&d, "y")), 3.0 * (1.5 - 4.0 + 0.25));
    let mut bytes = Vec::new();
    m.encode(&mut Writer::new(&mut bytes));
    // the state is the declared parameter and inputs, 8 bytes each
    assert_eq!(bytes.len(), 8 * (1 + N));
    let mut restored = Grown::new(N);
    restored.decode(&mut Reader::new(&bytes)).unwrap();
    assert_eq!(restored.get_real(slot(&d, "peak")), 1.5);
    assert_eq!(restored.get_real(slot(&d, "gain")), 3.0);
    // a corrupted input is refused through the input's own check
    let mut bad = Vec::new();
    let mut w = Writer::new(&mut bad);
    w.f64(1.0);
    w.f64(f64::NAN);
    let refused = Grown::new(N).decode(&mut Reader::new(&bad)).unwrap_err();
    assert!(refused.0.contains("not finite"), "{}", refused.0);
}

#[test]
fn the_added_output_is_in_the_documentation_and_the_interface_table() {
    let html = documentation::index_html(&Grown::describe(N));
    assert!(html.contains("<tr><td><code>peak</code></td><td>5</td><td>output</td><td></td><td>largest element of x</td></tr>"));
    assert!(!documentation::index_html(&Base::describe(N)).contains("peak"));
    let table = interface::markdown_table(&Grown::describe(N));
    assert!(table.contains("| `peak` | output | continuous | Real |  | largest element of x |"));
    assert!(table.contains("| `x[i]` | input | continuous | Real |  | input vector |"));
}
