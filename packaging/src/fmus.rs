//! The one list of FMUs that packaging builds. An FMU is a folder `fmus/<id>/` (its shared
//! library, and its model crate under `model/`) and an entry here; nothing else in
//! packaging names a model.

use fmi_export::{Clock, Model, ModelDescription, Variable};

/// What becomes of an FMU's archive.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Shipping {
    /// Written to the output directory and into the closed loop's SSP archive as the
    /// component of this name.
    Loop(&'static str),
    /// Built for the tests only (`--test-fmus DIR`), not shipped in dist/.
    TestOnly,
}

/// One FMU of the list.
pub struct Fmu {
    /// The cargo package of the shared library (`fmus/<id>`).
    pub package: &'static str,
    /// That package's library name (the file name without platform prefix and suffix).
    pub library: &'static str,
    /// The model's description for a state dimension, its slots left out.
    pub describe: fn(usize) -> ModelDescription<()>,
    pub shipping: Shipping,
}

/// The FMUs, in the order the closed loop lists its components.
pub const FMUS: &[Fmu] = &[
    Fmu {
        package: "etsmc-fmu",
        library: "etsmc_fmu",
        describe: describe::<etsmc_model::ControllerFmu>,
        shipping: Shipping::Loop("controller"),
    },
    Fmu {
        package: "lti-plant-fmu",
        library: "lti_plant_fmu",
        describe: describe::<lti_plant_model::PlantFmu>,
        shipping: Shipping::Loop("plant"),
    },
    Fmu {
        package: "pendulum-fmu",
        library: "pendulum_fmu",
        describe: describe::<pendulum_model::PendulumFmu>,
        shipping: Shipping::TestOnly,
    },
];

/// The description of the closed loop of the shipped FMUs (its SSP archive's system), for
/// dimension `n` and the communication step `step`.
pub fn closed_loop_description(n: usize, step: &str) -> String {
    format!(
        "etsmc controlling lti_plant (n = {n}), the loop of semantics section 4 \
         (communication step {step} s); for n = 2 the Section V-A example of semantics section 8"
    )
}

/// The FMUs of the closed loop (dist/ and its SSP archive), with their component names.
pub fn shipped() -> impl Iterator<Item = (&'static str, &'static Fmu)> {
    FMUS.iter().filter_map(|fmu| match fmu.shipping {
        Shipping::Loop(component) => Some((component, fmu)),
        Shipping::TestOnly => None,
    })
}

/// The FMUs built for the tests only.
pub fn test_only() -> impl Iterator<Item = &'static Fmu> {
    FMUS.iter().filter(|fmu| fmu.shipping == Shipping::TestOnly)
}

/// `M`'s description for dimension `n` with the slots left out: what packaging writes
/// depends on the variables, not on the model's handles for them.
fn describe<M: Model>(n: usize) -> ModelDescription<()> {
    let d = M::describe(n);
    ModelDescription {
        model_name: d.model_name,
        model_identifier: d.model_identifier,
        description: d.description,
        version: d.version,
        dimension: d.dimension,
        variables: d.variables.into_iter().map(without_slot).collect(),
        clocks: d.clocks.into_iter().map(clock_without_slot).collect(),
        default_experiment: d.default_experiment,
        can_interpolate_inputs: d.can_interpolate_inputs,
        max_output_derivative_order: d.max_output_derivative_order,
        model_exchange: d.model_exchange,
        event_indicators: d.event_indicators,
        provides_directional_derivative: d.provides_directional_derivative,
        log_events: d.log_events,
        documentation: d.documentation,
        guid: d.guid,
    }
}

fn clock_without_slot<S>(c: Clock<S>) -> Clock<()> {
    Clock {
        name: c.name,
        slot: (),
        description: c.description,
        dependencies: c.dependencies,
    }
}

fn without_slot<S>(v: Variable<S>) -> Variable<()> {
    Variable {
        name: v.name,
        slot: (),
        ty: v.ty,
        causality: v.causality,
        variability: v.variability,
        initial: v.initial,
        start: v.start,
        description: v.description,
        unit: v.unit,
        range: v.range,
        output_dependencies: v.output_dependencies,
        derivative_of: v.derivative_of,
    }
}
