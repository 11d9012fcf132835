//! What a model says of itself besides its variables. The rest of its description is the
//! same for every FMU here: the package version, first-order input interpolation, output
//! derivatives of order 1, a default experiment from 0 with a 1 ms step, and the GUID as
//! the fingerprint of the whole.

use fmi_export::{DefaultExperiment, Documentation, ModelDescription};

use crate::table::Declared;

/// A model's name (also its modelIdentifier), description, pages and Model Exchange facts.
#[derive(Clone, Copy, Debug)]
pub struct About {
    pub identifier: &'static str,
    pub description: &'static str,
    /// The default experiment's stop time.
    pub stop_time: f64,
    /// `numberOfEventIndicators` (Model Exchange, which every model here offers).
    pub event_indicators: usize,
    /// What the model logs in the category logEvents.
    pub log_events: &'static str,
    /// Whether its Model Exchange implements `ModelExchange::directional_derivative`.
    pub directional_derivatives: bool,
    pub documentation: Documentation,
}

impl About {
    /// The model description for state dimension `n` with these variables and clocks.
    pub fn describe<S>(self, n: usize, declared: Declared<S>) -> ModelDescription<S> {
        ModelDescription {
            model_name: self.identifier,
            model_identifier: self.identifier,
            description: self.description,
            version: env!("CARGO_PKG_VERSION"),
            dimension: n,
            variables: declared.variables,
            clocks: declared.clocks,
            default_experiment: DefaultExperiment {
                start_time: 0.0,
                stop_time: self.stop_time,
                step_size: 1e-3,
            },
            can_interpolate_inputs: true,
            max_output_derivative_order: 1,
            model_exchange: true,
            event_indicators: self.event_indicators,
            provides_directional_derivative: self.directional_derivatives,
            log_events: self.log_events,
            documentation: self.documentation,
            guid: String::new(),
        }
        .with_fingerprint()
    }
}

/// The documentation of the model whose source invokes it, from two files beside the
/// model's `src/`: `doc.html` (the model's equations and how it behaves in each interface)
/// and `example.py` (an fmpy example that runs the FMU alone; its final line break is not
/// part of the page's example).
#[macro_export]
macro_rules! documentation {
    () => {
        $crate::Documentation {
            model_html: include_str!("../doc.html"),
            example: include_str!("../example.py").trim_ascii_end(),
        }
    };
}
