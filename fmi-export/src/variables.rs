//! The variable table: one declaration per model variable, from which both the
//! value-reference dispatch and modelDescription.xml are derived.

/// FMI 2.0 causality of a variable.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Causality {
    Parameter,
    CalculatedParameter,
    Input,
    Output,
    Local,
}

impl Causality {
    /// The `causality` attribute's value in modelDescription.xml.
    pub fn name(self) -> &'static str {
        match self {
            Causality::Parameter => "parameter",
            Causality::CalculatedParameter => "calculatedParameter",
            Causality::Input => "input",
            Causality::Output => "output",
            Causality::Local => "local",
        }
    }
}

/// FMI 2.0 variability of a variable.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Variability {
    Constant,
    Fixed,
    Tunable,
    Discrete,
    Continuous,
}

impl Variability {
    /// The `variability` attribute's value in modelDescription.xml.
    pub fn name(self) -> &'static str {
        match self {
            Variability::Constant => "constant",
            Variability::Fixed => "fixed",
            Variability::Tunable => "tunable",
            Variability::Discrete => "discrete",
            Variability::Continuous => "continuous",
        }
    }
}

/// FMI 2.0 `initial` attribute.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Initial {
    Exact,
    Approx,
    Calculated,
}

impl Initial {
    /// The `initial` attribute's value in modelDescription.xml.
    pub fn name(self) -> &'static str {
        match self {
            Initial::Exact => "exact",
            Initial::Approx => "approx",
            Initial::Calculated => "calculated",
        }
    }
}

/// The FMI type of a variable.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum VarType {
    Real,
    Integer,
    Boolean,
}

impl VarType {
    /// The family of `fmi2Get*`/`fmi2Set*` functions that access this type.
    pub fn access(self) -> Access {
        match self {
            VarType::Real => Access::Real,
            VarType::Integer => Access::Integer,
            VarType::Boolean => Access::Boolean,
        }
    }
}

/// Which family of accessor functions a variable belongs to.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Access {
    Real,
    Integer,
    Boolean,
    String,
}

impl Access {
    pub fn name(self) -> &'static str {
        match self {
            Access::Real => "Real",
            Access::Integer => "Integer",
            Access::Boolean => "Boolean",
            Access::String => "String",
        }
    }
}

/// A start value.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Start {
    Real(f64),
    Integer(i32),
    Boolean(bool),
}

/// One model variable. Its value reference is its position in the table.
#[derive(Clone, Debug)]
pub struct Variable<S> {
    pub name: String,
    /// The model's own handle for this variable: the layer passes it back on get and set.
    pub slot: S,
    pub ty: VarType,
    pub causality: Causality,
    pub variability: Variability,
    pub initial: Option<Initial>,
    pub start: Option<Start>,
    pub description: String,
    pub unit: Option<&'static str>,
    /// For Integer variables: the `min` and `max` attributes (inclusive).
    pub range: Option<(i32, i32)>,
    /// For outputs: value references of the inputs it depends on directly
    /// (`Some(vec![])`: no direct feedthrough). `None` leaves the dependencies undeclared.
    pub output_dependencies: Option<Vec<u32>>,
    /// For the derivative of a continuous state (Model Exchange): the state's value
    /// reference. The order of these variables is the order of the state vector.
    pub derivative_of: Option<u32>,
}

impl<S> Variable<S> {
    /// Whether `fmi2Set*` may write this variable before initialization is finished
    /// (instantiated or initialization mode).
    pub fn settable_before_initialization(&self) -> bool {
        matches!(self.causality, Causality::Parameter | Causality::Input)
            && self.variability != Variability::Constant
    }

    /// Whether the model calculates the value (outputs, calculated parameters): the
    /// initial unknowns, stale in initialization mode until calculated.
    pub fn is_calculated(&self) -> bool {
        self.initial == Some(Initial::Calculated)
    }

    /// Whether `fmi2Set*` may write this variable once stepping has started.
    pub fn settable_while_stepping(&self) -> bool {
        self.causality == Causality::Input
            || (self.causality == Causality::Parameter && self.variability == Variability::Tunable)
    }
}

/// An output Clock of the model (FMI 3.0's `<Clock>`, `intervalVariability="triggered"`).
/// FMI 2.0 has no clocks: its modelDescription.xml, GUID and value references leave the
/// model's clocks out. The clock ticks whenever the count its slot reads
/// ([`crate::Model::get_integer`]: the ticks so far) changes, in Model Exchange and in
/// Co-Simulation with event mode ([`crate::clocks`]).
#[derive(Clone, Debug)]
pub struct Clock<S> {
    pub name: String,
    /// The model's handle for the count of the clock's ticks so far.
    pub slot: S,
    pub description: String,
    /// The value references of the inputs the clock depends on directly (the
    /// ModelStructure's dependencies of its `<Output>`).
    pub dependencies: Vec<u32>,
}

/// What a model says of itself in its FMU's `documentation/index.html`, beside the
/// generated variable table.
#[derive(Clone, Copy, Debug, Default)]
pub struct Documentation {
    /// HTML: the model's equations and how it behaves in each interface.
    pub model_html: &'static str,
    /// An fmpy example that runs the FMU alone (plain text).
    pub example: &'static str,
}

/// The `DefaultExperiment` element.
#[derive(Clone, Copy, Debug)]
pub struct DefaultExperiment {
    pub start_time: f64,
    pub stop_time: f64,
    pub step_size: f64,
}

/// Everything the layer and modelDescription.xml need to know about a model.
#[derive(Clone, Debug)]
pub struct ModelDescription<S> {
    pub model_name: &'static str,
    pub model_identifier: &'static str,
    pub description: &'static str,
    pub version: &'static str,
    /// State dimension the model was built for.
    pub dimension: usize,
    pub variables: Vec<Variable<S>>,
    /// The output clocks (FMI 3.0 only), in declaration order.
    pub clocks: Vec<Clock<S>>,
    pub default_experiment: DefaultExperiment,
    pub can_interpolate_inputs: bool,
    pub max_output_derivative_order: u32,
    /// Whether the model also offers Model Exchange (`<ModelExchange>`, semantics
    /// section 10); its continuous states are the variables the derivatives point to.
    pub model_exchange: bool,
    /// `numberOfEventIndicators` (Model Exchange).
    pub event_indicators: usize,
    /// Whether the model gives its Model Exchange Jacobian along a direction
    /// ([`crate::ModelExchange::directional_derivative`]): `providesDirectionalDerivative`
    /// of `<ModelExchange>` in both versions.
    pub provides_directional_derivative: bool,
    /// What the model logs in the category logEvents (its description in
    /// modelDescription.xml).
    pub log_events: &'static str,
    /// The model's own pages of its `documentation/index.html` (not part of the GUID).
    pub documentation: Documentation,
    /// Computed from the rest with [`crate::guid::fingerprint`].
    pub guid: String,
}

impl<S> ModelDescription<S> {
    /// (state, derivative) value references of the continuous states, in state-vector order.
    pub fn continuous_states(&self) -> impl Iterator<Item = (u32, u32)> + '_ {
        self.variables
            .iter()
            .enumerate()
            .filter_map(|(vr, v)| v.derivative_of.map(|state| (state, vr as u32)))
    }

    /// The knowns an output depends on, for the ModelStructure: the inputs the model
    /// declared (direct feedthrough) and, under Model Exchange, every continuous state
    /// for a continuous output (a superset where an output depends on some of them only,
    /// which the standard allows: those partial derivatives are 0). `None`: undeclared.
    pub fn output_dependencies(&self, vr: usize) -> Option<Vec<u32>> {
        let v = &self.variables[vr];
        let mut deps = v.output_dependencies.clone()?;
        if self.model_exchange && v.variability == Variability::Continuous {
            deps.extend(self.continuous_states().map(|(state, _)| state));
            deps.sort_unstable();
            deps.dedup();
        }
        Some(deps)
    }

    /// The number of continuous states.
    pub fn state_count(&self) -> usize {
        self.continuous_states().count()
    }

    /// Sets the GUID to the fingerprint of everything else.
    pub fn with_fingerprint(mut self) -> Self {
        self.guid = crate::guid::fingerprint(&self);
        self
    }
}

/// Builds a variable table, assigning value references in declaration order.
pub struct VariableTable<S> {
    variables: Vec<Variable<S>>,
}

impl<S> Default for VariableTable<S> {
    fn default() -> Self {
        Self {
            variables: Vec::new(),
        }
    }
}

impl<S> VariableTable<S> {
    /// Adds a variable and returns its value reference.
    pub fn add(&mut self, variable: Variable<S>) -> u32 {
        self.variables.push(variable);
        (self.variables.len() - 1) as u32
    }

    pub fn into_variables(self) -> Vec<Variable<S>> {
        self.variables
    }
}

impl Start {
    /// The type of a variable with this start value.
    fn var_type(self) -> VarType {
        match self {
            Start::Real(_) => VarType::Real,
            Start::Integer(_) => VarType::Integer,
            Start::Boolean(_) => VarType::Boolean,
        }
    }
}

impl VarType {
    /// The variability of an input or output of this type unless declared otherwise: a
    /// Real varies continuously, the others change at events only.
    fn signal_variability(self) -> Variability {
        if self == VarType::Real {
            Variability::Continuous
        } else {
            Variability::Discrete
        }
    }
}

/// Shorthand constructors for the common kinds of variables: each is the variable of its
/// causality and variability (`Variable::of_kind`) with what that kind declares.
impl<S> Variable<S> {
    /// A variable of `kind` (causality, variability) with nothing else declared.
    fn of_kind(
        name: impl Into<String>,
        slot: S,
        ty: VarType,
        (causality, variability): (Causality, Variability),
        description: impl Into<String>,
    ) -> Self {
        Self {
            name: name.into(),
            slot,
            ty,
            causality,
            variability,
            initial: None,
            start: None,
            description: description.into(),
            unit: None,
            range: None,
            output_dependencies: None,
            derivative_of: None,
        }
    }

    /// A fixed parameter with an exact start value.
    pub fn parameter(
        name: impl Into<String>,
        slot: S,
        start: Start,
        text: impl Into<String>,
    ) -> Self {
        let kind = (Causality::Parameter, Variability::Fixed);
        Self {
            initial: Some(Initial::Exact),
            start: Some(start),
            ..Self::of_kind(name, slot, start.var_type(), kind, text)
        }
    }

    /// A calculated parameter of type Real (computed at the end of initialization).
    pub fn calculated_parameter(name: impl Into<String>, slot: S, text: impl Into<String>) -> Self {
        let kind = (Causality::CalculatedParameter, Variability::Fixed);
        Self {
            initial: Some(Initial::Calculated),
            ..Self::of_kind(name, slot, VarType::Real, kind, text)
        }
    }

    /// An input with a start value.
    pub fn input(name: impl Into<String>, slot: S, start: Start, text: impl Into<String>) -> Self {
        let ty = start.var_type();
        let kind = (Causality::Input, ty.signal_variability());
        Self {
            start: Some(start),
            ..Self::of_kind(name, slot, ty, kind, text)
        }
    }

    /// An output computed by the model, with the inputs it depends on directly.
    pub fn output(
        name: impl Into<String>,
        slot: S,
        ty: VarType,
        depends_on: Vec<u32>,
        description: impl Into<String>,
    ) -> Self {
        let kind = (Causality::Output, ty.signal_variability());
        Self {
            initial: Some(Initial::Calculated),
            output_dependencies: Some(depends_on),
            ..Self::of_kind(name, slot, ty, kind, description)
        }
    }

    /// The derivative of the continuous state with value reference `of` (a local
    /// continuous Real, calculated; Model Exchange's `der(...)`).
    pub fn derivative(name: impl Into<String>, slot: S, of: u32, text: impl Into<String>) -> Self {
        let kind = (Causality::Local, Variability::Continuous);
        Self {
            initial: Some(Initial::Calculated),
            derivative_of: Some(of),
            ..Self::of_kind(name, slot, VarType::Real, kind, text)
        }
    }

    /// Sets the variability (e.g. a discrete Real output).
    pub fn with_variability(mut self, variability: Variability) -> Self {
        self.variability = variability;
        self
    }

    /// Makes a parameter tunable: settable after initialization too (step complete in
    /// Co-Simulation), validated by the model and effective from the next step.
    pub fn tunable(mut self) -> Self {
        debug_assert_eq!(self.causality, Causality::Parameter);
        self.variability = Variability::Tunable;
        self
    }

    /// Sets the unit.
    pub fn with_unit(mut self, unit: &'static str) -> Self {
        self.unit = Some(unit);
        self
    }

    /// Sets the `min` and `max` attributes of an Integer variable.
    pub fn with_range(mut self, min: i32, max: i32) -> Self {
        debug_assert_eq!(self.ty, VarType::Integer);
        self.range = Some((min, max));
        self
    }
}
