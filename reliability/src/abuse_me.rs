//! The abuse harness for Model Exchange instances (semantics section 10): random call
//! sequences over both libraries instantiated with fmi2ModelExchange, with random (often
//! invalid) arguments, checked against a shadow of the FMI 2.0 Model Exchange state
//! machine written here from the standard (not from fmi-export/src/state_machine_me.rs).
//!
//! Invariants: no call returns fmi2Fatal (a caught panic) or an invalid status; a call
//! outside its states returns fmi2Error with a message naming the call and the state; an
//! invalid argument is an error; valid protocol calls succeed; in the error state setters
//! refuse and getters answer; the getters are pure (repeated, same bits); re-running from a
//! saved state is bit-identical. The harness tracks the parameter values each instance holds
//! and predicts with its own copy of the parameter rules (`param_rules`) exactly when the
//! initial unknowns read in initialization mode and `fmi2ExitInitializationMode` must be
//! refused (docs/behaviour.md, "Initial unknowns in initialization mode").

use std::ptr;

use rand::Rng;

use crate::fmi2::*;
use crate::harness::{self, Judged, Pool, Report, Scaffold, out_or_null, real_value, start_values};
use crate::param_rules::{self, Values};
use crate::shadow::{Shadow, rule};
use crate::{Inst, Which};
use fmu_host::fmi2::instance::InstanceOptions;
use fmu_host::fmi2::me_calls::cleared_event_info;
use fmu_host::fmi2::model_description::{Causality, Variability, Variable};
use fmu_host::library::Interface;
use fmu_host::status::{ERROR, OK, WARNING, status_name};

/// A live Model Exchange instance and what the harness knows about it.
pub(crate) struct Tracked {
    pub(crate) inst: Inst,
    pub(crate) shadow: Shadow,
    time: f64,
    /// The next time event announced by fmi2NewDiscreteStates.
    next_event: Option<f64>,
    /// The parameter values the instance holds (start values, then accepted sets).
    params: Values,
    nx: usize,
    nz: usize,
}

/// A live FMU state taken by a Model Exchange instance.
pub(crate) struct Saved {
    pub(crate) which: Which,
    pub(crate) ptr: fmi2FMUstate,
    shadow: Shadow,
    time: f64,
    params: Values,
}

const MAX_LIVE: usize = 8;

pub struct Harness {
    pub(crate) base: Scaffold,
    pub(crate) live: Vec<Tracked>,
    pub(crate) saved: Vec<Saved>,
    /// Serialized states of Model Exchange instances.
    pub(crate) blobs: Vec<(Which, Vec<u8>)>,
}

/// (continuous states, event indicators) of an FMU, from its variable table.
fn dimensions(inst: &Inst) -> (usize, usize) {
    let nx = inst
        .lib
        .md
        .variables
        .iter()
        .filter(|v| v.name.starts_with("der("))
        .count();
    // etsmc: the level rule (14) and the two actuator limits (semantics sections 10, 11)
    let nz = if inst.which() == Which::Etsmc { 3 } else { 0 };
    (nx, nz)
}

impl Harness {
    /// The saved states of `which`'s FMU (indices into `saved`).
    fn own_states(&self, which: Which) -> Vec<usize> {
        (0..self.saved.len())
            .filter(|&j| self.saved[j].which == which)
            .collect()
    }

    /// fmi2SetFMUstate of saved state `j` on instance `i`; on success the instance takes
    /// over the state's shadow, time and parameters.
    fn restore(&mut self, i: usize, j: usize) {
        let sv = &self.saved[j];
        let (p, shadow, time, params) = (sv.ptr, sv.shadow, sv.time, sv.params.clone());
        let s = self.live[i].inst.set_fmu_state(p);
        self.post(i, "fmi2SetFMUstate", s, false, |t| {
            t.shadow = shadow;
            t.time = time;
            t.next_event = None;
            t.params = params;
        });
    }

    pub fn new(seed: u64) -> Harness {
        Harness {
            live: Vec::new(),
            saved: Vec::new(),
            blobs: Vec::new(),
            base: Scaffold::new(seed, "ME"),
        }
    }

    /// Checks a call's status against the table and the arguments, then moves the shadow:
    /// to Error on fmi2Error, by `on_ok` on success. Returns the messages the call logged.
    pub(crate) fn post(
        &mut self,
        i: usize,
        f: &'static str,
        s: fmi2Status,
        bad: bool,
        on_ok: impl FnOnce(&mut Tracked),
    ) -> String {
        self.base.recorder.rec(f, s);
        let shadow = self.live[i].shadow;
        let text = self.live[i].inst.take_text();
        self.base.recorder.judge(Judged {
            f,
            s,
            rule: rule(Interface::ModelExchange, f, shadow),
            bad,
            exact: true,
            state: shadow,
            text: Some(&text),
        });
        if s == ERROR {
            self.live[i].shadow = Shadow::Error;
        } else if s == OK || s == WARNING {
            on_ok(&mut self.live[i]);
        }
        text
    }

    /// A mode change `f` with valid arguments that returned `s`: on success the shadow moves
    /// `to`. Returns the messages the call logged.
    fn moved(&mut self, i: usize, f: &'static str, s: fmi2Status, to: Shadow) -> String {
        self.post(i, f, s, false, |t| t.shadow = to)
    }

    /// fmi2Reset: on success instance `i` is as instantiated, with the start values.
    fn reset(&mut self, i: usize) {
        let inst = &self.live[i].inst;
        let starts = start_values(Which::of(&inst.lib));
        // SAFETY: the instance's own component.
        let s = unsafe { inst.lib.table.fmi2Reset(inst.c) };
        self.post(i, "fmi2Reset", s, false, |t| {
            t.shadow = Shadow::Instantiated;
            t.time = 0.0;
            t.next_event = None;
            t.params = starts;
        });
    }

    /// In initialization mode: the parameter rule the values set so far break (then the
    /// initial unknowns cannot be calculated and every getter of them returns fmi2Error).
    fn uncomputable(&self, i: usize) -> Option<String> {
        let t = &self.live[i];
        if t.shadow != Shadow::Init {
            return None;
        }
        param_rules::broken(t.inst.which(), &t.params)
    }

    /// Checks an fmi2ExitInitializationMode made in initialization mode: fmi2Error exactly
    /// when a parameter rule is broken or the dwell is refused, with a message naming the
    /// call (and the dwell parameter); then moves the shadow.
    fn check_exit(&mut self, i: usize, s: fmi2Status, text: &str) {
        let t = &self.live[i];
        let which = t.inst.which();
        let broken = param_rules::broken(which, &t.params);
        let dwell = if which == Which::Etsmc {
            param_rules::refused_dwell(&t.params)
        } else {
            None
        };
        match (&broken, dwell) {
            (None, None) if s != OK => self.base.recorder.violation(format!(
                "valid fmi2ExitInitializationMode returned {}: {text}",
                status_name(s)
            )),
            (Some(rule), _) if s != ERROR || !text.contains("fmi2ExitInitializationMode") => {
                self.base.recorder.violation(format!(
                    "fmi2ExitInitializationMode with {rule} returned {}: {text}",
                    status_name(s)
                ))
            }
            (None, Some(p)) if s != ERROR || !text.contains(p) => {
                self.base.recorder.violation(format!(
                    "exit with a refused dwell ({p}) returned {}: {text}",
                    status_name(s)
                ))
            }
            _ => {}
        }
        self.live[i].shadow = if s == OK {
            Shadow::Event
        } else {
            Shadow::Error
        };
    }

    /// A count for an array argument: mostly right, sometimes wrong.
    fn count(&mut self, right: usize) -> (usize, bool) {
        match self.base.rng.gen_range(0..12) {
            0 => (right + 1, true),
            1 if right > 0 => (right - 1, true),
            _ => (right, false),
        }
    }

    fn check_event_info(&mut self, info: &fmi2EventInfo) {
        // valuesOfContinuousStatesChanged may be set: etsmc moves u onto an actuator limit
        // at an event (semantics section 11); the event still settles in one call.
        let flags = [
            info.newDiscreteStatesNeeded,
            info.terminateSimulation,
            info.nominalsOfContinuousStatesChanged,
        ];
        if flags.iter().any(|&f| f != 0) {
            self.base.recorder.violation(format!(
                "fmi2NewDiscreteStates did not settle in one call: {flags:?}"
            ));
        }
        if info.nextEventTimeDefined != 0 && !info.nextEventTime.is_finite() {
            self.base.recorder.violation(format!(
                "next event time {} is not finite",
                info.nextEventTime
            ));
        }
    }

    fn op_set_real(&mut self, i: usize) {
        let l = self.live[i].inst.lib.clone();
        let c = self.live[i].inst.c;
        let shadow = self.live[i].shadow;
        let pool: Vec<&Variable> = l.md.variables.iter().filter(|v| v.is_real()).collect();
        let v = pool[self.base.rng.gen_range(0..pool.len())];
        let value = if self.base.rng.gen_bool(0.7) {
            self.base.rng.gen_range(-1.0..1.0)
        } else {
            real_value(&mut self.base.rng)
        };
        let settable = match shadow {
            Shadow::Instantiated | Shadow::Init => {
                v.causality == Causality::Parameter || v.causality == Causality::Input
            }
            Shadow::Event => {
                v.causality == Causality::Input || v.variability == Variability::Tunable
            }
            Shadow::Continuous => {
                v.causality == Causality::Input && v.variability == Variability::Continuous
            }
            _ => false,
        };
        let bad = !settable || (v.causality == Causality::Input && !value.is_finite());
        let s = unsafe { l.table.fmi2SetReal(c, &v.vr, 1, &value) };
        self.base.recorder.rec("fmi2SetReal", s);
        let text = self.live[i].inst.take_text();
        if bad && s != ERROR && shadow != Shadow::Error {
            self.base.recorder.violation(format!(
                "fmi2SetReal of \"{}\" = {value} in {} returned {}",
                v.name,
                shadow.name(),
                status_name(s)
            ));
        }
        if matches!(shadow, Shadow::Error | Shadow::Terminated) && s != ERROR {
            self.base.recorder.violation(format!(
                "fmi2SetReal in {} returned {}",
                shadow.name(),
                status_name(s)
            ));
        }
        if !bad && v.causality == Causality::Input && s != OK {
            self.base.recorder.violation(format!(
                "fmi2SetReal of input \"{}\" in {} refused: {text}",
                v.name,
                shadow.name()
            ));
        }
        if s == ERROR {
            self.live[i].shadow = Shadow::Error;
        } else if v.causality == Causality::Parameter {
            self.live[i].params.insert(v.name.clone(), value);
        }
    }

    fn op_state(&mut self, i: usize) {
        let l = self.live[i].inst.lib.clone();
        let b = &l.table;
        let c = self.live[i].inst.c;
        let which = Which::of(&l);
        match self.base.rng.gen_range(0..4) {
            0 => {
                let mut st: fmi2FMUstate = ptr::null_mut();
                let s = unsafe { b.fmi2GetFMUstate(c, &mut st) };
                let (shadow, time) = (self.live[i].shadow, self.live[i].time);
                let params = self.live[i].params.clone();
                self.post(i, "fmi2GetFMUstate", s, false, |_| {});
                if s == OK {
                    self.saved.push(Saved {
                        which,
                        ptr: st,
                        shadow,
                        time,
                        params,
                    });
                }
            }
            1 => {
                let own = self.own_states(which);
                if own.is_empty() {
                    return;
                }
                let j = own[self.base.rng.gen_range(0..own.len())];
                self.restore(i, j);
            }
            2 => {
                let own = self.own_states(which);
                if own.is_empty() {
                    return;
                }
                let p = self.saved[own[self.base.rng.gen_range(0..own.len())]].ptr;
                let mut size = 0usize;
                let s = unsafe { b.fmi2SerializedFMUstateSize(c, p, &mut size) };
                self.base.recorder.rec("fmi2SerializedFMUstateSize", s);
                if s != OK {
                    return;
                }
                let mut buf = vec![0u8; size];
                let s = unsafe {
                    b.fmi2SerializeFMUstate(c, p, buf.as_mut_ptr() as *mut fmi2Byte, size)
                };
                self.base.recorder.rec("fmi2SerializeFMUstate", s);
                if s == OK {
                    self.blobs.push((which, buf));
                    if self.blobs.len() > 16 {
                        self.blobs.remove(0);
                    }
                }
            }
            _ => {
                let own: Vec<usize> = (0..self.blobs.len())
                    .filter(|&j| self.blobs[j].0 == which)
                    .collect();
                if own.is_empty() {
                    return;
                }
                let mut bytes = self.blobs[own[self.base.rng.gen_range(0..own.len())]]
                    .1
                    .clone();
                let corrupt = self.base.rng.gen_bool(0.5);
                if corrupt {
                    let p = self.base.rng.gen_range(0..bytes.len());
                    bytes[p] ^= 1 << self.base.rng.gen_range(0..8);
                }
                let mut st: fmi2FMUstate = ptr::null_mut();
                let s = unsafe {
                    b.fmi2DeSerializeFMUstate(
                        c,
                        bytes.as_ptr() as *const fmi2Byte,
                        bytes.len(),
                        &mut st,
                    )
                };
                self.post(i, "fmi2DeSerializeFMUstate", s, corrupt, |_| {});
                if s == OK {
                    // Shadow unknown to the harness: free it again.
                    let s = unsafe { b.fmi2FreeFMUstate(c, &mut st) };
                    self.base.recorder.rec("fmi2FreeFMUstate", s);
                }
            }
        }
        if self.saved.len() > 24 {
            self.free_saved(0);
        }
    }

    fn free_saved(&mut self, j: usize) {
        let sv = self.saved.remove(j);
        let tmp = Inst::instantiate_with(
            sv.which,
            InstanceOptions {
                keep_messages: false,
                interface: fmi2Type_fmi2ModelExchange,
                ..Default::default()
            },
        )
        .expect("instantiate");
        let mut p = sv.ptr;
        let s = unsafe { tmp.lib.table.fmi2FreeFMUstate(tmp.c, &mut p) };
        self.base.recorder.rec("fmi2FreeFMUstate", s);
    }

    /// After fmi2Error: setters and mode changes refuse, getters answer.
    fn check_error_state(&mut self, i: usize) {
        let l = self.live[i].inst.lib.clone();
        let c = self.live[i].inst.c;
        let nx = self.live[i].nx;
        let mut x = vec![0.0; nx];
        let s = unsafe { l.table.fmi2GetContinuousStates(c, x.as_mut_ptr(), nx) };
        self.base.recorder.expect(
            "check: GetContinuousStates in error",
            s,
            OK,
            "fmi2GetContinuousStates in the error state",
        );
        let s = unsafe { l.table.fmi2SetTime(c, 0.5) };
        self.base.recorder.rec("check: SetTime in error", s);
        let s2 = unsafe { l.table.fmi2EnterContinuousTimeMode(c) };
        self.base
            .recorder
            .rec("check: EnterContinuousTimeMode in error", s2);
        if s != ERROR || s2 != ERROR {
            self.base.recorder.violation(format!(
                "in the error state fmi2SetTime returned {}, fmi2EnterContinuousTimeMode {}",
                status_name(s),
                status_name(s2)
            ));
        }
        self.live[i].inst.take_text();
    }
}

impl Pool for Harness {
    fn base(&mut self) -> &mut Scaffold {
        &mut self.base
    }
    fn release(&mut self) {
        while !self.saved.is_empty() {
            self.free_saved(0);
        }
    }
    fn live(&self) -> usize {
        self.live.len()
    }
    fn full(&self) -> bool {
        self.live.len() >= MAX_LIVE
    }
    fn create(&mut self) {
        let which = if self.base.rng.gen_bool(0.6) {
            Which::Etsmc
        } else {
            Which::Plant
        };
        let name = format!(
            "me-{}-{}",
            which.identifier(),
            self.base.recorder.report.instances_created
        );
        let r = Inst::instantiate_with(
            which,
            InstanceOptions {
                name: &name,
                interface: fmi2Type_fmi2ModelExchange,
                logging_on: self.base.rng.gen_bool(0.2),
                keep_messages: true,
                ..Default::default()
            },
        );
        match r {
            Ok(inst) => {
                let (nx, nz) = dimensions(&inst);
                let params = start_values(which);
                self.live.push(Tracked {
                    inst,
                    shadow: Shadow::Instantiated,
                    time: 0.0,
                    next_event: None,
                    params,
                    nx,
                    nz,
                });
                self.base
                    .recorder
                    .instantiated("fmi2Instantiate", "non-NULL", self.live.len());
            }
            Err(m) => {
                self.base.recorder.tally("fmi2Instantiate", "NULL");
                self.base.recorder.violation(format!(
                    "fmi2Instantiate(ModelExchange) returned NULL: {m:?}"
                ))
            }
        }
    }
    fn free(&mut self, i: usize) {
        let t = self.live.swap_remove(i);
        self.base.recorder.report.messages_logged += t.inst.log.count();
        self.base.recorder.tally("fmi2FreeInstance", "void");
    }
    /// The next call of a valid protocol (a small explicit-Euler master with event mode at
    /// every time event and every sign change of the indicators), so that sequences reach
    /// deep states; recovery from errors by fmi2Reset or fmi2SetFMUstate.
    fn guided(&mut self, i: usize) {
        let l = self.live[i].inst.lib.clone();
        let b = &l.table;
        let c = self.live[i].inst.c;
        let (nx, nz) = (self.live[i].nx, self.live[i].nz);
        match self.live[i].shadow {
            Shadow::Instantiated => {
                let s = unsafe { b.fmi2SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0) };
                self.post(i, "fmi2SetupExperiment", s, false, |t| t.time = 0.0);
                let s = unsafe { b.fmi2EnterInitializationMode(c) };
                self.moved(i, "fmi2EnterInitializationMode", s, Shadow::Init);
            }
            Shadow::Init => {
                let inputs: Vec<u32> =
                    l.md.variables
                        .iter()
                        .filter(|v| v.causality == Causality::Input && v.is_real())
                        .map(|v| v.vr)
                        .collect();
                let vals: Vec<f64> = inputs
                    .iter()
                    .map(|_| self.base.rng.gen_range(-1.0..1.0))
                    .collect();
                let s = unsafe { b.fmi2SetReal(c, inputs.as_ptr(), inputs.len(), vals.as_ptr()) };
                self.post(i, "fmi2SetReal", s, false, |_| {});
                if Which::of(&l) == Which::Etsmc {
                    let trigger = self.base.rng.gen_range(1..=4);
                    let tau = if self.base.rng.gen_bool(0.2) {
                        0.0
                    } else {
                        1e-3
                    };
                    let period = if self.base.rng.gen_bool(0.2) {
                        0.0
                    } else {
                        2e-3
                    };
                    let s1 =
                        unsafe { b.fmi2SetInteger(c, &crate::vr(&l.md, "trigger"), 1, &trigger) };
                    let s2 = unsafe { b.fmi2SetReal(c, &crate::vr(&l.md, "tauMin"), 1, &tau) };
                    let s3 =
                        unsafe { b.fmi2SetReal(c, &crate::vr(&l.md, "samplePeriod"), 1, &period) };
                    for (f, name, value, s) in [
                        ("fmi2SetInteger", "trigger", f64::from(trigger), s1),
                        ("fmi2SetReal", "tauMin", tau, s2),
                        ("fmi2SetReal", "samplePeriod", period, s3),
                    ] {
                        self.post(i, f, s, false, |t| {
                            t.params.insert(name.into(), value);
                        });
                    }
                }
                if self.live[i].shadow != Shadow::Init {
                    return;
                }
                let s = unsafe { b.fmi2ExitInitializationMode(c) };
                self.base.recorder.rec("fmi2ExitInitializationMode", s);
                let text = self.live[i].inst.take_text();
                self.check_exit(i, s, &text);
            }
            Shadow::Event => {
                let mut info = cleared_event_info();
                let s = unsafe { b.fmi2NewDiscreteStates(c, &mut info) };
                self.post(i, "fmi2NewDiscreteStates", s, false, |t| {
                    t.next_event = (info.nextEventTimeDefined != 0).then_some(info.nextEventTime)
                });
                if s == OK {
                    self.check_event_info(&info);
                }
                let s = unsafe { b.fmi2EnterContinuousTimeMode(c) };
                self.moved(i, "fmi2EnterContinuousTimeMode", s, Shadow::Continuous);
            }
            Shadow::Continuous => {
                let h = 1e-4;
                for _ in 0..self.base.rng.gen_range(1..40) {
                    let mut x = vec![0.0; nx];
                    let mut dx = vec![0.0; nx];
                    let mut dx2 = vec![0.0; nx];
                    let mut z = vec![0.0; nz];
                    let s1 = unsafe { b.fmi2GetContinuousStates(c, x.as_mut_ptr(), nx) };
                    let s2 = unsafe { b.fmi2GetDerivatives(c, dx.as_mut_ptr(), nx) };
                    let s3 = unsafe { b.fmi2GetDerivatives(c, dx2.as_mut_ptr(), nx) };
                    for (f, s) in [
                        ("fmi2GetContinuousStates", s1),
                        ("fmi2GetDerivatives", s2),
                        ("fmi2GetDerivatives", s3),
                    ] {
                        self.post(i, f, s, false, |_| {});
                    }
                    if crate::bits(&dx) != crate::bits(&dx2) {
                        self.base
                            .recorder
                            .violation("fmi2GetDerivatives is not pure: two calls differ".into());
                    }
                    if self.live[i].shadow != Shadow::Continuous {
                        return;
                    }
                    let t = self.live[i].time + h;
                    let xn: Vec<f64> = x.iter().zip(&dx).map(|(x, d)| x + h * d).collect();
                    let s = unsafe { b.fmi2SetTime(c, t) };
                    self.post(i, "fmi2SetTime", s, false, |tr| tr.time = t);
                    if xn.iter().all(|v| v.is_finite()) {
                        let s = unsafe { b.fmi2SetContinuousStates(c, xn.as_ptr(), nx) };
                        self.post(i, "fmi2SetContinuousStates", s, false, |_| {});
                    }
                    let s = unsafe { b.fmi2GetEventIndicators(c, z.as_mut_ptr(), nz) };
                    self.post(i, "fmi2GetEventIndicators", s, false, |_| {});
                    let (mut e, mut term) = (0, 0);
                    let s = unsafe { b.fmi2CompletedIntegratorStep(c, 1, &mut e, &mut term) };
                    self.post(i, "fmi2CompletedIntegratorStep", s, false, |_| {});
                    let due = self.live[i].next_event.is_some_and(|te| t >= te);
                    if z.iter().any(|v| *v <= 0.0) || due {
                        let s = unsafe { b.fmi2EnterEventMode(c) };
                        self.post(i, "fmi2EnterEventMode", s, false, |tr| {
                            tr.shadow = Shadow::Event
                        });
                        return;
                    }
                }
            }
            // Error, terminated (the Co-Simulation states never occur here).
            _ => {
                let which = Which::of(&l);
                let own = self.own_states(which);
                if !own.is_empty() && self.base.rng.gen_bool(0.5) {
                    let j = own[self.base.rng.gen_range(0..own.len())];
                    self.restore(i, j);
                } else {
                    if self.live[i].shadow == Shadow::Error {
                        self.check_error_state(i);
                    }
                    self.reset(i);
                }
            }
        }
    }
    /// One random call (any state, random arguments).
    fn op(&mut self, i: usize) {
        let l = self.live[i].inst.lib.clone();
        let b = &l.table;
        let c = self.live[i].inst.c;
        let (nx, nz) = (self.live[i].nx, self.live[i].nz);
        match self.base.rng.gen_range(0..19) {
            0 => {
                let s = unsafe { b.fmi2EnterEventMode(c) };
                self.moved(i, "fmi2EnterEventMode", s, Shadow::Event);
            }
            1 => {
                let null = self.base.rng.gen_bool(0.1);
                let mut info = fmi2EventInfo {
                    newDiscreteStatesNeeded: 9,
                    terminateSimulation: 9,
                    nominalsOfContinuousStatesChanged: 9,
                    valuesOfContinuousStatesChanged: 9,
                    nextEventTimeDefined: 9,
                    nextEventTime: f64::NAN,
                };
                let s = unsafe { b.fmi2NewDiscreteStates(c, out_or_null(null, &mut info)) };
                self.post(i, "fmi2NewDiscreteStates", s, null, |t| {
                    t.next_event = (info.nextEventTimeDefined != 0).then_some(info.nextEventTime)
                });
                if s == OK && !null {
                    self.check_event_info(&info);
                }
            }
            2 => {
                let s = unsafe { b.fmi2EnterContinuousTimeMode(c) };
                self.moved(i, "fmi2EnterContinuousTimeMode", s, Shadow::Continuous);
            }
            3 => {
                let null = self.base.rng.gen_bool(0.1);
                let (mut e, mut term) = (9, 9);
                let s = unsafe {
                    b.fmi2CompletedIntegratorStep(c, 1, out_or_null(null, &mut e), &mut term)
                };
                self.post(i, "fmi2CompletedIntegratorStep", s, null, |_| {});
                if s == OK && (e != 0 || term != 0) {
                    self.base.recorder.violation(format!(
                        "fmi2CompletedIntegratorStep asked for ({e}, {term})"
                    ));
                }
            }
            4 => {
                let t = real_value(&mut self.base.rng);
                let s = unsafe { b.fmi2SetTime(c, t) };
                self.post(i, "fmi2SetTime", s, !t.is_finite(), |tr| tr.time = t);
            }
            5 => {
                let (n, mut bad) = self.count(nx);
                let vals: Vec<f64> = (0..n).map(|_| real_value(&mut self.base.rng)).collect();
                bad |= vals.iter().any(|v| !v.is_finite());
                let null = n > 0 && self.base.rng.gen_bool(0.05);
                let s = unsafe {
                    b.fmi2SetContinuousStates(c, if null { ptr::null() } else { vals.as_ptr() }, n)
                };
                self.post(i, "fmi2SetContinuousStates", s, bad || null, |_| {});
            }
            6..=9 => {
                let (f, right): (&'static str, usize) = match self.base.rng.gen_range(0..4) {
                    0 => ("fmi2GetDerivatives", nx),
                    1 => ("fmi2GetEventIndicators", nz),
                    2 => ("fmi2GetContinuousStates", nx),
                    _ => ("fmi2GetNominalsOfContinuousStates", nx),
                };
                let (n, bad) = self.count(right);
                let null = n > 0 && self.base.rng.gen_bool(0.05);
                let uncomputable =
                    f != "fmi2GetNominalsOfContinuousStates" && self.uncomputable(i).is_some();
                let mut out = vec![0.0; n];
                let p = if null {
                    ptr::null_mut()
                } else {
                    out.as_mut_ptr()
                };
                let s = unsafe {
                    match f {
                        "fmi2GetDerivatives" => b.fmi2GetDerivatives(c, p, n),
                        "fmi2GetEventIndicators" => b.fmi2GetEventIndicators(c, p, n),
                        "fmi2GetContinuousStates" => b.fmi2GetContinuousStates(c, p, n),
                        _ => b.fmi2GetNominalsOfContinuousStates(c, p, n),
                    }
                };
                self.post(i, f, s, bad || null || uncomputable, |_| {});
                if f == "fmi2GetNominalsOfContinuousStates"
                    && s == OK
                    && !null
                    && let Some(v) = out.iter().find(|v| !(v.is_finite() && **v > 0.0))
                {
                    self.base
                        .recorder
                        .violation(format!("nominal {v} is not positive and finite"));
                }
            }
            10 => {
                let s = unsafe { b.fmi2DoStep(c, self.live[i].time, 1e-3, 0) };
                self.post(i, "fmi2DoStep", s, false, |_| {});
            }
            11 => {
                let vr = [l
                    .md
                    .variables
                    .iter()
                    .find(|v| v.causality == Causality::Input)
                    .unwrap()
                    .vr];
                let s = unsafe { b.fmi2SetRealInputDerivatives(c, vr.as_ptr(), 1, &1, &0.5) };
                self.post(i, "fmi2SetRealInputDerivatives", s, false, |_| {});
                let mut v = 0.0;
                let s = unsafe { b.fmi2GetRealOutputDerivatives(c, vr.as_ptr(), 1, &1, &mut v) };
                self.post(i, "fmi2GetRealOutputDerivatives", s, false, |_| {});
            }
            12 => {
                let s = unsafe { b.fmi2Terminate(c) };
                self.moved(i, "fmi2Terminate", s, Shadow::Terminated);
            }
            13 => self.reset(i),
            14 => self.op_set_real(i),
            15 => {
                let vrs = l.md.real_vrs();
                let mut out = vec![0.0; vrs.len()];
                // All Real variables: the outputs and calculated parameters among them.
                let uncomputable = self.uncomputable(i).is_some();
                let s = unsafe { b.fmi2GetReal(c, vrs.as_ptr(), vrs.len(), out.as_mut_ptr()) };
                self.post(i, "fmi2GetReal", s, uncomputable, |_| {});
            }
            16 => {
                let s = unsafe { b.fmi2ExitInitializationMode(c) };
                self.base.recorder.rec("fmi2ExitInitializationMode", s);
                let shadow = self.live[i].shadow;
                let text = self.live[i].inst.take_text();
                if shadow == Shadow::Init {
                    self.check_exit(i, s, &text);
                    return;
                }
                if s != ERROR {
                    self.base.recorder.violation(format!(
                        "fmi2ExitInitializationMode in {} returned {}",
                        shadow.name(),
                        status_name(s)
                    ));
                }
                if shadow != Shadow::Error && !text.contains("fmi2ExitInitializationMode") {
                    self.base.recorder.violation(format!(
                        "fmi2ExitInitializationMode refused without naming it: {text}"
                    ));
                }
                self.live[i].shadow = Shadow::Error;
            }
            17 => self.op_state(i),
            _ => {
                let s = unsafe { b.fmi2EnterInitializationMode(c) };
                self.moved(i, "fmi2EnterInitializationMode", s, Shadow::Init);
            }
        }
    }
    fn guided_share(&self) -> f64 {
        0.65
    }
}

/// Runs `sequences` Model Exchange sequences from `seed`.
pub fn run(seed: u64, sequences: u64) -> Report {
    harness::run(Harness::new(seed), sequences)
}
