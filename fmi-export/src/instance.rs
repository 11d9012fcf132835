//! One FMU instance, with every fmi2 function as a safe method over Rust slices.
//! The C entry points in `ffi` only convert pointers and call these.

use crate::clocks::ClockTicks;
use crate::codec::{Reader, Writer};
use crate::dispatch::{self, Entry, Phase};
use crate::function_names::FunctionNames;
use crate::logger::{Categories, Log, Severity, Sink};
use crate::model::{Model, ModelResult, StepFailure};
use crate::state_machine::{Call, FmiState};
use crate::state_machine_me::Interface;
use crate::variables::{Access, Causality, ModelDescription, Variable};

/// The outcome of a call, mapped to fmi2Status by the C layer.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Status {
    Ok,
    Warning,
    Discard,
    Error,
    Fatal,
}

/// Relative tolerance, in units of the larger time, for "the step starts where the last
/// one ended" and "the step does not pass the stop time": a few ulps, as the Reference FMUs.
const TIME_ULPS: f64 = 8.0 * f64::EPSILON;

/// Whether two times agree to a few ulps; false when either is NaN or infinite. (Written
/// with comparisons: `is_finite` and `max` compile to a dozen integer instructions each on
/// the path of every step.)
#[inline]
fn within_ulps(a: f64, b: f64) -> bool {
    let (a_abs, b_abs) = (a.abs(), b.abs());
    let larger = if a_abs > b_abs { a_abs } else { b_abs };
    larger < f64::INFINITY && (a - b).abs() <= TIME_ULPS * larger
}

/// Everything a saved FMU state holds.
#[derive(Clone)]
pub struct Snapshot<M> {
    pub(crate) interface: Interface,
    pub(crate) state: FmiState,
    pub(crate) time: f64,
    pub(crate) start_time: f64,
    pub(crate) stop_time: Option<f64>,
    pub(crate) input_derivatives: Vec<f64>,
    pub(crate) model: M,
    /// The output clocks as they were (not part of the serialized form: a deserialized
    /// state has no active clock).
    pub(crate) clocks: ClockTicks,
}

/// Serialized FMU state format: magic, version, GUID, payload length, payload, CRC-32.
const STATE_MAGIC: &[u8; 8] = b"FMI2STAT";
/// Version 2: the layer holds the input derivatives; version 3: the interface (Model
/// Exchange or Co-Simulation); version 4: the model's parameters and inputs element by
/// element in the order of its variable table.
const STATE_FORMAT_VERSION: u32 = 4;

pub struct Instance<M: Model> {
    pub(crate) description: &'static ModelDescription<M::Slot>,
    /// Chosen by fmi2Instantiate's fmuType; decides which state machine table applies.
    pub(crate) interface: Interface,
    pub(crate) state: FmiState,
    /// The names of the version's functions, for messages.
    pub(crate) names: &'static FunctionNames,
    categories: Categories,
    sink: Box<dyn Sink + Send>,
    pub(crate) time: f64,
    pub(crate) start_time: f64,
    stop_time: Option<f64>,
    pub(crate) model: M,
    /// The copy a change of tunables works on; committed by a swap on success.
    scratch: M,
    /// Per value reference: what the get and set paths need of the variable.
    entries: Vec<Entry<M::Slot>>,
    /// First derivative of each Real input (`fmi2SetRealInputDerivatives`); setting the
    /// input clears its own derivative and no other.
    input_derivatives: Vec<f64>,
    /// Something was set since the model last calculated its initial values.
    pub(crate) initial_values_stale: bool,
    /// The number of continuous states (Model Exchange), counted once from the table.
    pub(crate) state_count: usize,
    /// Co-Simulation with event mode (FMI 3.0's eventModeUsed): initialization ends in
    /// event mode, and the importer may enter event mode after a step.
    pub(crate) event_mode_used: bool,
    /// The output clocks' ticks ([`crate::clocks`]).
    pub(crate) clocks: ClockTicks,
}

impl<M: Model> Instance<M> {
    /// A Co-Simulation instance whose messages name the FMI 2.0 functions.
    pub fn new(
        description: &'static ModelDescription<M::Slot>,
        sink: Box<dyn Sink + Send>,
        logging_on: bool,
    ) -> Self {
        Self::with_interface(
            description,
            Interface::CoSimulation,
            &crate::fmi2::FUNCTION_NAMES,
            sink,
            logging_on,
        )
    }

    /// An instance of the given interface (the instantiation's fmuType), whose messages
    /// name the functions by `names`.
    pub fn with_interface(
        description: &'static ModelDescription<M::Slot>,
        interface: Interface,
        names: &'static FunctionNames,
        sink: Box<dyn Sink + Send>,
        logging_on: bool,
    ) -> Self {
        let categories = Categories {
            events: logging_on,
            warnings: true,
            errors: true,
        };
        let (entries, inputs) = dispatch::entries(description);
        let model = M::new(description.dimension);
        Self {
            description,
            interface,
            state: FmiState::Instantiated,
            names,
            categories,
            sink,
            time: 0.0,
            start_time: 0.0,
            stop_time: None,
            scratch: model.clone(),
            model,
            entries,
            input_derivatives: vec![0.0; inputs],
            initial_values_stale: true,
            state_count: description.state_count(),
            event_mode_used: false,
            clocks: ClockTicks::default(),
        }
        .with_settled_clocks()
    }

    /// The clocks of the current model, none active.
    fn with_settled_clocks(mut self) -> Self {
        self.clocks = ClockTicks::settled(self.description, &self.model);
        self
    }

    /// The same instance over another variable table of its model (FMI 3.0's structural
    /// parameter changes the dimension): a new model from its start values and the
    /// table's dispatch; interface, state, logger and its categories stay.
    pub fn change_description(&mut self, description: &'static ModelDescription<M::Slot>) {
        let (entries, inputs) = dispatch::entries(description);
        self.description = description;
        self.entries = entries;
        self.input_derivatives = vec![0.0; inputs];
        self.model = M::new(description.dimension);
        self.scratch = self.model.clone();
        self.state_count = description.state_count();
        self.initial_values_stale = true;
        self.clocks = ClockTicks::settled(description, &self.model);
    }

    /// The model, for tests that drive an instance from Rust.
    pub fn model(&self) -> &M {
        &self.model
    }

    pub fn time(&self) -> f64 {
        self.time
    }

    /// Reports an error, moves to the error state (fatal stays fatal) and returns Error.
    pub fn fail(&mut self, message: &str) -> Status {
        if self.categories.errors {
            self.sink.emit(Severity::Error, "logStatusError", message);
        }
        if self.state != FmiState::Fatal {
            self.state = FmiState::Error;
        }
        Status::Error
    }

    /// Reports a warning (the call goes on).
    pub fn warn(&self, message: &str) {
        self.log().warning(message);
    }

    /// Reports a fatal error (a panic caught at the C boundary); only freeing is left.
    pub fn fatal(&mut self, message: &str) -> Status {
        self.sink.emit(Severity::Fatal, "logStatusError", message);
        self.state = FmiState::Fatal;
        Status::Fatal
    }

    /// The interface the instance was instantiated for.
    pub fn interface(&self) -> Interface {
        self.interface
    }

    /// Checks the call against the state machine table of the instance's interface.
    #[inline]
    pub(crate) fn enter(&mut self, call: Call, function: &str) -> Result<(), Status> {
        if self.interface.allows(call, self.state) {
            Ok(())
        } else {
            Err(self.not_allowed(function))
        }
    }

    /// Ok when `holds`; else reports `message()` as an error (formatted only then, out of
    /// the hot path).
    #[inline]
    pub(crate) fn require(
        &mut self,
        holds: bool,
        message: impl FnOnce() -> String,
    ) -> Result<(), Status> {
        if holds {
            Ok(())
        } else {
            Err(self.refuse(message))
        }
    }

    #[cold]
    #[inline(never)]
    fn refuse(&mut self, message: impl FnOnce() -> String) -> Status {
        self.fail(&message())
    }

    /// As [`Instance::enter`], for the value paths: the function's name (`name` of the
    /// version's names) is looked up only for the message.
    #[inline]
    fn enter_named(
        &mut self,
        call: Call,
        name: &impl Fn(&FunctionNames) -> &'static str,
    ) -> Result<(), Status> {
        if self.interface.allows(call, self.state) {
            Ok(())
        } else {
            Err(self.not_allowed(name(self.names)))
        }
    }

    /// The error of [`Instance::enter`], kept out of the hot path.
    #[cold]
    #[inline(never)]
    fn not_allowed(&mut self, function: &str) -> Status {
        let state = self.state.name();
        self.fail(&format!("{function} is not allowed in state {state}"))
    }

    pub(crate) fn log(&self) -> Log<'_> {
        Log::new(&*self.sink, self.categories)
    }

    /// Applies `change` to the scratch copy of the model and keeps the result only on
    /// success: on an error the model is as it was. `clone_from` reuses the scratch's
    /// allocations, so the copy allocates nothing.
    pub(crate) fn change_atomically<R>(
        &mut self,
        change: impl FnOnce(&mut M, &Log) -> ModelResult<R>,
    ) -> ModelResult<R> {
        self.scratch.clone_from(&self.model);
        let log = Log::new(&*self.sink, self.categories);
        let result = change(&mut self.scratch, &log)?;
        std::mem::swap(&mut self.model, &mut self.scratch);
        Ok(result)
    }

    pub fn set_debug_logging(&mut self, logging_on: bool, categories: &[&str]) -> Status {
        let f = self.names.set_debug_logging;
        if let Err(s) = self.enter(Call::SetDebugLogging, f) {
            return s;
        }
        if categories.is_empty() {
            self.categories.events = logging_on;
            return Status::Ok;
        }
        for name in categories {
            if !self.categories.set(name, logging_on) {
                return self.fail(&format!(
                    "{f}: unknown log category \"{name}\" (known: logEvents, logStatusWarning, logStatusError, logAll)"
                ));
            }
        }
        Status::Ok
    }

    pub fn setup_experiment(&mut self, start_time: f64, stop_time: Option<f64>) -> Status {
        let f = self.names.setup_experiment;
        if let Err(s) = self.enter(Call::SetupExperiment, f) {
            return s;
        }
        if !start_time.is_finite() {
            return self.fail(&format!("{f}: startTime = {start_time} is not finite"));
        }
        if let Some(stop) = stop_time
            && (stop.is_nan() || stop < start_time)
        {
            return self.fail(&format!(
                "{f}: stopTime = {stop} is before startTime = {start_time}"
            ));
        }
        self.start_time = start_time;
        self.time = start_time;
        self.stop_time = stop_time;
        self.initial_values_stale = true;
        Status::Ok
    }

    pub fn enter_initialization_mode(&mut self) -> Status {
        let f = self.names.enter_initialization_mode;
        self.transition(
            Call::EnterInitializationMode,
            f,
            FmiState::InitializationMode,
        )
    }

    /// Checks `call` against the state machine and, where allowed, moves to `to`.
    pub(crate) fn transition(&mut self, call: Call, function: &str, to: FmiState) -> Status {
        if let Err(s) = self.enter(call, function) {
            return s;
        }
        self.state = to;
        Status::Ok
    }

    /// fmi2ExitInitializationMode in Co-Simulation.
    pub fn exit_initialization_mode(&mut self) -> Status {
        self.leave_initialization(FmiState::StepComplete, M::exit_initialization)
    }

    /// Leaves initialization mode: `exit` is the model's rule for the interface, applied to
    /// a copy that is kept only on success; the instance then is in state `next`.
    pub(crate) fn leave_initialization(
        &mut self,
        next: FmiState,
        exit: impl FnOnce(&mut M, f64, &Log) -> ModelResult<()>,
    ) -> Status {
        let f = self.names.exit_initialization_mode;
        if let Err(s) = self.enter(Call::ExitInitializationMode, f) {
            return s;
        }
        let start_time = self.start_time;
        let mut model = self.model.clone();
        match exit(&mut model, start_time, &self.log()) {
            Ok(()) => {
                self.model = model;
                self.time = start_time;
                self.state = next;
                Status::Ok
            }
            Err(message) => self.fail(&format!("{f}: {message}")),
        }
    }

    pub fn terminate(&mut self) -> Status {
        let f = self.names.terminate;
        self.transition(Call::Terminate, f, FmiState::Terminated)
    }

    pub fn reset(&mut self) -> Status {
        if let Err(s) = self.enter(Call::Reset, self.names.reset) {
            return s;
        }
        self.model = M::new(self.description.dimension);
        self.state = FmiState::Instantiated;
        self.time = 0.0;
        self.start_time = 0.0;
        self.stop_time = None;
        self.input_derivatives.fill(0.0);
        self.initial_values_stale = true;
        self.clocks = ClockTicks::settled(self.description, &self.model);
        Status::Ok
    }

    /// Looks a value reference up and checks its type.
    #[inline]
    fn entry(&mut self, function: &str, vr: u32, access: Access) -> Result<Entry<M::Slot>, Status> {
        match self.entries.get(vr as usize) {
            Some(e) if e.access == access => Ok(*e),
            _ => Err(self.unknown_variable(function, vr, access)),
        }
    }

    /// Looks a value reference up, checks its type and returns its table row (for the paths
    /// that use the variable's name or causality).
    fn variable(
        &mut self,
        function: &str,
        vr: u32,
        access: Access,
    ) -> Result<&'static Variable<M::Slot>, Status> {
        self.entry(function, vr, access)?;
        Ok(&self.description.variables[vr as usize])
    }

    /// The error of [`Instance::entry`], kept out of the hot path.
    #[cold]
    #[inline(never)]
    fn unknown_variable(&mut self, function: &str, vr: u32, access: Access) -> Status {
        let description = self.description;
        match description.variables.get(vr as usize) {
            None => self.fail(&format!(
                "{function}: unknown value reference {vr} (this FMU has {} variables)",
                description.variables.len()
            )),
            Some(v) => self.fail(&format!(
                "{function}: value reference {vr} is \"{}\", a {} variable, not {}",
                v.name,
                v.ty.access().name(),
                access.name()
            )),
        }
    }

    /// The variable `vr`, found by [`Instance::entry`], may not be written now.
    #[cold]
    #[inline(never)]
    fn not_settable(&mut self, function: &str, vr: u32) -> Status {
        let v = &self.description.variables[vr as usize];
        let kind = match v.causality {
            Causality::Parameter => "fixed parameter",
            Causality::CalculatedParameter => "calculated parameter",
            Causality::Output => "output",
            Causality::Input => "input",
            Causality::Local => "local variable",
        };
        let when = match self.state {
            FmiState::Instantiated | FmiState::InitializationMode => "at any time",
            FmiState::ContinuousTimeMode => "in continuous-time mode (only in event mode)",
            _ => "after initialization",
        };
        self.fail(&format!(
            "{function}: \"{}\" is a {kind} and cannot be set {when}",
            v.name
        ))
    }

    /// The error of a model's refusal of a value.
    #[cold]
    #[inline(never)]
    fn refused(&mut self, function: &str, vr: u32, message: &str) -> Status {
        let name = &self.description.variables[vr as usize].name;
        self.fail(&format!("{function}: \"{name}\": {message}"))
    }

    fn get_values<T, O: From<T>>(
        &mut self,
        name: impl Fn(&FunctionNames) -> &'static str,
        access: Access,
        vrs: &[u32],
        values: &mut [O],
        read: impl Fn(&M, M::Slot) -> T,
    ) -> Status {
        if let Err(s) = self.enter_named(Call::GetVariable, &name) {
            return s;
        }
        // Values can only be stale in initialization mode: elsewhere the loop reads straight.
        if self.initial_values_stale
            && self.state == FmiState::InitializationMode
            && let Err(s) = self.refresh_initial_values(name(self.names), access, vrs)
        {
            return s;
        }
        for (vr, value) in vrs.iter().zip(values.iter_mut()) {
            match self.entries.get(*vr as usize) {
                Some(e) if e.access == access => *value = O::from(read(&self.model, e.slot)),
                _ => return self.unknown_variable(name(self.names), *vr, access),
            }
        }
        Status::Ok
    }

    /// Before a get in initialization mode while the values are stale: calculates them if
    /// the call reads a calculated variable, reporting the first error in the order the
    /// read would meet it.
    #[cold]
    fn refresh_initial_values(
        &mut self,
        function: &str,
        access: Access,
        vrs: &[u32],
    ) -> Result<(), Status> {
        for vr in vrs {
            if self.entry(function, *vr, access)?.calculated {
                return self.calculate_initial_values(function, *vr);
            }
        }
        Ok(())
    }

    /// Brings the outputs and calculated parameters up to date in initialization mode
    /// (the values are stale after every set there), as the model would at exit.
    #[cold]
    fn calculate_initial_values(&mut self, function: &str, vr: u32) -> Result<(), Status> {
        match self.model.calculate_initial_values(self.start_time) {
            Ok(()) => {
                self.initial_values_stale = false;
                Ok(())
            }
            Err(message) => Err(self.fail(&format!(
                "{function}: \"{}\" cannot be calculated from the parameters and inputs set so far: {message}",
                self.description.variables[vr as usize].name
            ))),
        }
    }

    fn set_values<T: Copy>(
        &mut self,
        name: impl Fn(&FunctionNames) -> &'static str,
        access: Access,
        vrs: &[u32],
        values: &[T],
        write: impl Fn(&mut M, M::Slot, T) -> Result<(), String>,
    ) -> Status {
        if let Err(s) = self.enter_named(Call::SetVariable, &name) {
            return s;
        }
        let phase = Phase::of(self.state);
        if phase == Phase::BEFORE_INITIALIZATION {
            self.initial_values_stale = true;
        } else if self.sets_parameter(vrs) {
            return self.set_tunables(name(self.names), access, vrs, values, write);
        }
        for (vr, value) in vrs.iter().zip(values.iter()) {
            // The entry borrowed in place (no copy): it and the model are separate fields.
            let Some(e) = self
                .entries
                .get(*vr as usize)
                .filter(|e| e.access == access)
            else {
                return self.unknown_variable(name(self.names), *vr, access);
            };
            if !e.settable_in(phase) {
                return self.not_settable(name(self.names), *vr);
            }
            if let Err(message) = write(&mut self.model, e.slot, *value) {
                return self.refused(name(self.names), *vr, &message);
            }
            // A new value of an input: its own derivative no longer applies.
            if let Some(k) = e.input_position() {
                self.input_derivatives[k] = 0.0;
            }
        }
        Status::Ok
    }

    /// Whether a set call names any parameter (after initialization: a tunable change).
    #[inline]
    fn sets_parameter(&self, vrs: &[u32]) -> bool {
        vrs.iter()
            .any(|&vr| self.entries.get(vr as usize).is_some_and(|e| e.parameter))
    }

    /// A set call with tunable parameters after initialization: all of its values are
    /// written to a copy of the model, which validates them together and recomputes what
    /// depends on them; the copy replaces the model only if everything was accepted, so a
    /// refused value changes nothing. Interface-agnostic: any state after initialization.
    #[cold]
    fn set_tunables<T: Copy>(
        &mut self,
        function: &str,
        access: Access,
        vrs: &[u32],
        values: &[T],
        write: impl Fn(&mut M, M::Slot, T) -> Result<(), String>,
    ) -> Status {
        let phase = Phase::of(self.state);
        self.scratch.clone_from(&self.model);
        for (vr, value) in vrs.iter().zip(values.iter()) {
            let e = match self.entry(function, *vr, access) {
                Ok(e) => e,
                Err(s) => return s,
            };
            if !e.settable_in(phase) {
                return self.not_settable(function, *vr);
            }
            if let Err(message) = write(&mut self.scratch, e.slot, *value) {
                return self.refused(function, *vr, &message);
            }
        }
        if let Err(message) = self.scratch.update_tunables() {
            return self.fail(&format!("{function}: refused, nothing changed: {message}"));
        }
        std::mem::swap(&mut self.model, &mut self.scratch);
        for vr in vrs {
            if let Some(k) = self.entries[*vr as usize].input_position() {
                self.input_derivatives[k] = 0.0;
            }
        }
        Status::Ok
    }

    pub fn get_real(&mut self, vrs: &[u32], values: &mut [f64]) -> Status {
        self.get_values(
            |n| n.get_real,
            Access::Real,
            vrs,
            values,
            |m, s| m.get_real(s),
        )
    }
    pub fn get_integer(&mut self, vrs: &[u32], values: &mut [i32]) -> Status {
        self.get_values(
            |n| n.get_integer,
            Access::Integer,
            vrs,
            values,
            |m, s| m.get_integer(s),
        )
    }
    /// Into `bool`s, or straight into C `fmi2Boolean`s (`From<bool> for i32`: 1 and 0).
    pub fn get_boolean<O: From<bool>>(&mut self, vrs: &[u32], values: &mut [O]) -> Status {
        self.get_values(
            |n| n.get_boolean,
            Access::Boolean,
            vrs,
            values,
            |m, s| m.get_boolean(s),
        )
    }
    /// The models have no String variables: every value reference is refused by type,
    /// so no string pointer is ever handed out.
    pub fn get_string(&mut self, vrs: &[u32]) -> Status {
        let mut none = vec![(); vrs.len()]; // zero-sized: no allocation
        self.get_values(
            |_| "fmi2GetString",
            Access::String,
            vrs,
            &mut none,
            |_, _| (),
        )
    }
    pub fn set_real(&mut self, vrs: &[u32], values: &[f64]) -> Status {
        self.set_values(
            |n| n.set_real,
            Access::Real,
            vrs,
            values,
            |m, s, v| m.set_real(s, v),
        )
    }
    pub fn set_integer(&mut self, vrs: &[u32], values: &[i32]) -> Status {
        self.set_values(
            |n| n.set_integer,
            Access::Integer,
            vrs,
            values,
            |m, s, v| m.set_integer(s, v),
        )
    }
    /// From `bool`s, or straight from C `fmi2Boolean`s (non-zero is true).
    pub fn set_boolean<I: Copy + Into<i64>>(&mut self, vrs: &[u32], values: &[I]) -> Status {
        self.set_values(
            |n| n.set_boolean,
            Access::Boolean,
            vrs,
            values,
            |m, s, v| m.set_boolean(s, v.into() != 0),
        )
    }
    pub fn set_string(&mut self, vrs: &[u32]) -> Status {
        let none: Vec<()> = vec![(); vrs.len()];
        self.set_values(
            |_| "fmi2SetString",
            Access::String,
            vrs,
            &none,
            |_, _, _| Ok(()),
        )
    }

    pub fn set_real_input_derivatives(
        &mut self,
        vrs: &[u32],
        orders: &[i32],
        values: &[f64],
    ) -> Status {
        const F: &str = "fmi2SetRealInputDerivatives";
        if let Err(s) = self.enter(Call::SetRealInputDerivatives, F) {
            return s;
        }
        if !self.description.can_interpolate_inputs {
            return self.fail(&format!(
                "{F}: this FMU does not interpolate inputs (canInterpolateInputs=false)"
            ));
        }
        for ((vr, order), value) in vrs.iter().zip(orders).zip(values) {
            let v = match self.variable(F, *vr, Access::Real) {
                Ok(v) => v,
                Err(s) => return s,
            };
            if v.causality != Causality::Input {
                return self.fail(&format!("{F}: \"{}\" is not an input", v.name));
            }
            if *order != 1 {
                return self.fail(&format!(
                    "{F}: \"{}\": derivative order {order} is not supported (only order 1)",
                    v.name
                ));
            }
            if !value.is_finite() {
                return self.fail(&format!(
                    "{F}: \"{}\": derivative {value} is not finite",
                    v.name
                ));
            }
            let k = self.entries[*vr as usize].input_position();
            self.input_derivatives[k.expect("an input has a position")] = *value;
        }
        Status::Ok
    }

    pub fn get_real_output_derivatives(
        &mut self,
        vrs: &[u32],
        orders: &[i32],
        values: &mut [f64],
    ) -> Status {
        let f = self.names.get_real_output_derivatives;
        if let Err(s) = self.enter(Call::GetRealOutputDerivatives, f) {
            return s;
        }
        let max_order = self.description.max_output_derivative_order as i32;
        for ((vr, order), value) in vrs.iter().zip(orders).zip(values.iter_mut()) {
            let v = match self.variable(f, *vr, Access::Real) {
                Ok(v) => v,
                Err(s) => return s,
            };
            if v.causality != Causality::Output {
                return self.fail(&format!("{f}: \"{}\" is not an output", v.name));
            }
            if *order < 1 || *order > max_order {
                return self.fail(&format!(
                    "{f}: \"{}\": derivative order {order} is outside 1..={max_order} (maxOutputDerivativeOrder)",
                    v.name
                ));
            }
            match self.model.output_derivative(v.slot, *order) {
                Ok(d) => *value = d,
                Err(message) => return self.fail(&format!("{f}: \"{}\": {message}", v.name)),
            }
        }
        Status::Ok
    }

    pub fn do_step(&mut self, t: f64, h: f64) -> Status {
        if let Err(s) = self.enter_named(Call::DoStep, &|n| n.do_step) {
            return s;
        }
        if !(h > 0.0 && h < f64::INFINITY) {
            return self.fail(&format!(
                "{f}: communicationStepSize = {h} must be positive and finite",
                f = self.names.do_step
            ));
        }
        if !within_ulps(t, self.time) {
            return self.fail(&format!(
                "{f}: currentCommunicationPoint = {t} is not where the last step ended ({})",
                self.time,
                f = self.names.do_step
            ));
        }
        let end = t + h;
        if let Some(stop) = self.stop_time
            && end > stop
            && !within_ulps(end, stop)
        {
            return self.fail(&format!(
                "{f}: the step to {end} passes the stop time {stop}",
                f = self.names.do_step
            ));
        }
        // The model steps in place from a checkpoint of what its step changes, and is rolled
        // back to it on failure: a failed step leaves the model as it was.
        let checkpoint = self.model.checkpoint();
        let log = Log::new(&*self.sink, self.categories);
        let result = self.model.do_step(t, h, &self.input_derivatives, &log);
        if result.is_err() {
            self.model.rollback(checkpoint);
        }
        match result {
            Ok(()) => {
                self.time = end;
                Status::Ok
            }
            Err(StepFailure::Discard(message)) => {
                log.discard(&format!(
                    "{f} from t = {t} with h = {h} discarded, the instance stays at t = {t}: {message}; \
                     restore a saved FMU state and retry with a smaller step", f = self.names.do_step));
                self.state = FmiState::StepFailed;
                Status::Discard
            }
            Err(StepFailure::Error(message)) => self.fail(&format!(
                "{f} at t = {t}: {message}",
                f = self.names.do_step
            )),
        }
    }

    /// Checks a status query (`fmi2GetStatus`, `fmi2Get*Status`) against the table.
    pub fn enter_status_call(&mut self, function: &str) -> Result<(), Status> {
        self.enter(Call::GetStatus, function)
    }

    pub fn get_fmu_state(&mut self) -> Result<Snapshot<M>, Status> {
        self.enter(Call::FmuState, self.names.get_fmu_state)?;
        Ok(Snapshot {
            interface: self.interface,
            state: self.state,
            time: self.time,
            start_time: self.start_time,
            stop_time: self.stop_time,
            input_derivatives: self.input_derivatives.clone(),
            model: self.model.clone(),
            clocks: self.clocks.clone(),
        })
    }

    /// Overwrites an existing snapshot in place (fmi2GetFMUstate with a non-null state).
    pub fn update_fmu_state(&mut self, snapshot: &mut Snapshot<M>) -> Status {
        match self.get_fmu_state() {
            Ok(s) => {
                *snapshot = s;
                Status::Ok
            }
            Err(s) => s,
        }
    }

    pub fn set_fmu_state(&mut self, snapshot: &Snapshot<M>) -> Status {
        let f = self.names.set_fmu_state;
        if let Err(s) = self.enter(Call::FmuState, f) {
            return s;
        }
        if snapshot.interface != self.interface {
            return self.fail(&format!(
                "{f}: the state was taken from a {} instance, this one is {}",
                snapshot.interface.name(),
                self.interface.name()
            ));
        }
        if snapshot.state == FmiState::EventMode
            && self.interface == Interface::CoSimulation
            && !self.event_mode_used
        {
            return self.fail(&format!(
                "{f}: the state was taken in event mode, and this Co-Simulation instance has no event mode (eventModeUsed = false)"
            ));
        }
        self.state = snapshot.state;
        self.time = snapshot.time;
        self.start_time = snapshot.start_time;
        self.stop_time = snapshot.stop_time;
        self.input_derivatives
            .copy_from_slice(&snapshot.input_derivatives);
        self.model = snapshot.model.clone();
        self.clocks = snapshot.clocks.clone();
        self.initial_values_stale = true;
        Status::Ok
    }

    pub fn check_fmu_state_call(&mut self, function: &str) -> Result<(), Status> {
        self.enter(Call::FmuState, function)
    }

    /// The serialized form of a snapshot.
    pub fn serialize(&self, snapshot: &Snapshot<M>) -> Vec<u8> {
        let mut payload = Vec::with_capacity(256);
        let mut w = Writer::new(&mut payload);
        w.u32(u32::from(snapshot.state.code()));
        w.u32(snapshot.interface.code());
        w.f64(snapshot.time);
        w.f64(snapshot.start_time);
        w.bool(snapshot.stop_time.is_some());
        w.f64(snapshot.stop_time.unwrap_or(0.0));
        w.f64s(&snapshot.input_derivatives);
        snapshot.model.encode(&mut w);

        let guid = self.description.guid.as_bytes();
        let mut out = Vec::with_capacity(payload.len() + guid.len() + 32);
        let mut w = Writer::new(&mut out);
        w.bytes(STATE_MAGIC);
        w.u32(STATE_FORMAT_VERSION);
        w.u32(guid.len() as u32);
        w.bytes(guid);
        w.u64(payload.len() as u64);
        w.bytes(&payload);
        let crc = crc32fast::hash(&out);
        Writer::new(&mut out).u32(crc);
        out
    }

    /// Parses a serialized state; every inconsistency is an error naming what is wrong.
    pub fn deserialize(&mut self, bytes: &[u8]) -> Result<Snapshot<M>, Status> {
        let f = self.names.deserialize_fmu_state;
        self.enter(Call::FmuState, f)?;
        match self.parse_state(bytes) {
            Ok(s) => Ok(s),
            Err(message) => Err(self.fail(&format!("{f}: {message}"))),
        }
    }

    fn parse_state(&self, bytes: &[u8]) -> Result<Snapshot<M>, String> {
        if bytes.len() < STATE_MAGIC.len() + 4 || &bytes[..STATE_MAGIC.len()] != STATE_MAGIC {
            return Err("the data is not a serialized state of this FMU (bad magic)".into());
        }
        let (body, crc_bytes) = bytes.split_at(bytes.len() - 4);
        let mut r = Reader::new(&bytes[STATE_MAGIC.len()..]);
        let version = r.u32().map_err(|e| e.0)?;
        if version != STATE_FORMAT_VERSION {
            return Err(format!(
                "serialized state format version {version} is not supported (expected {STATE_FORMAT_VERSION})"
            ));
        }
        let guid_len = r.u32().map_err(|e| e.0)? as usize;
        let guid = r.take(guid_len).map_err(|e| e.0)?;
        if guid != self.description.guid.as_bytes() {
            return Err(format!(
                "the state was serialized by another FMU (GUID {}, this one is {})",
                String::from_utf8_lossy(guid),
                self.description.guid
            ));
        }
        let payload_len = r.u64().map_err(|e| e.0)?;
        if r.remaining().checked_sub(4).map(|n| n as u64) != Some(payload_len) {
            return Err(format!(
                "serialized state is truncated or padded: payload of {payload_len} bytes declared, {} present",
                r.remaining().saturating_sub(4)
            ));
        }
        let crc = u32::from_le_bytes(crc_bytes.try_into().expect("4 bytes"));
        if crc32fast::hash(body) != crc {
            return Err("serialized state is corrupted (CRC-32 mismatch)".into());
        }
        let payload = r.take(payload_len as usize).map_err(|e| e.0)?;
        let mut r = Reader::new(payload);
        let code = r.u32().map_err(|e| e.0)?;
        let interface_code = r.u32().map_err(|e| e.0)?;
        let interface = Interface::from_code(interface_code).ok_or_else(|| {
            format!("serialized state is corrupted: {interface_code} is not an FMI interface")
        })?;
        let state = u16::try_from(code)
            .ok()
            .and_then(FmiState::from_code)
            .filter(|s| !matches!(s, FmiState::Fatal | FmiState::StepInProgress))
            .filter(|s| interface.allows(Call::FmuState, *s))
            .ok_or_else(|| {
                format!("serialized state is corrupted: {code} is not a restorable FMI state")
            })?;
        let time = r.f64().map_err(|e| e.0)?;
        let start_time = r.f64().map_err(|e| e.0)?;
        let stop_defined = r.bool().map_err(|e| e.0)?;
        let stop = r.f64().map_err(|e| e.0)?;
        if !(time.is_finite() && start_time.is_finite() && !(stop_defined && stop.is_nan())) {
            return Err(format!(
                "serialized state is corrupted: time {time}, start time {start_time} or stop time {stop} is not a valid time"
            ));
        }
        let mut input_derivatives = vec![0.0; self.input_derivatives.len()];
        r.f64s_into(&mut input_derivatives).map_err(|e| e.0)?;
        if let Some(d) = input_derivatives.iter().find(|d| !d.is_finite()) {
            return Err(format!(
                "serialized state is corrupted: input derivative {d} is not finite"
            ));
        }
        let mut model = M::new(self.description.dimension);
        model.decode(&mut r).map_err(|e| e.0)?;
        if r.remaining() != 0 {
            return Err(format!(
                "serialized state is corrupted: {} unread bytes",
                r.remaining()
            ));
        }
        Ok(Snapshot {
            interface,
            state,
            time,
            start_time,
            stop_time: stop_defined.then_some(stop),
            input_derivatives,
            clocks: ClockTicks::settled(self.description, &model),
            model,
        })
    }
}
