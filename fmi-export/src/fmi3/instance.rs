//! One FMI 3.0 instance: the version-neutral [`Instance`] of the current state dimension,
//! the FMI 3.0 variables over its table ([`Layout`]) and configuration mode, in which the
//! structural parameter `n` is set (semantics section 12).

use crate::directional::Request;
use crate::entry::FrontEnd;
use crate::instance::{Instance, Snapshot, Status};
use crate::model_exchange::ModelExchange;
use crate::state_abi::SavesStates;
use crate::state_machine::{Call, FmiState};
use crate::state_machine_me::Interface;
use crate::variables::{Access, ModelDescription};

use super::MAX_DIMENSION;
use super::layout::{DIMENSION_VR, Layout};

/// The descriptions of one model by state dimension (1..=[`MAX_DIMENSION`]), made once.
pub type Descriptions<M> = fn(usize) -> &'static ModelDescription<<M as crate::Model>::Slot>;

/// A saved FMU state of an FMI 3.0 instance: its dimension with the instance's state.
pub struct Snapshot3<M> {
    n: usize,
    inner: Snapshot<M>,
}

pub struct Instance3<M: ModelExchange> {
    pub(crate) inner: Instance<M>,
    descriptions: Descriptions<M>,
    layout: Layout,
    /// The dimension the instance runs with, and the one set in configuration mode.
    n: usize,
    pending_n: usize,
    /// The start value of `n` (the dimension after instantiation and reset).
    default_n: usize,
    configuring: bool,
    /// The scalar value references of the call in progress (kept to reuse its allocation).
    scalars: Vec<u32>,
    orders: Vec<i32>,
}

impl<M: ModelExchange> Instance3<M> {
    pub fn new(
        descriptions: Descriptions<M>,
        default_n: usize,
        interface: Interface,
        event_mode_used: bool,
        sink: Box<dyn crate::logger::Sink + Send>,
        logging_on: bool,
    ) -> Self {
        let d = descriptions(default_n);
        let mut inner =
            Instance::with_interface(d, interface, &super::FUNCTION_NAMES, sink, logging_on);
        inner.event_mode_used = event_mode_used && interface == Interface::CoSimulation;
        Self {
            inner,
            descriptions,
            layout: Layout::of(d),
            n: default_n,
            pending_n: default_n,
            default_n,
            configuring: false,
            scalars: Vec::new(),
            orders: Vec::new(),
        }
    }

    /// Refuses every call but the ones configuration mode allows.
    pub fn check_not_configuring(&mut self, function: &str) -> Result<(), Status> {
        if self.configuring {
            Err(self.inner.fail(&format!(
                "{function} is not allowed in configuration mode (call fmi3ExitConfigurationMode first)"
            )))
        } else {
            Ok(())
        }
    }

    /// fmi3EnterInitializationMode: FMI 2.0's fmi2SetupExperiment and
    /// fmi2EnterInitializationMode in one call.
    pub fn enter_initialization_mode(&mut self, start_time: f64, stop_time: Option<f64>) -> Status {
        match self.inner.setup_experiment(start_time, stop_time) {
            Status::Ok => self.inner.enter_initialization_mode(),
            s => s,
        }
    }

    pub fn enter_configuration_mode(&mut self) -> Status {
        const F: &str = "fmi3EnterConfigurationMode";
        if self.configuring || self.inner.state != FmiState::Instantiated {
            let state = if self.configuring {
                "configuration mode"
            } else {
                self.inner.state.name()
            };
            return self.inner.fail(&format!(
                "{F} is not allowed in state {state} (only after instantiation)"
            ));
        }
        self.configuring = true;
        self.pending_n = self.n;
        Status::Ok
    }

    /// Leaves configuration mode; a new `n` re-creates the model with the start values of
    /// that dimension.
    pub fn exit_configuration_mode(&mut self) -> Status {
        const F: &str = "fmi3ExitConfigurationMode";
        if !self.configuring || self.inner.state != FmiState::Instantiated {
            // After an error in configuration mode only fmi3Reset (or freeing) is left.
            let why = if self.configuring {
                "after an error, only fmi3Reset"
            } else {
                "not in configuration mode"
            };
            return self.inner.fail(&format!(
                "{F} is not allowed in state {} ({why})",
                self.inner.state.name()
            ));
        }
        self.configuring = false;
        if self.pending_n != self.n {
            self.redimension(self.pending_n);
        }
        Status::Ok
    }

    fn redimension(&mut self, n: usize) {
        let d = (self.descriptions)(n);
        self.inner.change_description(d);
        self.layout = Layout::of(d);
        self.n = n;
    }

    pub fn reset(&mut self) -> Status {
        self.configuring = false;
        let status = self.inner.reset();
        if status == Status::Ok && self.n != self.default_n {
            self.redimension(self.default_n);
        }
        status
    }

    /// fmi3GetUInt64: only `n` is a UInt64.
    pub fn get_dimension(&mut self, vrs: &[u32], values: &mut [u64]) -> Status {
        self.dimension_values("fmi3GetUInt64", vrs, values.iter_mut(), |inst, value| {
            *value = if inst.configuring {
                inst.pending_n
            } else {
                inst.n
            } as u64;
            Ok(())
        })
    }

    /// fmi3SetUInt64: `n`, in configuration mode, from 1 to [`MAX_DIMENSION`].
    pub fn set_dimension(&mut self, vrs: &[u32], values: &[u64]) -> Status {
        const F: &str = "fmi3SetUInt64";
        self.dimension_values(F, vrs, values.iter(), |inst, &value| {
            // Configuration mode is entered from instantiated only, and an error there
            // leaves it in the error state: either way n is set only while instantiated.
            if inst.inner.state != FmiState::Instantiated {
                return Err(inst.inner.fail(&format!(
                    "{F}: \"n\" is a structural parameter: set it in configuration mode or before initialization, not in state {}",
                    inst.inner.state.name()
                )));
            }
            match usize::try_from(value) {
                Ok(n) if (1..=MAX_DIMENSION).contains(&n) => {
                    inst.pending_n = n;
                    // Outside configuration mode (fmpy's simulate_fmu sets start values
                    // right after instantiation) the new dimension applies at once.
                    if !inst.configuring && n != inst.n {
                        inst.redimension(n);
                    }
                    Ok(())
                }
                _ => Err(inst.inner.fail(&format!(
                    "{F}: n = {value} is outside 1..={MAX_DIMENSION}: this binary serves state dimensions up to {MAX_DIMENSION}"
                ))),
            }
        })
    }

    /// The shared shape of fmi3GetUInt64 and fmi3SetUInt64: one value per value reference,
    /// each of which must be `n`'s; `each` handles the values in turn, and the first error
    /// ends the call.
    fn dimension_values<V>(
        &mut self,
        function: &str,
        vrs: &[u32],
        values: impl ExactSizeIterator<Item = V>,
        mut each: impl FnMut(&mut Self, V) -> Result<(), Status>,
    ) -> Status {
        if let Err(s) = self.value_count(function, vrs.len(), values.len()) {
            return s;
        }
        for (&vr, value) in vrs.iter().zip(values) {
            if vr != DIMENSION_VR {
                return self.wrong_type(function, vr, "UInt64");
            }
            if let Err(s) = each(self, value) {
                return s;
            }
        }
        Status::Ok
    }

    /// The error of a call whose value array does not match its variables.
    fn value_count(
        &mut self,
        function: &str,
        expected: usize,
        n_values: usize,
    ) -> Result<(), Status> {
        self.inner.require(expected == n_values, || {
            format!(
                "{function}: nValues = {n_values}, but the value references hold {expected} values"
            )
        })
    }

    #[cold]
    fn wrong_type(&mut self, function: &str, vr: u32, ty: &str) -> Status {
        let d = self.inner.description;
        let clock = self.layout.clock_of(vr, d.clocks.len());
        let message = if vr == DIMENSION_VR {
            format!("{function}: value reference {vr} is \"n\", a UInt64 variable, not {ty}")
        } else if let Some(k) = clock {
            format!(
                "{function}: value reference {vr} is \"{}\", a Clock, not {ty}",
                d.clocks[k].name
            )
        } else {
            match self.layout.get(vr) {
                Some(g) => format!(
                    "{function}: value reference {vr} is \"{}\", a {} variable, not {ty}",
                    g.name,
                    fmi3_type_name(self.layout.access(d, g))
                ),
                None => format!(
                    "{function}: unknown value reference {vr} (this FMU has value references 0..={})",
                    self.layout.variables.len()
                ),
            }
        };
        self.inner.fail(&message)
    }

    /// The scalar value references of FMI 3.0 variables `vrs` of family `access` into
    /// `self.scalars`, checked against `n_values`.
    fn scalars_of(
        &mut self,
        function: &str,
        access: Access,
        vrs: &[u32],
        n_values: usize,
    ) -> Result<(), Status> {
        self.check_not_configuring(function)?;
        self.scalars.clear();
        let d = self.inner.description;
        for &vr in vrs {
            match self.layout.get(vr) {
                Some(g) if self.layout.access(d, g) == access => {
                    self.scalars.extend_from_slice(&g.elements)
                }
                _ => return Err(self.wrong_type(function, vr, fmi3_type_name(access))),
            }
        }
        self.value_count(function, self.scalars.len(), n_values)
    }

    /// fmi3GetDirectionalDerivative: the variables `knowns` and `unknowns` spread into
    /// their elements (row-major), as many as `seed` and `sensitivity` hold.
    pub fn get_directional_derivative(&mut self, request: Request) -> Status {
        const F: &str = "fmi3GetDirectionalDerivative";
        let spread = |this: &mut Self, vrs: &[u32], count: usize| {
            this.scalars_of(F, Access::Real, vrs, count)
                .map(|()| std::mem::take(&mut this.scalars))
        };
        let known = match spread(self, request.knowns, request.seed.len()) {
            Ok(known) => known,
            Err(s) => return s,
        };
        let unknown = match spread(self, request.unknowns, request.sensitivity.len()) {
            Ok(unknown) => unknown,
            Err(s) => return s,
        };
        let scalar = Request {
            unknowns: &unknown,
            knowns: &known,
            seed: request.seed,
            sensitivity: request.sensitivity,
        };
        let status = self.inner.directional_derivative(F, scalar);
        self.scalars = unknown;
        status
    }

    /// The shared shape of the typed getters and setters: the scalar value references of
    /// FMI 3.0 variables `vrs` (checked against `n_values`), then `access` of the
    /// version-neutral instance over them.
    #[inline]
    fn on_scalars(
        &mut self,
        function: &str,
        family: Access,
        vrs: &[u32],
        n_values: usize,
        access: impl FnOnce(&mut Instance<M>, &[u32]) -> Status,
    ) -> Status {
        if let Err(s) = self.scalars_of(function, family, vrs, n_values) {
            return s;
        }
        let scalars = std::mem::take(&mut self.scalars);
        let status = access(&mut self.inner, &scalars);
        self.scalars = scalars;
        status
    }

    pub fn get_float64(&mut self, vrs: &[u32], values: &mut [f64]) -> Status {
        let first_beyond_table = self.layout.time_vr();
        if vrs.iter().any(|&vr| vr >= first_beyond_table) {
            return self.get_float64_with_time(vrs, values);
        }
        self.on_scalars("fmi3GetFloat64", Access::Real, vrs, values.len(), |i, s| {
            i.get_real(s, values)
        })
    }

    /// A get that includes the independent variable or the event indicators: one variable
    /// at a time.
    #[cold]
    fn get_float64_with_time(&mut self, vrs: &[u32], values: &mut [f64]) -> Status {
        const F: &str = "fmi3GetFloat64";
        if let Err(s) = self.check_not_configuring(F) {
            return s;
        }
        let time_vr = self.layout.time_vr();
        let indicators_vr = self.layout.event_indicators_vr();
        let indicators = self.inner.description.event_indicators;
        let mut at = 0;
        for &vr in vrs {
            let count = match self.layout.get(vr) {
                _ if vr == time_vr => 1,
                _ if vr == indicators_vr && indicators > 0 => indicators,
                Some(g) => g.elements.len(),
                None => return self.wrong_type(F, vr, "Float64"),
            };
            let Some(these) = values.get_mut(at..at + count) else {
                return self.inner.fail(&format!(
                    "{F}: nValues = {} is fewer than the value references hold",
                    values.len()
                ));
            };
            let status = if vr == time_vr {
                these[0] = self.inner.time();
                Status::Ok
            } else if vr == indicators_vr {
                self.inner.get_event_indicators(these)
            } else {
                self.get_float64(&[vr], these)
            };
            if status != Status::Ok {
                return status;
            }
            at += count;
        }
        self.value_count(F, at, values.len())
            .err()
            .unwrap_or(Status::Ok)
    }

    pub fn set_float64(&mut self, vrs: &[u32], values: &[f64]) -> Status {
        self.on_scalars("fmi3SetFloat64", Access::Real, vrs, values.len(), |i, s| {
            i.set_real(s, values)
        })
    }

    pub fn get_int32(&mut self, vrs: &[u32], values: &mut [i32]) -> Status {
        self.on_scalars(
            "fmi3GetInt32",
            Access::Integer,
            vrs,
            values.len(),
            |i, s| i.get_integer(s, values),
        )
    }

    pub fn set_int32(&mut self, vrs: &[u32], values: &[i32]) -> Status {
        self.on_scalars(
            "fmi3SetInt32",
            Access::Integer,
            vrs,
            values.len(),
            |i, s| i.set_integer(s, values),
        )
    }

    pub fn get_boolean(&mut self, vrs: &[u32], values: &mut [bool]) -> Status {
        self.on_scalars(
            "fmi3GetBoolean",
            Access::Boolean,
            vrs,
            values.len(),
            |i, s| i.get_boolean(s, values),
        )
    }

    pub fn set_boolean(&mut self, vrs: &[u32], values: &[bool]) -> Status {
        self.on_scalars(
            "fmi3SetBoolean",
            Access::Boolean,
            vrs,
            values.len(),
            |i, s| i.set_boolean(s, values),
        )
    }

    /// fmi3GetClock: whether each clock is active (in event mode only); reading a clock
    /// deactivates it. Nothing is read unless every value reference is a clock's.
    pub fn get_clock(&mut self, vrs: &[u32], values: &mut [bool]) -> Status {
        const F: &str = "fmi3GetClock";
        if let Err(s) = self.check_not_configuring(F) {
            return s;
        }
        if let Err(s) = self.inner.enter(Call::GetClock, F) {
            return s;
        }
        let clocks = self.inner.description.clocks.len();
        if let Some(&vr) = vrs
            .iter()
            .find(|&&vr| self.layout.clock_of(vr, clocks).is_none())
        {
            return self.wrong_type(F, vr, "Clock");
        }
        for (&vr, value) in vrs.iter().zip(values) {
            if let Some(k) = self.layout.clock_of(vr, clocks) {
                *value = self.inner.clocks.take(k);
            }
        }
        Status::Ok
    }

    /// fmi3SetClock: the FMU's clocks are outputs, which the importer does not set.
    pub fn set_clock(&mut self, vrs: &[u32]) -> Status {
        const F: &str = "fmi3SetClock";
        let d = self.inner.description;
        match vrs.first() {
            Some(&vr) => match self.layout.clock_of(vr, d.clocks.len()) {
                Some(k) => self.inner.fail(&format!(
                    "{F}: \"{}\" is an output clock: the FMU ticks it, the importer only reads it with fmi3GetClock",
                    d.clocks[k].name
                )),
                None => self.wrong_type(F, vr, "Clock"),
            },
            None => Status::Ok,
        }
    }

    /// fmi3EnterStepMode: from the event mode of Co-Simulation back to stepping.
    pub fn enter_step_mode(&mut self) -> Status {
        self.inner.enter_step_mode("fmi3EnterStepMode")
    }

    /// After fmi3DoStep: whether an event of the model's clocks happened in the step
    /// (eventHandlingNeeded), for an instance with event mode; false without it.
    pub fn step_ticked(&mut self) -> bool {
        self.inner.event_mode_used
            && self
                .inner
                .clocks
                .note_step(self.inner.description, &self.inner.model)
    }

    /// A get or set of a type the FMU has no variables of: refused for any value reference.
    pub fn no_variables_of(&mut self, function: &str, ty: &str, vrs: &[u32]) -> Status {
        match vrs.first() {
            Some(&vr) => self.wrong_type(function, vr, ty),
            None => Status::Ok,
        }
    }

    /// fmi3GetOutputDerivatives: each element of an array output with the order given
    /// for the array.
    pub fn get_output_derivatives(
        &mut self,
        vrs: &[u32],
        orders: &[i32],
        values: &mut [f64],
    ) -> Status {
        const F: &str = "fmi3GetOutputDerivatives";
        if let Err(s) = self.scalars_of(F, Access::Real, vrs, values.len()) {
            return s;
        }
        self.orders.clear();
        for (&vr, &order) in vrs.iter().zip(orders) {
            let count = self.layout.get(vr).map_or(0, |g| g.elements.len());
            self.orders.extend(std::iter::repeat_n(order, count));
        }
        let (scalars, orders) = (
            std::mem::take(&mut self.scalars),
            std::mem::take(&mut self.orders),
        );
        let status = self
            .inner
            .get_real_output_derivatives(&scalars, &orders, values);
        (self.scalars, self.orders) = (scalars, orders);
        status
    }
}

impl<M: ModelExchange> SavesStates for Instance3<M> {
    type Saved = Snapshot3<M>;
    const STATE_ARGUMENT: &'static str = "FMUState";
    const SIZE_FUNCTION: &'static str = "fmi3SerializedFMUStateSize";

    fn check_state_call(&mut self, function: &str) -> Result<(), Status> {
        self.check_not_configuring(function)?;
        self.inner.check_fmu_state_call(function)
    }

    fn save(&mut self) -> Result<Snapshot3<M>, Status> {
        self.check_not_configuring("fmi3GetFMUState")?;
        Ok(Snapshot3 {
            n: self.n,
            inner: self.inner.get_fmu_state()?,
        })
    }

    fn save_into(&mut self, snapshot: &mut Snapshot3<M>) -> Status {
        match self.save() {
            Ok(s) => {
                *snapshot = s;
                Status::Ok
            }
            Err(s) => s,
        }
    }

    fn restore(&mut self, snapshot: &Snapshot3<M>) -> Status {
        const F: &str = "fmi3SetFMUState";
        if let Err(s) = self.check_not_configuring(F) {
            return s;
        }
        if snapshot.n != self.n {
            return self.inner.fail(&format!(
                "{F}: the state was taken with n = {}, this instance has n = {}",
                snapshot.n, self.n
            ));
        }
        self.inner.set_fmu_state(&snapshot.inner)
    }

    fn serialize(&self, snapshot: &Snapshot3<M>) -> Vec<u8> {
        self.inner.serialize(&snapshot.inner)
    }

    /// A serialized state carries the GUID of its dimension's variable table: one of
    /// another n is refused by it.
    fn deserialize(&mut self, bytes: &[u8]) -> Result<Snapshot3<M>, Status> {
        self.check_not_configuring("fmi3DeserializeFMUState")?;
        Ok(Snapshot3 {
            n: self.n,
            inner: self.inner.deserialize(bytes)?,
        })
    }
}

impl<M: ModelExchange> FrontEnd for Instance3<M> {
    type Model = M;
    const VALUE_ARGUMENTS: &'static str = "valueReferences or values";

    #[inline]
    fn core(&mut self) -> &mut Instance<M> {
        &mut self.inner
    }
    #[inline]
    fn check_configured(&mut self, function: &str) -> Result<(), Status> {
        self.check_not_configuring(function)
    }
    #[inline]
    fn admit(&mut self, _call: Call, function: &str) -> Result<(), Status> {
        self.check_not_configuring(function)
    }
    fn reset(&mut self) -> Status {
        Instance3::reset(self)
    }
}

/// The FMI 3.0 type of an accessor family.
fn fmi3_type_name(access: Access) -> &'static str {
    match access {
        Access::Real => "Float64",
        Access::Integer => "Int32",
        Access::Boolean => "Boolean",
        Access::String => "String",
    }
}
