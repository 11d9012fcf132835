//! The mixed abuse harness: Co-Simulation and Model Exchange instances of both FMUs in one
//! process and one random sequence, created and freed in random order, each driven by its
//! own harness (`abuse`, `abuse_me`), and in between calls across the interfaces:
//!
//! - a call of the other interface (fmi2SetTime on a Co-Simulation instance, fmi2DoStep on
//!   a Model Exchange one, ...): fmi2Error, with a message naming the call and the state
//!   (semantics sections 9 and 10);
//! - an FMU state taken by an instance of the other interface, set into this one: fmi2Error,
//!   with a message naming fmi2SetFMUstate and both interfaces, and nothing the instance
//!   holds changes (semantics section 10: "FMU states and their serialized form remember
//!   which interface they belong to");
//! - a serialized state of the other interface, deserialized by this instance: accepted (it
//!   is an intact state of this FMU), and the state it gives is refused by fmi2SetFMUstate
//!   as above, then freed.
//!
//! A state of the other FMU is refused whatever its interface.

use rand::Rng;

use crate::fmi2::*;
use crate::harness::{self, Pool, Report, Scaffold};
use crate::shadow::{CO_SIMULATION_CALLS, MODEL_EXCHANGE_CALLS, Rule, Shadow, rule};
use crate::{Inst, Which, abuse, abuse_me, bits};
use fmu_host::fmi2::me_calls::cleared_event_info;
use fmu_host::fmi2::model_description::Causality;
use fmu_host::library::Interface;
use fmu_host::status::{ERROR, OK, status_name};

pub struct Harness {
    /// Its recorder records the cross-interface calls (the two harnesses record their own).
    base: Scaffold,
    cs: abuse::Harness,
    me: abuse_me::Harness,
}

/// What a cross call is made on: the instance's interface, FMU, component and state.
struct Target {
    interface: Interface,
    which: Which,
    c: fmi2Component,
    shadow: Shadow,
}

/// All Real values of an instance in a state where reading them cannot fail or calculate
/// anything (for "a refused call changes nothing").
fn real_values(inst: &Inst, interface: Interface, shadow: Shadow) -> Option<Vec<u64>> {
    if shadow == Shadow::Init || rule(interface, "fmi2GetReal", shadow) != Rule::Allowed {
        return None;
    }
    let (s, v) = inst.read_real(&inst.lib.md.real_vrs());
    inst.clear_messages();
    (s == OK).then(|| bits(&v))
}

impl Harness {
    /// The harness instance `i` (counted over both) lives in, and its index there.
    fn side(&mut self, i: usize) -> (&mut dyn Pool, usize) {
        let n = self.cs.live.len();
        if i < n {
            (&mut self.cs, i)
        } else {
            (&mut self.me, i - n)
        }
    }

    pub fn new(seed: u64) -> Harness {
        Harness {
            cs: abuse::Harness::new(seed.wrapping_add(1)),
            me: abuse_me::Harness::new(seed.wrapping_add(2)),
            base: Scaffold::new(seed, "mixed"),
        }
    }

    /// Instance `i` of the pool: the Co-Simulation ones first.
    fn target(&self, i: usize) -> Target {
        let n = self.cs.live.len();
        let (interface, inst, shadow) = if i < n {
            let t = &self.cs.live[i];
            (Interface::CoSimulation, &t.inst, t.shadow)
        } else {
            let t = &self.me.live[i - n];
            (Interface::ModelExchange, &t.inst, t.shadow)
        };
        Target {
            interface,
            which: inst.which(),
            c: inst.c,
            shadow,
        }
    }

    fn inst(&self, i: usize) -> &Inst {
        let n = self.cs.live.len();
        if i < n {
            &self.cs.live[i].inst
        } else {
            &self.me.live[i - n].inst
        }
    }

    /// Records the status of a call on instance `i` in its own harness (which checks it
    /// against its state table and moves the shadow); returns the messages it logged.
    fn post(&mut self, i: usize, f: &'static str, s: fmi2Status, bad: bool) -> String {
        let n = self.cs.live.len();
        if i < n {
            self.cs.post(i, f, s, bad, |_| {})
        } else {
            self.me.post(i - n, f, s, bad, |_| {})
        }
    }

    /// Switches the error messages of instance `i` on (a master may have switched them off).
    fn log_errors(&mut self, i: usize) {
        let c = self.target(i).c;
        let s = unsafe {
            self.inst(i).lib.table.fmi2SetDebugLogging(
                c,
                1,
                1,
                [c"logStatusError".as_ptr()].as_ptr(),
            )
        };
        self.post(i, "fmi2SetDebugLogging", s, false);
    }

    /// A call that only the other interface has.
    fn foreign_call(&mut self, i: usize) {
        self.log_errors(i);
        let t = self.target(i);
        let lib = self.inst(i).lib.clone();
        let b = &lib.table;
        let c = t.c;
        let mut x = [0.0f64; 8];
        let (f, s) = match t.interface {
            Interface::CoSimulation => {
                let k = self.base.rng.gen_range(0..MODEL_EXCHANGE_CALLS.len());
                let f = MODEL_EXCHANGE_CALLS[k];
                let p = x.as_mut_ptr();
                let s = unsafe {
                    match f {
                        "fmi2EnterEventMode" => b.fmi2EnterEventMode(c),
                        "fmi2NewDiscreteStates" => {
                            b.fmi2NewDiscreteStates(c, &mut cleared_event_info())
                        }
                        "fmi2EnterContinuousTimeMode" => b.fmi2EnterContinuousTimeMode(c),
                        "fmi2CompletedIntegratorStep" => {
                            let (mut e, mut term) = (0, 0);
                            b.fmi2CompletedIntegratorStep(c, 1, &mut e, &mut term)
                        }
                        "fmi2SetTime" => b.fmi2SetTime(c, 0.5),
                        "fmi2SetContinuousStates" => b.fmi2SetContinuousStates(c, p, 2),
                        "fmi2GetContinuousStates" => b.fmi2GetContinuousStates(c, p, 2),
                        "fmi2GetDerivatives" => b.fmi2GetDerivatives(c, p, 2),
                        "fmi2GetEventIndicators" => b.fmi2GetEventIndicators(c, p, 1),
                        _ => b.fmi2GetNominalsOfContinuousStates(c, p, 2),
                    }
                };
                (f, s)
            }
            Interface::ModelExchange => {
                let k = self.base.rng.gen_range(0..CO_SIMULATION_CALLS.len());
                let f = CO_SIMULATION_CALLS[k];
                let vr = lib.md.filter(|v| v.causality == Causality::Input)[0].vr;
                let s = unsafe {
                    match f {
                        "fmi2DoStep" => b.fmi2DoStep(c, 0.0, 1e-3, 1),
                        "fmi2CancelStep" => b.fmi2CancelStep(c),
                        "fmi2SetRealInputDerivatives" => {
                            b.fmi2SetRealInputDerivatives(c, &vr, 1, &1, &0.5)
                        }
                        "fmi2GetRealOutputDerivatives" => {
                            b.fmi2GetRealOutputDerivatives(c, &vr, 1, &1, x.as_mut_ptr())
                        }
                        _ => b.fmi2GetRealStatus(
                            c,
                            fmi2StatusKind_fmi2LastSuccessfulTime,
                            x.as_mut_ptr(),
                        ),
                    }
                };
                (f, s)
            }
        };
        let text = self.post(i, f, s, false);
        self.base
            .recorder
            .mark("call of the other interface", status_name(s));
        if !matches!(t.shadow, Shadow::Error | Shadow::Unknown)
            && !harness::names_call_and_state(&text, f, t.shadow)
        {
            self.base.recorder.violation(format!(
                "{f} on a {} instance in {} refused without naming the call and the state: {text}",
                t.interface.name(),
                t.shadow.name()
            ));
        }
    }

    /// A live state of the other interface (either FMU), with the FMU it belongs to.
    fn foreign_state(&mut self, interface: Interface) -> Option<(Which, fmi2FMUstate)> {
        let pool: Vec<(Which, fmi2FMUstate)> = match interface {
            // A state of unknown content may hold any interface code: left out.
            Interface::ModelExchange => self
                .cs
                .saved
                .iter()
                .filter(|s| s.shadow != Shadow::Unknown)
                .map(|s| (s.which, s.ptr))
                .collect(),
            Interface::CoSimulation => self.me.saved.iter().map(|s| (s.which, s.ptr)).collect(),
        };
        (!pool.is_empty()).then(|| pool[self.base.rng.gen_range(0..pool.len())])
    }

    /// A serialized state of the other interface and this FMU.
    fn foreign_blob(&mut self, interface: Interface, which: Which) -> Option<Vec<u8>> {
        let pool: Vec<&Vec<u8>> = match interface {
            Interface::ModelExchange => self
                .cs
                .blobs
                .iter()
                .filter(|b| b.which == which && b.shadow != Shadow::Unknown)
                .map(|b| &b.bytes)
                .collect(),
            Interface::CoSimulation => self
                .me
                .blobs
                .iter()
                .filter(|(w, _)| *w == which)
                .map(|(_, b)| b)
                .collect(),
        };
        (!pool.is_empty()).then(|| pool[self.base.rng.gen_range(0..pool.len())].clone())
    }

    /// fmi2SetFMUstate of a state taken by the other interface: refused, naming the
    /// interfaces when the state is of this FMU, and nothing changes.
    fn set_foreign_state(&mut self, i: usize, which: Which, st: fmi2FMUstate) {
        self.log_errors(i);
        let t = self.target(i);
        let before = real_values(self.inst(i), t.interface, t.shadow);
        let s = unsafe { self.inst(i).lib.table.fmi2SetFMUstate(t.c, st) };
        let text = self.post(i, "fmi2SetFMUstate", s, true);
        self.base
            .recorder
            .mark("fmi2SetFMUstate (other interface)", status_name(s));
        let other = match t.interface {
            Interface::CoSimulation => Interface::ModelExchange,
            Interface::ModelExchange => Interface::CoSimulation,
        };
        if which == t.which
            && s == ERROR
            && t.shadow != Shadow::Unknown
            && !(text.contains("fmi2SetFMUstate")
                && text.contains(other.name())
                && text.contains(t.interface.name()))
        {
            self.base.recorder.violation(format!(
                "a {} state set into a {} instance was refused without naming the interfaces: {text}",
                other.name(),
                t.interface.name()
            ));
        }
        if let Some(before) = before
            && s == ERROR
            && real_values(self.inst(i), t.interface, Shadow::Error)
                .is_some_and(|after| after != before)
        {
            self.base.recorder.violation(format!(
                "a refused {} state changed the values of a {} instance",
                other.name(),
                t.interface.name()
            ));
        }
    }

    /// One call across the interfaces on instance `i`.
    fn cross(&mut self, i: usize) {
        let t = self.target(i);
        match self.base.rng.gen_range(0..3) {
            0 => self.foreign_call(i),
            1 => {
                if let Some((which, st)) = self.foreign_state(t.interface) {
                    self.set_foreign_state(i, which, st);
                }
            }
            _ => {
                let Some(bytes) = self.foreign_blob(t.interface, t.which) else {
                    return;
                };
                self.log_errors(i);
                let lib = self.inst(i).lib.clone();
                let b = &lib.table;
                let mut st: fmi2FMUstate = std::ptr::null_mut();
                let s = unsafe {
                    b.fmi2DeSerializeFMUstate(
                        t.c,
                        bytes.as_ptr() as *const fmi2Byte,
                        bytes.len(),
                        &mut st,
                    )
                };
                let text = self.post(i, "fmi2DeSerializeFMUstate", s, false);
                self.base
                    .recorder
                    .mark("fmi2DeSerializeFMUstate (other interface)", status_name(s));
                if s != OK {
                    // (A Model Exchange instance's own harness checks that it succeeds.)
                    if t.interface == Interface::CoSimulation && t.shadow != Shadow::Unknown {
                        self.base.recorder.violation(format!(
                            "an intact serialized state of the other interface was refused by a {} instance in {}: {} {text}",
                            t.interface.name(),
                            t.shadow.name(),
                            status_name(s)
                        ));
                    }
                    return;
                }
                self.set_foreign_state(i, t.which, st);
                let s = unsafe { self.inst(i).lib.table.fmi2FreeFMUstate(t.c, &mut st) };
                self.post(i, "fmi2FreeFMUstate", s, false);
                if s != OK || !st.is_null() {
                    self.base.recorder.violation(format!(
                        "fmi2FreeFMUstate of a deserialized state returned {}",
                        status_name(s)
                    ));
                }
            }
        }
    }

    /// Before a call of the inner harnesses: the sequence number, and for the Co-Simulation
    /// one (which passes freed components and states on purpose) the addresses that the
    /// Model Exchange instances and states now use.
    fn hand_over(&mut self) {
        self.cs.base.recorder.seq = self.base.recorder.seq;
        self.me.base.recorder.seq = self.base.recorder.seq;
        let me = &self.me;
        self.cs.in_use_elsewhere.clear();
        self.cs.in_use_elsewhere.extend(
            me.live
                .iter()
                .map(|t| t.inst.c as usize)
                .chain(me.saved.iter().map(|s| s.ptr as usize)),
        );
    }
}

impl Pool for Harness {
    fn base(&mut self) -> &mut Scaffold {
        &mut self.base
    }
    fn finish(self) -> Report {
        let mut report = self.base.recorder.report;
        report.absorb(self.cs.finish());
        report.absorb(self.me.finish());
        report
    }
    fn live(&self) -> usize {
        self.cs.live.len() + self.me.live.len()
    }
    fn create(&mut self) {
        let pool: &mut dyn Pool = if self.base.rng.gen_bool(0.5) {
            &mut self.cs
        } else {
            &mut self.me
        };
        if !pool.full() {
            pool.create();
        }
        let live = self.live();
        self.base.recorder.live_at_once(live);
    }
    fn free(&mut self, i: usize) {
        let (pool, j) = self.side(i);
        pool.free(j);
    }
    fn guided(&mut self, i: usize) {
        self.hand_over();
        let (pool, j) = self.side(i);
        pool.guided(j);
    }
    fn op(&mut self, i: usize) {
        self.hand_over();
        if self.base.rng.gen_bool(0.3) {
            self.cross(i);
            self.cs.drop_dead();
        } else {
            let (pool, j) = self.side(i);
            pool.op(j);
        }
    }
    fn guided_share(&self) -> f64 {
        0.6
    }
    fn check(&mut self) {
        self.cs.check();
    }
}

/// Runs `sequences` mixed sequences from `seed`.
pub fn run(seed: u64, sequences: u64) -> Report {
    harness::run(Harness::new(seed), sequences)
}
