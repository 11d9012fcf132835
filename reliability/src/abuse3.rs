//! The FMI 3.0 abuse harness: seeded random call sequences on Co-Simulation and Model
//! Exchange instances of both FMUs through their `fmi3*` functions, each instance shadowed
//! by the FMI 3.0 state machine as the standard (FMI 3.0 sections 3.2 and 4.2, the status
//! rules of section 2.2.3) and docs/fmi3.md state it, written from those and not from
//! `fmi-export`:
//!
//! - configuration mode: entered only from instantiated; `n` (value reference 0, a UInt64)
//!   set there or right after instantiation and nowhere else, 1..=16 accepted, anything else
//!   refused with a message naming the range; leaving it with a new n resizes every array
//!   (`x` then has n elements: a get of the old size is refused);
//! - initialization, step mode (Co-Simulation), event and continuous-time mode (Model
//!   Exchange), terminated, reset; a call outside the states that allow it is fmi3Error with
//!   a message naming the call;
//! - Co-Simulation with event mode (half the Co-Simulation instances are made with
//!   eventModeUsed): event mode after initialization and wherever a step returns
//!   eventHandlingNeeded, fmi3EnterEventMode from step mode, fmi3UpdateDiscreteStates settled
//!   at once, fmi3EnterStepMode back, and all of them refused without eventModeUsed;
//!   `fmi3GetClock` of the controller's output Clock in event mode only (the plant has none);
//! - the after-error rule: after fmi3Error the instance is in the error state, where every
//!   call that changes it is refused except fmi3Reset and fmi3SetFMUState with a state of
//!   its own (both then succeed) and fmi3FreeInstance; getters are not judged there (the
//!   standard allows them for diagnosis only);
//! - FMU states: get, set, free, serialize, deserialize; a freed state and a state of an
//!   instance of another n refused; a serialized blob truncated, emptied, with one byte
//!   changed, or of another n, refused by fmi3DeserializeFMUState;
//! - every call on a freed instance and on a double-freed one returns fmi3Error (as long as no
//!   live instance has reused the address); double frees are silent;
//! - cross-version pointers: an FMI 2.0 component of the same library passed to `fmi3*`
//!   functions and an FMI 3.0 instance passed to `fmi2*` functions are refused (fmi3Error,
//!   fmi2Error) and nothing happens to them (fmi2FreeInstance of an FMI 3.0 instance does not
//!   free it, nor fmi3FreeInstance an FMI 2.0 component); an FMU state of one version set
//!   into an instance of the other is refused;
//! - wrong value references (unknown ones, ones of another type), null pointers, and value
//!   arrays whose size (nValues) does not match the variables' elements for the current n.

use rand::Rng;
use rand::rngs::StdRng;

use fmi_sys::fmi3::{fmi3Instance, fmi3ValueReference};
use fmu_host::fmi2::instance::FmuState as Fmi2State;
use fmu_host::fmi3::instance::{FmuState, Instance, InstanceOptions};
use fmu_host::fmi3::library::Library;
use fmu_host::library::Interface;
use fmu_host::status::{DISCARD, ERROR, OK, Status, WARNING, status_name};
use std::sync::Arc;

use crate::fmi3::{N_VR, lib3};
use crate::harness::{self, Pool, Report, Scaffold};
use crate::{Inst, Which};

/// The state of an FMI 3.0 instance as far as the harness knows.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum State3 {
    Instantiated,
    Configuration,
    Initialization,
    /// Co-Simulation.
    Step,
    /// Co-Simulation, after fmi3DoStep returned fmi3Discard.
    StepDiscarded,
    /// Model Exchange.
    Event,
    /// Model Exchange.
    Continuous,
    Terminated,
    Error,
}

/// What a call must return.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Expect {
    Ok,
    /// fmi3OK, or fmi3Discard (a step the model cannot take).
    OkOrDiscard,
    Error,
    /// Not judged.
    Any,
}

/// An FMU state the harness took, with what the instance was when it was taken.
struct Saved {
    state: FmuState,
    shadow: State3,
    n: u64,
    time: f64,
}

/// A live instance and what the harness knows of it.
struct Entry {
    inst: Instance,
    which: Which,
    state: State3,
    /// The dimension in force (and the one pending in configuration mode).
    n: u64,
    pending_n: u64,
    /// The independent variable (Co-Simulation: the next communication point).
    time: f64,
    /// Whether the error state was entered in configuration mode (the instance then stays
    /// there until reset).
    error_in_configuration: bool,
    /// Co-Simulation made with eventModeUsed: event mode after initialization and after a
    /// step that asks for it, step mode again through fmi3EnterStepMode.
    event_mode_used: bool,
    saved: Vec<Saved>,
}

/// A freed instance's address, with the library that made it.
struct Freed {
    lib: Arc<Library>,
    c: fmi3Instance,
}

pub struct Harness {
    base: Scaffold,
    live: Vec<Entry>,
    freed: Vec<Freed>,
    /// Freed FMU states (their addresses).
    freed_states: Vec<FmuState>,
    /// Live FMU states the harness no longer uses (their instance refused to free them):
    /// a freed state's address that is one of these is not judged.
    orphans: Vec<FmuState>,
}

/// The largest n the harness sets (docs/fmi3.md: one binary serves 1..=16).
const MAX_N: u64 = 16;

/// Elements of `name` in an instance of dimension n.
fn elements(inst: &Instance, name: &str, n: u64) -> usize {
    inst.lib
        .md
        .variable(name)
        .map_or(0, |v| v.elements(|_| n as usize))
}

fn vr(inst: &Instance, name: &str) -> u32 {
    inst.lib.md.variable(name).map_or(u32::MAX, |v| v.vr)
}

/// A scalar input of each FMU (the per-state array both have is `x`: the controller's
/// measured state, the plant's state).
fn scalar_input(which: Which) -> &'static str {
    match which {
        Which::Etsmc => "y",
        Which::Plant => "u",
    }
}

fn interface_of(inst: &Instance) -> Interface {
    inst.interface
}

impl Harness {
    pub fn new(seed: u64) -> Harness {
        Harness {
            base: Scaffold::new(seed, "fmi3"),
            live: Vec::new(),
            freed: Vec::new(),
            freed_states: Vec::new(),
            orphans: Vec::new(),
        }
    }

    fn rng(&mut self) -> &mut StdRng {
        &mut self.base.rng
    }

    /// Records `s` of `f` and checks it against `e`; a refusal of a live instance must log a
    /// message naming `f`.
    fn judge(&mut self, i: Option<usize>, f: &'static str, s: Status, e: Expect) {
        if let Some(i) = i {
            let text = self.live[i].inst.log.take_text();
            // fmi3SerializeFMUState asks fmi3SerializedFMUStateSize first
            let named = text.contains(f)
                || (f == "fmi3SerializeFMUState" && text.contains("fmi3SerializedFMUStateSize"));
            if s == ERROR && !named {
                let state = self.live[i].state;
                self.base.recorder.violation(format!(
                    "{f} refused in {state:?} without naming the call: {text}"
                ));
            }
        }
        self.judge_status(i, f, s, e);
    }

    /// [`Self::judge`] without the check of the message; a live instance's fmi3Error puts it
    /// in the error state.
    fn judge_status(&mut self, i: Option<usize>, f: &'static str, s: Status, e: Expect) {
        let r = &mut self.base.recorder;
        r.rec(f, s);
        let fine = match e {
            Expect::Ok => s == OK || s == WARNING,
            Expect::OkOrDiscard => s == OK || s == WARNING || s == DISCARD,
            Expect::Error => s == ERROR,
            Expect::Any => true,
        };
        if !fine {
            let state = i.map_or("a freed or foreign pointer".to_string(), |i| {
                format!("{:?}", self.live[i].state)
            });
            r.violation(format!(
                "{f} in {state} returned {} (expected {e:?})",
                status_name(s)
            ));
        }
        if let Some(i) = i
            && s == ERROR
        {
            let entry = &mut self.live[i];
            if entry.state != State3::Error {
                entry.error_in_configuration = entry.state == State3::Configuration;
            }
            entry.state = State3::Error;
        }
    }

    /// The expectation of a call allowed in `states` (and fmi3Error elsewhere), with `bad`
    /// arguments it must be fmi3Error wherever.
    fn allowed_in(&self, i: usize, states: &[State3], bad: bool) -> Expect {
        let state = self.live[i].state;
        if !states.contains(&state) || bad {
            Expect::Error
        } else {
            Expect::Ok
        }
    }

    fn instantiate(&mut self, which: Which, interface: Interface) {
        let name = format!("abuse3-{}", self.base.recorder.report.instances_created);
        let event_mode_used = interface == Interface::CoSimulation && self.rng().gen_bool(0.5);
        match Instance::instantiate(
            lib3(which),
            InstanceOptions {
                name: &name,
                interface,
                logging_on: true,
                event_mode_used,
                ..Default::default()
            },
        ) {
            Ok(inst) => {
                self.freed.retain(|f| f.c != inst.c);
                self.live.push(Entry {
                    inst,
                    which,
                    state: State3::Instantiated,
                    n: 2,
                    pending_n: 2,
                    time: 0.0,
                    error_in_configuration: false,
                    event_mode_used,
                    saved: Vec::new(),
                });
                self.base
                    .recorder
                    .instantiated("fmi3Instantiate", "instance", self.live.len());
            }
            Err(msgs) => {
                self.base.recorder.tally("fmi3Instantiate", "NULL");
                self.base
                    .recorder
                    .violation(format!("valid instantiation refused: {msgs:?}"));
            }
        }
    }

    /// Configuration mode and `n`.
    fn configure(&mut self, i: usize) {
        let choice = self.rng().gen_range(0..6);
        let state = self.live[i].state;
        let inst = &self.live[i].inst;
        match choice {
            0 => {
                let s = inst.enter_configuration_mode();
                let e = self.allowed_in(i, &[State3::Instantiated], false);
                self.judge(Some(i), "fmi3EnterConfigurationMode", s, e);
                if s == OK {
                    let entry = &mut self.live[i];
                    entry.state = State3::Configuration;
                    entry.pending_n = entry.n;
                }
            }
            1 => {
                let s = inst.exit_configuration_mode();
                let e = self.allowed_in(i, &[State3::Configuration], false);
                self.judge(Some(i), "fmi3ExitConfigurationMode", s, e);
                if s == OK {
                    let entry = &mut self.live[i];
                    entry.state = State3::Instantiated;
                    if entry.pending_n != entry.n {
                        entry.n = entry.pending_n;
                        entry.saved_into_freed(&mut self.freed_states);
                    }
                }
            }
            2 | 3 => {
                let n = match self.rng().gen_range(0..8) {
                    0 => 0,
                    1 => MAX_N + 1,
                    2 => u64::MAX,
                    _ => self.base.rng.gen_range(1..=MAX_N),
                };
                let bad_count = self.base.rng.gen_bool(0.1);
                let values = if bad_count { vec![n, n] } else { vec![n] };
                let s = self.live[i].inst.set_uint64(&[N_VR], &values);
                let in_range = (1..=MAX_N).contains(&n);
                let e = self.allowed_in(
                    i,
                    &[State3::Configuration, State3::Instantiated],
                    bad_count || !in_range,
                );
                let out_of_range = !in_range
                    && !bad_count
                    && matches!(state, State3::Configuration | State3::Instantiated);
                if out_of_range {
                    let text = self.live[i].inst.log.messages();
                    let said = text.iter().any(|m| m.message.contains("outside 1..=16"));
                    if s == ERROR && !said {
                        self.base
                            .recorder
                            .violation(format!("n = {n} refused without naming 1..=16"));
                    }
                    self.base
                        .recorder
                        .mark("fmi3SetUInt64 (n out of range)", status_name(s));
                }
                self.judge(Some(i), "fmi3SetUInt64", s, e);
                if s == OK {
                    let entry = &mut self.live[i];
                    entry.pending_n = n;
                    if state == State3::Instantiated && entry.n != n {
                        entry.n = n;
                        entry.saved_into_freed(&mut self.freed_states);
                    }
                }
            }
            4 => {
                // A Float64 variable read in configuration mode (only n is there).
                let count = elements(inst, "C", self.live[i].n);
                let mut out = vec![0.0; count];
                let s = inst.get_float64(&[vr(inst, "C")], &mut out);
                let e = match state {
                    State3::Configuration => Expect::Error,
                    _ => Expect::Any,
                };
                self.judge(Some(i), "fmi3GetFloat64", s, e);
            }
            _ => {
                let mut out = [0u64];
                let s = inst.get_uint64(&[N_VR], &mut out);
                let _ = inst.log.take_text();
                self.judge_status(Some(i), "fmi3GetUInt64", s, Expect::Any);
                let entry = &self.live[i];
                let expected = if state == State3::Configuration {
                    entry.pending_n
                } else {
                    entry.n
                };
                if s == OK && state != State3::Error && out[0] != expected {
                    self.base.recorder.violation(format!(
                        "fmi3GetUInt64(n) = {} in {state:?}, set {expected}",
                        out[0]
                    ));
                }
            }
        }
    }

    /// Initialization and the mode changes of both interfaces.
    fn lifecycle(&mut self, i: usize) {
        use State3::*;
        let me = interface_of(&self.live[i].inst) == Interface::ModelExchange;
        let events = me || self.live[i].event_mode_used;
        let choice = self.rng().gen_range(0..11);
        let inst = &self.live[i].inst;
        let (f, s, e, next): (&'static str, Status, Expect, Option<State3>) = match choice {
            0 => {
                let s = inst.enter_initialization_mode(None, 0.0, None);
                (
                    "fmi3EnterInitializationMode",
                    s,
                    self.allowed_in(i, &[Instantiated], false),
                    Some(Initialization),
                )
            }
            1 => (
                "fmi3ExitInitializationMode",
                inst.exit_initialization_mode(),
                self.allowed_in(i, &[Initialization], false),
                Some(if events { Event } else { Step }),
            ),
            2 => {
                // Co-Simulation: from step mode, with eventModeUsed only; after a discarded
                // step not judged.
                let e = match (me, self.live[i].event_mode_used, self.live[i].state) {
                    (true, _, _) => self.allowed_in(i, &[Event, Continuous], false),
                    (false, true, StepDiscarded) => Expect::Any,
                    (false, true, _) => self.allowed_in(i, &[Step], false),
                    (false, false, _) => Expect::Error,
                };
                (
                    "fmi3EnterEventMode",
                    inst.enter_event_mode(),
                    e,
                    Some(Event),
                )
            }
            3 => (
                "fmi3EnterContinuousTimeMode",
                inst.enter_continuous_time_mode(),
                self.allowed_in(i, if me { &[Event] } else { &[] }, false),
                Some(Continuous),
            ),
            4 => (
                "fmi3EnterStepMode",
                inst.enter_step_mode(),
                // Co-Simulation with eventModeUsed, from event mode; made without it, a
                // Co-Simulation instance is in step mode already.
                if !me && self.live[i].event_mode_used {
                    self.allowed_in(i, &[Event], false)
                } else {
                    Expect::Error
                },
                Some(Step),
            ),
            9 => {
                let (s, _) = inst.update_discrete_states();
                (
                    "fmi3UpdateDiscreteStates",
                    s,
                    self.allowed_in(i, &[Event], !events),
                    None,
                )
            }
            10 => {
                // the controller's output Clock (the plant has none): in event mode only
                let clock = vr(inst, "event");
                let mut ticked = [false];
                let s = inst.get_clock(&[clock], &mut ticked);
                let e = self.allowed_in(i, &[Event], clock == u32::MAX);
                ("fmi3GetClock", s, e, None)
            }
            5 => (
                "fmi3Terminate",
                inst.terminate(),
                self.allowed_in(i, &[Step, StepDiscarded, Event, Continuous], false),
                Some(Terminated),
            ),
            6 => ("fmi3Reset", inst.reset(), Expect::Ok, Some(Instantiated)),
            7 if me => {
                let (s, _) = inst.update_discrete_states();
                (
                    "fmi3UpdateDiscreteStates",
                    s,
                    self.allowed_in(i, &[Event], false),
                    None,
                )
            }
            7 => {
                let entry = &self.live[i];
                let h = match self.base.rng.gen_range(0..10) {
                    0 => -1e-3,
                    1 => f64::NAN,
                    _ => 1e-3,
                };
                let (s, _) = entry.inst.do_step(entry.time, h);
                let bad = h.is_nan() || h <= 0.0;
                let e = match self.allowed_in(i, &[Step], bad) {
                    Expect::Ok => Expect::OkOrDiscard,
                    e => e,
                };
                if s == OK {
                    self.live[i].time += h;
                }
                let next = (s == DISCARD).then_some(StepDiscarded);
                ("fmi3DoStep", s, e, next)
            }
            _ if me => {
                let entry = &self.live[i];
                let (s, _, _) = entry.inst.completed_integrator_step();
                (
                    "fmi3CompletedIntegratorStep",
                    s,
                    self.allowed_in(i, &[Continuous], false),
                    None,
                )
            }
            _ => {
                // fmi3GetOutputDerivatives of the first output, order 1: in step mode
                let output = if self.live[i].which == Which::Etsmc {
                    "u"
                } else {
                    "y"
                };
                let mut out = [0.0];
                let s = inst.get_output_derivatives(&[vr(inst, output)], &[1], &mut out);
                let e = match self.live[i].state {
                    Step => Expect::Ok,
                    Instantiated | Configuration | Initialization => Expect::Error,
                    _ => Expect::Any,
                };
                ("fmi3GetOutputDerivatives", s, e, None)
            }
        };
        let state_before = self.live[i].state;
        self.judge(Some(i), f, s, e);
        if s == OK || s == WARNING || s == DISCARD {
            let entry = &mut self.live[i];
            if f == "fmi3Reset" {
                entry.n = 2;
                entry.pending_n = 2;
                entry.time = 0.0;
                entry.saved_into_freed(&mut self.freed_states);
            }
            if let Some(next) = next {
                entry.state = next;
            }
            if f == "fmi3EnterEventMode" && state_before == Event {
                entry.state = Event;
            }
        }
    }

    /// Values: gets and sets of the right and the wrong sizes, types and references.
    fn values(&mut self, i: usize) {
        use State3::*;
        let which = self.live[i].which;
        let me = interface_of(&self.live[i].inst) == Interface::ModelExchange;
        let state = self.live[i].state;
        let n = self.live[i].n;
        let (array, scalar) = ("x", scalar_input(which));
        let choice = self.rng().gen_range(0..7);
        let wrong_size = self.base.rng.gen_bool(0.3);
        let inst = &self.live[i].inst;
        // Where the standard lets a master read values: not in configuration mode (only
        // structural parameters); in instantiated and error not judged.
        let readable_judged = |e: Expect| match state {
            Instantiated | Error => Expect::Any,
            _ if wrong_size => Expect::Error,
            Configuration => Expect::Error,
            _ => e,
        };
        match choice {
            0 | 1 => {
                // the per-state array
                let count = elements(inst, array, n);
                let count = if wrong_size { count + 1 } else { count };
                let mut out = vec![0.0; count];
                let s = inst.get_float64(&[vr(inst, array)], &mut out);
                let e = readable_judged(Expect::Ok);
                if wrong_size {
                    self.base.recorder.report.invalid_argument_calls += 1;
                }
                self.judge(Some(i), "fmi3GetFloat64", s, e);
            }
            2 => {
                // inputs: the controller's x (n elements) or the plant's u
                let name = if which == Which::Etsmc { array } else { scalar };
                let count = elements(inst, name, n).max(1);
                let count = if wrong_size { count + 1 } else { count };
                let values: Vec<f64> = (0..count)
                    .map(|_| self.base.rng.gen_range(-5.0..5.0))
                    .collect();
                let s = inst.set_float64(&[vr(inst, name)], &values);
                // (Co-Simulation's event mode takes inputs too: FMI 3.0 section 4.2)
                let states: &[State3] = if me {
                    &[Instantiated, Initialization, Event, Continuous]
                } else {
                    &[Instantiated, Initialization, Step, Event]
                };
                if wrong_size {
                    self.base.recorder.report.invalid_argument_calls += 1;
                }
                let e = self.allowed_in(i, states, wrong_size);
                self.judge(Some(i), "fmi3SetFloat64", s, e);
            }
            3 => {
                // an unknown value reference, or one of another type
                let unknown = inst.lib.md.unknown_vr() + self.base.rng.gen_range(0..3);
                let (f, s) = if self.base.rng.gen_bool(0.5) {
                    let mut out = [0.0];
                    ("fmi3GetFloat64", inst.get_float64(&[unknown], &mut out))
                } else {
                    // n is a UInt64; an Int32 getter on it is refused
                    let mut out = [0];
                    ("fmi3GetInt32", inst.get_int32(&[N_VR], &mut out))
                };
                self.base.recorder.report.invalid_argument_calls += 1;
                let e = if state == Error {
                    Expect::Any
                } else {
                    Expect::Error
                };
                self.judge(Some(i), f, s, e);
            }
            4 => {
                // null arguments
                let c = inst.c;
                let table = &inst.lib.table;
                let (f, s) = match self.base.rng.gen_range(0..3) {
                    0 => {
                        let mut out = [0.0; 4];
                        // SAFETY: a null value-reference array with a count: the FMU must
                        // refuse it without reading.
                        ("fmi3GetFloat64", unsafe {
                            table.fmi3GetFloat64(c, std::ptr::null(), 1, out.as_mut_ptr(), 1)
                        })
                    }
                    1 => {
                        let vrs: [fmi3ValueReference; 1] = [vr(inst, scalar)];
                        // SAFETY: a null value array with a count, refused unread.
                        ("fmi3SetFloat64", unsafe {
                            table.fmi3SetFloat64(c, vrs.as_ptr(), 1, std::ptr::null(), 1)
                        })
                    }
                    _ => {
                        // SAFETY: a null FMU-state out pointer, refused unwritten.
                        ("fmi3GetFMUState", unsafe {
                            table.fmi3GetFMUState(c, std::ptr::null_mut())
                        })
                    }
                };
                self.base.recorder.report.invalid_argument_calls += 1;
                self.judge(Some(i), f, s, Expect::Error);
            }
            5 if me => {
                // continuous states: the count the FMU reports, or one more
                let (s, nx) = inst.number_of_continuous_states();
                let _ = inst.log.take_text();
                self.judge_status(Some(i), "fmi3GetNumberOfContinuousStates", s, Expect::Any);
                if s != OK {
                    return;
                }
                let expected = if which == Which::Plant { n as usize } else { 2 };
                if state != Configuration && state != Error && nx != expected {
                    self.base.recorder.violation(format!(
                        "fmi3GetNumberOfContinuousStates = {nx} with n = {n}, expected {expected}"
                    ));
                }
                let len = if wrong_size { nx + 1 } else { nx };
                let mut x = vec![0.0; len];
                let s = self.live[i].inst.get_continuous_states(&mut x);
                if wrong_size {
                    self.base.recorder.report.invalid_argument_calls += 1;
                }
                let e = readable_judged(self.allowed_in(
                    i,
                    &[Initialization, Event, Continuous, Terminated],
                    wrong_size,
                ));
                self.judge(Some(i), "fmi3GetContinuousStates", s, e);
                if s == OK && !wrong_size && state == Continuous {
                    let s = self.live[i].inst.set_continuous_states(&x);
                    self.judge(Some(i), "fmi3SetContinuousStates", s, Expect::Ok);
                }
            }
            5 => {
                let (s, _) = inst.do_step(self.live[i].time + 1.0, 1e-3);
                // a communication point that is not the instance's time
                let e = if state == Step {
                    Expect::Error
                } else {
                    Expect::Any
                };
                let e = if state != Step && state != Error {
                    Expect::Error
                } else {
                    e
                };
                self.judge(Some(i), "fmi3DoStep", s, e);
            }
            _ => {
                // the event indicators through fmi3GetFloat64 of `eventIndicators`
                let Some(v) = inst.lib.md.variable("eventIndicators") else {
                    return;
                };
                // Model Exchange's event indicators, read where they are defined (a
                // Co-Simulation instance refuses them: not judged)
                let count = v.elements(|_| n as usize);
                let count = if wrong_size { count + 1 } else { count };
                let mut out = vec![0.0; count];
                let s = inst.get_float64(&[v.vr], &mut out);
                let _ = inst.log.take_text();
                let e = match state {
                    Event | Continuous if me && wrong_size => Expect::Error,
                    Event | Continuous if me => Expect::Ok,
                    _ => Expect::Any,
                };
                self.judge_status(Some(i), "fmi3GetFloat64 (eventIndicators)", s, e);
            }
        }
    }

    /// FMU states: get, set, free, serialize, deserialize, with foreign, freed and broken
    /// ones.
    fn states(&mut self, i: usize) {
        use State3::*;
        let choice = self.rng().gen_range(0..7);
        let state = self.live[i].state;
        let not_configuring = |s: State3| s != Configuration;
        match choice {
            0 | 1 => {
                let (s, st) = self.live[i].inst.get_fmu_state();
                let e = match state {
                    Configuration => Expect::Error,
                    Error => Expect::Any,
                    _ => Expect::Ok,
                };
                self.judge(Some(i), "fmi3GetFMUState", s, e);
                if s == OK {
                    let entry = &mut self.live[i];
                    entry.saved.push(Saved {
                        state: st,
                        shadow: state,
                        n: entry.n,
                        time: entry.time,
                    });
                }
            }
            2 if !self.live[i].saved.is_empty() => {
                let k = self.base.rng.gen_range(0..self.live[i].saved.len());
                let entry = &self.live[i];
                let saved = &entry.saved[k];
                let s = entry.inst.set_fmu_state(saved.state);
                let configuring =
                    state == Configuration || (state == Error && entry.error_in_configuration);
                let e = if configuring || saved.n != entry.n {
                    Expect::Error
                } else {
                    // the after-error rule: a state of its own may be restored after fmi3Error
                    Expect::Ok
                };
                let (shadow, n, time) = (saved.shadow, saved.n, saved.time);
                self.judge(Some(i), "fmi3SetFMUState", s, e);
                if s == OK {
                    let entry = &mut self.live[i];
                    (entry.state, entry.n, entry.pending_n, entry.time) = (shadow, n, n, time);
                    entry.error_in_configuration = false;
                }
            }
            3 if !self.live[i].saved.is_empty() => {
                let k = self.base.rng.gen_range(0..self.live[i].saved.len());
                let saved = self.live[i].saved.swap_remove(k);
                let mut p = saved.state;
                let s = self.live[i].inst.free_fmu_state(&mut p);
                let e = if not_configuring(state) {
                    Expect::Any
                } else {
                    Expect::Error
                };
                self.judge(Some(i), "fmi3FreeFMUState", s, e);
                if s == OK {
                    self.freed_states.push(saved.state);
                } else {
                    self.live[i].saved.push(saved);
                }
            }
            4 if !self.freed_states.is_empty() => {
                // a freed state, unless its address is a live state now
                let k = self.base.rng.gen_range(0..self.freed_states.len());
                let p = self.freed_states[k];
                let reused = self.orphans.contains(&p)
                    || self
                        .live
                        .iter()
                        .any(|e| e.saved.iter().any(|s| s.state == p));
                if reused {
                    self.freed_states.swap_remove(k);
                    return;
                }
                let s = self.live[i].inst.set_fmu_state(p);
                self.judge(Some(i), "fmi3SetFMUState", s, Expect::Error);
                self.base
                    .recorder
                    .mark("fmi3SetFMUState (freed state)", status_name(s));
            }
            5 if !self.live[i].saved.is_empty() && state != Configuration => {
                let k = self.base.rng.gen_range(0..self.live[i].saved.len());
                let entry = &self.live[i];
                let saved = &entry.saved[k];
                let (s, bytes) = entry.inst.serialize_fmu_state(saved.state);
                let (shadow, n, time) = (saved.shadow, saved.n, saved.time);
                let e = if state == Error {
                    Expect::Any
                } else {
                    Expect::Ok
                };
                self.judge(Some(i), "fmi3SerializeFMUState", s, e);
                if s != OK || bytes.is_empty() {
                    return;
                }
                let mutation = self.base.rng.gen_range(0..5);
                let mut blob = bytes.clone();
                match mutation {
                    0 => blob.truncate(self.base.rng.gen_range(0..blob.len())),
                    1 => blob.clear(),
                    2 => {
                        let at = self.base.rng.gen_range(0..blob.len());
                        blob[at] ^= 1 << self.base.rng.gen_range(0..8);
                    }
                    _ => {}
                }
                let broken = mutation < 3;
                let entry = &self.live[i];
                let (s, st) = entry.inst.deserialize_fmu_state(&blob);
                let other_n = n != entry.n;
                let e = match state {
                    Configuration => Expect::Error,
                    Error => Expect::Any,
                    _ if broken || other_n => Expect::Error,
                    _ => Expect::Ok,
                };
                if broken || other_n {
                    self.base.recorder.report.invalid_argument_calls += 1;
                    self.base.recorder.mark(
                        "fmi3DeserializeFMUState (broken or other n)",
                        status_name(s),
                    );
                }
                self.judge(Some(i), "fmi3DeserializeFMUState", s, e);
                if s == OK {
                    let entry = &mut self.live[i];
                    entry.saved.push(Saved {
                        state: st,
                        shadow,
                        n,
                        time,
                    });
                }
            }
            _ => self.other_instance_state(i),
        }
    }

    /// A state of another live instance: refused when it is of another FMU, another
    /// interface or another n (docs/fmi3.md), not judged otherwise.
    fn other_instance_state(&mut self, i: usize) {
        let j = self.base.rng.gen_range(0..self.live.len());
        if j == i || self.live[j].saved.is_empty() {
            return;
        }
        let k = self.base.rng.gen_range(0..self.live[j].saved.len());
        let (p, n) = (self.live[j].saved[k].state, self.live[j].saved[k].n);
        let foreign = self.live[j].which != self.live[i].which
            || self.live[j].inst.interface != self.live[i].inst.interface
            || n != self.live[i].n;
        if !foreign {
            return;
        }
        let s = self.live[i].inst.set_fmu_state(p);
        self.base.recorder.report.invalid_argument_calls += 1;
        self.base.recorder.mark(
            "fmi3SetFMUState (other FMU, interface or n)",
            status_name(s),
        );
        self.judge(Some(i), "fmi3SetFMUState", s, Expect::Error);
    }

    /// A call on a freed (and maybe double-freed) instance: fmi3Error, without a crash.
    fn on_freed(&mut self) {
        if self.freed.is_empty() {
            return;
        }
        let k = self.base.rng.gen_range(0..self.freed.len());
        let (lib, c) = (self.freed[k].lib.clone(), self.freed[k].c);
        if self.live.iter().any(|e| e.inst.c == c) {
            return;
        }
        let t = &lib.table;
        let mut x = [0.0f64; 2];
        let vrs = [1u32];
        let mut st: FmuState = std::ptr::null_mut();
        let choice = self.base.rng.gen_range(0..8);
        // SAFETY: a freed instance pointer, which the FMU must recognize and refuse without
        // reading its memory; the other arguments are valid.
        let (f, s) = unsafe {
            match choice {
                0 => (
                    "fmi3EnterConfigurationMode",
                    t.fmi3EnterConfigurationMode(c),
                ),
                1 => (
                    "fmi3GetFloat64",
                    t.fmi3GetFloat64(c, vrs.as_ptr(), 1, x.as_mut_ptr(), 2),
                ),
                2 => ("fmi3DoStep", {
                    let (mut a, mut b, mut d, mut l) = (false, false, false, 0.0);
                    t.fmi3DoStep(c, 0.0, 1e-3, true, &mut a, &mut b, &mut d, &mut l)
                }),
                3 => ("fmi3GetFMUState", t.fmi3GetFMUState(c, &mut st)),
                4 => ("fmi3Reset", t.fmi3Reset(c)),
                5 => ("fmi3EnterEventMode", t.fmi3EnterEventMode(c)),
                6 => ("fmi3Terminate", t.fmi3Terminate(c)),
                _ => {
                    t.fmi3FreeInstance(c);
                    self.base
                        .recorder
                        .tally("fmi3FreeInstance (double free)", "returned");
                    return;
                }
            }
        };
        self.base.recorder.report.freed_component_calls += 1;
        self.judge(None, f, s, Expect::Error);
    }

    /// Cross-version pointers: an FMI 2.0 component given to `fmi3*` functions and an FMI
    /// 3.0 instance given to `fmi2*` functions, both refused; an in-memory FMU state of one
    /// version set into an instance of the other, refused; neither instance is changed.
    fn cross_version(&mut self, i: usize) {
        let which = self.live[i].which;
        let v2 = Inst::new(which, "abuse3-fmi2");
        let c2 = v2.c;
        let inst = &self.live[i].inst;
        let c3 = inst.c;
        let t3 = &inst.lib.table;
        let t2 = v2.table();
        let choice = self.base.rng.gen_range(0..6);
        let mut x = [0.0f64; 1];
        let vrs = [1u32];
        // SAFETY: a component of the other version, which the FMU must recognize and refuse
        // without dereferencing it as its own; the other arguments are valid.
        let (f, s, fmi3_side) = unsafe {
            match choice {
                0 => (
                    "fmi3EnterInitializationMode",
                    t3.fmi3EnterInitializationMode(c2, false, 0.0, 0.0, false, 0.0),
                    true,
                ),
                1 => (
                    "fmi3GetFloat64",
                    t3.fmi3GetFloat64(c2, vrs.as_ptr(), 1, x.as_mut_ptr(), 1),
                    true,
                ),
                2 => (
                    "fmi3EnterConfigurationMode",
                    t3.fmi3EnterConfigurationMode(c2),
                    true,
                ),
                3 => (
                    "fmi2SetupExperiment",
                    t2.fmi2SetupExperiment(c3, 0, 0.0, 0.0, 0, 0.0),
                    false,
                ),
                4 => (
                    "fmi2GetReal",
                    t2.fmi2GetReal(c3, vrs.as_ptr(), 1, x.as_mut_ptr()),
                    false,
                ),
                _ => {
                    // freeing through the other version frees nothing
                    t3.fmi3FreeInstance(c2);
                    t2.fmi2FreeInstance(c3);
                    self.base
                        .recorder
                        .tally("FreeInstance (other version)", "returned");
                    (
                        "fmi2EnterInitializationMode",
                        t2.fmi2EnterInitializationMode(c3),
                        false,
                    )
                }
            }
        };
        self.base.recorder.mark(
            if fmi3_side {
                "fmi3* (FMI 2.0 component)"
            } else {
                "fmi2* (FMI 3.0 instance)"
            },
            status_name(s),
        );
        self.judge(None, f, s, Expect::Error);
        // the FMI 2.0 component still works, and so does the FMI 3.0 instance
        let s = v2.setup_experiment(0.0, None, None);
        self.judge(
            None,
            "fmi2SetupExperiment (after cross-version calls)",
            s,
            Expect::Ok,
        );
        let mut n = [0u64];
        let s = self.live[i].inst.get_uint64(&[N_VR], &mut n);
        let _ = self.live[i].inst.log.take_text();
        let state = self.live[i].state;
        self.judge_status(Some(i), "fmi3GetUInt64", s, Expect::Any);
        if s != OK && state != State3::Error {
            self.base.recorder.violation(format!(
                "fmi3GetUInt64 after cross-version calls: {}",
                status_name(s)
            ));
        }
        // an FMU state across versions
        if self.live[i].state != State3::Error && self.live[i].state != State3::Configuration {
            let (s2, st2): (Status, Fmi2State) = v2.get_fmu_state();
            if s2 == OK {
                let s = self.live[i].inst.set_fmu_state(st2 as FmuState);
                self.base
                    .recorder
                    .mark("fmi3SetFMUState (FMI 2.0 state)", status_name(s));
                self.judge(Some(i), "fmi3SetFMUState", s, Expect::Error);
                let mut p = st2;
                v2.free_fmu_state(&mut p);
            }
        }
        if let Some(saved) = self.live[i].saved.first() {
            let s = v2.set_fmu_state(saved.state as Fmi2State);
            self.base
                .recorder
                .mark("fmi2SetFMUstate (FMI 3.0 state)", status_name(s));
            self.judge(None, "fmi2SetFMUstate", s, Expect::Error);
        }
        drop(v2);
    }
}

impl Entry {
    /// A new n (or a reset) makes the saved states of the old one foreign to the instance:
    /// they are freed and remembered as freed.
    fn saved_into_freed(&mut self, freed: &mut Vec<FmuState>) {
        let n = self.n;
        let (keep, old): (Vec<Saved>, Vec<Saved>) = std::mem::take(&mut self.saved)
            .into_iter()
            .partition(|s| s.n == n);
        self.saved = keep;
        for s in old {
            let mut p = s.state;
            // a state of another n may still be freed by the instance that took it
            if self.inst.free_fmu_state(&mut p) == OK {
                freed.push(s.state);
            } else {
                self.saved.push(s);
            }
            let _ = self.inst.log.take_text();
        }
    }
}

impl Pool for Harness {
    fn base(&mut self) -> &mut Scaffold {
        &mut self.base
    }
    fn live(&self) -> usize {
        self.live.len()
    }
    fn full(&self) -> bool {
        self.live.len() >= 6
    }
    fn create(&mut self) {
        let which = Which::BOTH[self.base.rng.gen_range(0..2)];
        let interface = if self.base.rng.gen_bool(0.5) {
            Interface::CoSimulation
        } else {
            Interface::ModelExchange
        };
        self.instantiate(which, interface);
    }
    fn free(&mut self, i: usize) {
        let mut entry = self.live.swap_remove(i);
        for s in std::mem::take(&mut entry.saved) {
            let mut p = s.state;
            if entry.inst.free_fmu_state(&mut p) == OK {
                self.freed_states.push(s.state);
            } else {
                self.orphans.push(s.state);
            }
        }
        let lib = entry.inst.lib.clone();
        let c = entry.inst.c;
        self.base.recorder.report.messages_logged += entry.inst.log.count();
        drop(entry);
        self.base.recorder.tally("fmi3FreeInstance", "returned");
        self.freed.push(Freed { lib, c });
        if self.freed.len() > 32 {
            self.freed.remove(0);
        }
        if self.freed_states.len() > 64 {
            self.freed_states.drain(..32);
        }
    }
    /// A valid protocol: configure n, initialize, then step (CS; with eventModeUsed the event
    /// mode a step asks for, its clock and fmi3EnterStepMode) or the event iteration and
    /// integration steps (ME).
    fn guided(&mut self, i: usize) {
        use State3::*;
        let me = self.live[i].inst.interface == Interface::ModelExchange;
        let event_mode_used = self.live[i].event_mode_used;
        let entry = &self.live[i];
        let inst = &entry.inst;
        let (f, s, next): (&'static str, Status, Option<State3>) = match entry.state {
            Instantiated if self.base.rng.gen_bool(0.3) => (
                "fmi3EnterConfigurationMode",
                inst.enter_configuration_mode(),
                Some(Configuration),
            ),
            Instantiated => (
                "fmi3EnterInitializationMode",
                inst.enter_initialization_mode(None, 0.0, None),
                Some(Initialization),
            ),
            Configuration if entry.pending_n == entry.n => {
                let n = self.base.rng.gen_range(1..=6);
                let s = inst.set_uint64(&[N_VR], &[n]);
                self.judge(Some(i), "fmi3SetUInt64", s, Expect::Ok);
                if s == OK {
                    self.live[i].pending_n = n;
                }
                return;
            }
            Configuration => {
                let s = inst.exit_configuration_mode();
                self.judge(Some(i), "fmi3ExitConfigurationMode", s, Expect::Ok);
                if s == OK {
                    let entry = &mut self.live[i];
                    entry.state = Instantiated;
                    entry.n = entry.pending_n;
                    entry.saved_into_freed(&mut self.freed_states);
                }
                return;
            }
            Initialization => (
                "fmi3ExitInitializationMode",
                inst.exit_initialization_mode(),
                Some(if me || event_mode_used { Event } else { Step }),
            ),
            Step => {
                let (s, r) = inst.do_step(entry.time, 1e-3);
                self.judge(Some(i), "fmi3DoStep", s, Expect::OkOrDiscard);
                match s {
                    OK => self.live[i].time += 1e-3,
                    DISCARD => self.live[i].state = StepDiscarded,
                    _ => {}
                }
                if r.event_handling_needed && !event_mode_used {
                    self.base.recorder.violation(
                        "fmi3DoStep asked for event handling without eventModeUsed".into(),
                    );
                }
                if s == OK && r.event_handling_needed {
                    let s = self.live[i].inst.enter_event_mode();
                    self.judge(Some(i), "fmi3EnterEventMode", s, Expect::Ok);
                    if s == OK {
                        self.live[i].state = Event;
                    }
                }
                return;
            }
            Event if !me => {
                // Co-Simulation's event mode: the controller's clock ticked (the step sampled),
                // the discrete states are settled at once, back to step mode.
                if self.live[i].which == Which::Etsmc {
                    let mut ticked = [false];
                    let s = inst.get_clock(&[vr(inst, "event")], &mut ticked);
                    self.judge(Some(i), "fmi3GetClock", s, Expect::Ok);
                }
                let (s, info) = self.live[i].inst.update_discrete_states();
                self.judge(Some(i), "fmi3UpdateDiscreteStates", s, Expect::Ok);
                if s == OK && info.discrete_states_need_update {
                    self.base.recorder.violation(
                        "fmi3UpdateDiscreteStates in Co-Simulation did not settle at once".into(),
                    );
                }
                (
                    "fmi3EnterStepMode",
                    self.live[i].inst.enter_step_mode(),
                    Some(Step),
                )
            }
            Event => {
                let (s, info) = inst.update_discrete_states();
                self.judge(Some(i), "fmi3UpdateDiscreteStates", s, Expect::Ok);
                if s != OK || info.discrete_states_need_update {
                    return;
                }
                (
                    "fmi3EnterContinuousTimeMode",
                    self.live[i].inst.enter_continuous_time_mode(),
                    Some(Continuous),
                )
            }
            Continuous => {
                let t = entry.time + 1e-3;
                let s = inst.set_time(t);
                self.judge(Some(i), "fmi3SetTime", s, Expect::Ok);
                if s != OK {
                    return;
                }
                self.live[i].time = t;
                let (s, enter, _) = self.live[i].inst.completed_integrator_step();
                self.judge(Some(i), "fmi3CompletedIntegratorStep", s, Expect::Ok);
                if s == OK && enter {
                    let s = self.live[i].inst.enter_event_mode();
                    self.judge(Some(i), "fmi3EnterEventMode", s, Expect::Ok);
                    if s == OK {
                        self.live[i].state = Event;
                    }
                }
                return;
            }
            StepDiscarded | Terminated | Error => ("fmi3Reset", inst.reset(), Some(Instantiated)),
        };
        self.judge(Some(i), f, s, Expect::Ok);
        if s == OK {
            let entry = &mut self.live[i];
            if f == "fmi3Reset" {
                (entry.n, entry.pending_n, entry.time) = (2, 2, 0.0);
                entry.saved_into_freed(&mut self.freed_states);
            }
            if let Some(next) = next {
                entry.state = next;
            }
        }
    }
    fn op(&mut self, i: usize) {
        match self.base.rng.gen_range(0..12) {
            0..=1 => self.configure(i),
            2..=4 => self.lifecycle(i),
            5..=7 => self.values(i),
            8..=9 => self.states(i),
            10 => self.on_freed(),
            _ => self.cross_version(i),
        }
    }
    fn guided_share(&self) -> f64 {
        0.5
    }
}

/// `sequences` random sequences of FMI 3.0 calls from `seed`.
pub fn run(seed: u64, sequences: u64) -> Report {
    harness::run(Harness::new(seed), sequences)
}
