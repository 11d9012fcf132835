//! The abuse harness: random call sequences with random (often invalid) arguments over
//! both libraries, checked against a shadow of the FMI 2.0 state machine (semantics section 9).
//!
//! Null pointers are passed only where fmi-export/src/ffi.rs documents that they are
//! handled: a null component, null arrays with a non-zero count, null state pointers. A
//! component of the *other* library, and freed (and double-freed) components, are also
//! passed (ffi.rs: the registry of live components rejects them without reading them).

use std::ptr;

use rand::Rng;

use crate::fmi2::*;
use crate::harness::{self, Judged, Pool, Report, Scaffold, out_or_null, real_value, start_values};
use crate::param_rules::{self, Values};
use crate::shadow::{Shadow, rule};
use crate::{Inst, Which, lib};
use fmu_host::fmi2::instance::InstanceOptions;
use fmu_host::fmi2::model_description::{Causality, VarType, Variability, Variable};
use fmu_host::library::Interface;
use fmu_host::status::{DISCARD, ERROR, FATAL, OK, status_name};

/// A live Co-Simulation instance and what the harness knows about it.
pub(crate) struct Tracked {
    dead: bool,
    pub(crate) inst: Inst,
    pub(crate) shadow: Shadow,
    time: f64,
    stop: Option<f64>,
    /// The parameter values the instance holds (start values, accepted sets, restored
    /// states), unless it restored a state of unknown content.
    params: Option<Values>,
}

impl Tracked {
    /// After fmi2Reset: instantiated, with the start values.
    fn reset(&mut self) {
        self.shadow = Shadow::Instantiated;
        self.time = 0.0;
        self.stop = None;
        self.params = Some(start_values(self.inst.which()));
    }

    /// After fmi2SetFMUstate of `sv`.
    fn restore(&mut self, sv: &Saved) {
        self.shadow = sv.shadow;
        self.time = sv.time;
        self.stop = sv.stop;
        self.params = sv.params.clone();
    }
}

/// A live FMU state taken (or deserialized) by a Co-Simulation instance.
#[derive(Clone)]
pub(crate) struct Saved {
    pub(crate) which: Which,
    pub(crate) ptr: fmi2FMUstate,
    /// The instance's state when it was taken (Unknown: content unknown).
    pub(crate) shadow: Shadow,
    time: f64,
    stop: Option<f64>,
    params: Option<Values>,
}

/// A serialized FMU state of a Co-Simulation instance.
#[derive(Clone)]
pub(crate) struct Blob {
    pub(crate) which: Which,
    pub(crate) bytes: Vec<u8>,
    pub(crate) shadow: Shadow,
    time: f64,
    stop: Option<f64>,
    params: Option<Values>,
}

const MAX_LIVE: usize = 12;

pub struct Harness {
    pub(crate) base: Scaffold,
    pub(crate) live: Vec<Tracked>,
    pub(crate) saved: Vec<Saved>,
    freed: Vec<(Which, usize)>,
    /// Addresses of freed components, by library.
    freed_components: Vec<(Which, usize)>,
    pub(crate) blobs: Vec<Blob>,
    /// Addresses of the components and FMU states live outside this harness (the mixed
    /// harness's Model Exchange ones): a freed address they reuse is not freed any more.
    pub(crate) in_use_elsewhere: Vec<usize>,
    /// Leave out h = 5e-324 (the known estimator panic), to see what else is found.
    pub exclude_tiny_h: bool,
}

impl Harness {
    pub fn new(seed: u64) -> Harness {
        Harness {
            live: Vec::new(),
            saved: Vec::new(),
            freed: Vec::new(),
            freed_components: Vec::new(),
            blobs: Vec::new(),
            base: Scaffold::new(seed, "CS"),
            in_use_elsewhere: Vec::new(),
            exclude_tiny_h: false,
        }
    }

    /// Records a call on live instance `i`, checks the state rule and the expected error,
    /// and updates the shadow (Error on fmi2Error; `on_ok` otherwise). Returns the messages
    /// the call logged.
    pub(crate) fn post(
        &mut self,
        i: usize,
        f: &'static str,
        s: fmi2Status,
        expect_error: bool,
        on_ok: impl FnOnce(&mut Tracked),
    ) -> String {
        self.base.recorder.rec(f, s);
        let text = self.live[i].inst.take_text();
        if s == FATAL {
            self.base
                .recorder
                .violation(format!("{f}: fatal message: {text}"));
        }
        let shadow = self.live[i].shadow;
        self.base.recorder.judge(Judged {
            f,
            s,
            rule: rule(Interface::CoSimulation, f, shadow),
            bad: expect_error,
            exact: false,
            state: shadow,
            text: None,
        });
        if s == DISCARD {
            if f == "fmi2DoStep" {
                if shadow != Shadow::StepComplete && shadow != Shadow::Unknown {
                    self.base
                        .recorder
                        .violation(format!("fmi2DoStep in state {shadow:?} returned Discard"));
                }
                self.live[i].shadow = Shadow::StepFailed;
                self.base.recorder.report.discarded_steps += 1;
            } else if f != "fmi2Get*Status" {
                self.base
                    .recorder
                    .violation(format!("{f} returned Discard"));
            }
        } else if s == ERROR {
            self.live[i].shadow = Shadow::Error;
        } else if s == FATAL {
            // Only freeing is left (recorded as a violation by `rec`).
            self.live[i].shadow = Shadow::Unknown;
            self.live[i].dead = true;
        } else if s == OK || s == crate::WARNING {
            on_ok(&mut self.live[i]);
        }
        text
    }

    fn which(&mut self) -> Which {
        if self.base.rng.gen_bool(0.5) {
            Which::Etsmc
        } else {
            Which::Plant
        }
    }

    /// A value reference of the instance's FMU: mostly valid, sometimes unknown.
    fn vrs(&mut self, i: usize, pick: impl Fn(&Variable) -> bool) -> (Vec<u32>, bool) {
        let md = &self.live[i].inst.lib.md;
        let pool: Vec<u32> = md
            .variables
            .iter()
            .filter(|v| pick(v))
            .map(|v| v.vr)
            .collect();
        let unknown = md.unknown_vr();
        let n = match self.base.rng.gen_range(0..10) {
            0 => 0,
            1 => 20, // beyond the stack buffer of the getters
            _ => self.base.rng.gen_range(1..4),
        };
        let mut bad = false;
        let mut out = Vec::with_capacity(n);
        for _ in 0..n {
            if pool.is_empty() || self.base.rng.gen_bool(0.08) {
                bad = true;
                out.push(match self.base.rng.gen_range(0..3) {
                    0 => unknown,
                    1 => u32::MAX,
                    _ => unknown + self.base.rng.gen_range(0..1000),
                });
            } else {
                out.push(pool[self.base.rng.gen_range(0..pool.len())]);
            }
        }
        (out, bad)
    }

    fn comp(&mut self, i: usize) -> (fmi2Component, bool) {
        // Occasionally the other library's live component, a freed one or NULL (all: Error,
        // ffi.rs). A freed address that a live instance now reuses is that instance.
        match self.base.rng.gen_range(0..40) {
            0 => (ptr::null_mut(), true),
            2 | 3 => {
                let which = self.live[i].inst.which();
                let freed: Vec<usize> = self
                    .freed_components
                    .iter()
                    .filter(|(w, p)| {
                        *w == which
                            && !self.live.iter().any(|t| t.inst.c as usize == *p)
                            && !self.in_use_elsewhere.contains(p)
                    })
                    .map(|(_, p)| *p)
                    .collect();
                if freed.is_empty() {
                    (self.live[i].inst.c, false)
                } else {
                    self.base.recorder.report.freed_component_calls += 1;
                    (
                        freed[self.base.rng.gen_range(0..freed.len())] as fmi2Component,
                        true,
                    )
                }
            }
            1 => {
                let which = self.live[i].inst.which();
                match self.live.iter().find(|t| t.inst.which() != which) {
                    Some(t) => (t.inst.c, true),
                    None => (self.live[i].inst.c, false),
                }
            }
            _ => (self.live[i].inst.c, false),
        }
    }

    /// All Real variables (name=value), for the report of a step that panicked.
    fn dump(&self, i: usize) -> String {
        let inst = &self.live[i].inst;
        let md = &inst.lib.md;
        let (s, v) = inst.read_real(&md.real_vrs());
        if s != OK {
            return format!("(GetReal: {})", status_name(s));
        }
        let mut out: Vec<String> = md
            .variables
            .iter()
            .filter(|v| v.is_real())
            .zip(v)
            .map(|(var, x)| format!("{}={x:e}", var.name))
            .collect();
        if inst.which() == Which::Etsmc {
            let (_, tr) = inst.read_integer(&[crate::vr(md, "trigger")]);
            out.push(format!("trigger={tr:?}"));
        }
        out.join(" ")
    }

    fn step_call(&mut self, i: usize, c: fmi2Component, t: f64, h: f64, bad: bool) {
        let before = if self.live[i].shadow == Shadow::StepComplete {
            self.dump(i)
        } else {
            String::new()
        };
        let s = unsafe { self.live[i].inst.lib.table.fmi2DoStep(c, t, h, 0) };
        if bad && s == OK && self.live[i].shadow == Shadow::StepComplete {
            let (time, stop) = (self.live[i].time, self.live[i].stop);
            self.base.recorder.violation(format!(
                "fmi2DoStep(t = {t:e}, h = {h:e}) accepted; shadow time {time:e}, stop {stop:?}"
            ));
        }
        if s == FATAL {
            self.base.recorder.violation(format!(
                "fmi2DoStep(t = {t:e}, h = {h:e}) panicked; before: {before}"
            ));
        }
        self.post(i, "fmi2DoStep", s, bad, |tr| tr.time = t + h);
    }

    /// The parameter rule that instance `i`'s values break (`Some(None)`: none), when the
    /// harness knows its values.
    fn broken_rule(&self, i: usize, params: Option<&Values>) -> Option<Option<String>> {
        params.map(|p| param_rules::broken(self.live[i].inst.which(), p))
    }

    /// Counts the outcomes of the calls the parameter rules predict, by prediction.
    fn mark_prediction(
        &mut self,
        what: &'static str,
        known: &Option<Option<String>>,
        s: fmi2Status,
    ) {
        let key = match (what, known) {
            (_, None) => return,
            ("exit initialization", Some(Some(_))) => "exit initialization (rule broken)",
            ("exit initialization", Some(None)) => "exit initialization (rules kept)",
            ("tunable change", Some(Some(_))) => "tunable change (rule broken)",
            ("tunable change", Some(None)) => "tunable change (rules kept)",
            (_, Some(Some(_))) => "read calculated in init (rule broken)",
            (_, Some(None)) => "read calculated in init (rules kept)",
        };
        self.base.recorder.mark(key, status_name(s));
    }

    /// Marks a prediction of the parameter rules (`known`: whether the harness knows, and
    /// which rule is broken), and records a violation when the call `f` that breaks no rule
    /// did not succeed.
    fn judge_prediction(
        &mut self,
        what: &'static str,
        known: &Option<Option<String>>,
        f: &str,
        s: fmi2Status,
        text: &str,
    ) {
        self.mark_prediction(what, known, s);
        if *known == Some(None) && s != OK {
            self.base.recorder.violation(format!(
                "{f} ({what}) with parameters that break no rule returned {}: {text}",
                status_name(s)
            ));
        }
    }

    /// fmi2ExitInitializationMode: in initialization mode, refused exactly when a parameter
    /// rule is broken (docs/behaviour.md, "Rejected values are never stored"), accepted otherwise.
    fn exit_init(&mut self, i: usize, c: fmi2Component) {
        let s = unsafe { self.live[i].inst.lib.table.fmi2ExitInitializationMode(c) };
        let known = if self.live[i].shadow == Shadow::Init {
            self.broken_rule(i, self.live[i].params.as_ref())
        } else {
            None
        };
        let refused = matches!(known, Some(Some(_)));
        let text = self.post(i, "fmi2ExitInitializationMode", s, refused, |t| {
            t.shadow = Shadow::StepComplete
        });
        self.judge_prediction(
            "exit initialization",
            &known,
            "fmi2ExitInitializationMode",
            s,
            &text,
        );
    }

    /// A getter: in initialization mode a calculated variable is calculated from the
    /// parameters set so far, so reading one is refused exactly when a parameter rule is
    /// broken (docs/behaviour.md, "Initial unknowns in initialization mode").
    fn post_read(&mut self, i: usize, f: &'static str, s: fmi2Status, bad: bool, vrs: &[u32]) {
        let md = &self.live[i].inst.lib.md;
        let calculated = vrs.iter().any(|vr| {
            md.variables
                .iter()
                .any(|v| v.vr == *vr && v.is_calculated())
        });
        let known = if self.live[i].shadow == Shadow::Init && calculated {
            self.broken_rule(i, self.live[i].params.as_ref())
        } else {
            None
        };
        let refused = matches!(known, Some(Some(_)));
        let text = self.post(i, f, s, bad || refused, |_| {});
        if !bad {
            self.judge_prediction("read calculated in initialization", &known, f, s, &text);
        }
    }

    /// A setter of Real or Integer variables: in step complete a change of tunable
    /// parameters is validated as a whole, so it is refused exactly when the values it
    /// leaves break a parameter rule, and accepted otherwise; what is accepted is what the
    /// instance holds from then on.
    fn post_parameter_set(
        &mut self,
        i: usize,
        f: &'static str,
        s: fmi2Status,
        bad: bool,
        vrs: &[u32],
        vals: &[f64],
    ) {
        let md = self.live[i].inst.lib.md.clone();
        let shadow = self.live[i].shadow;
        let names: Vec<Option<&str>> = vrs
            .iter()
            .map(|vr| {
                md.variables
                    .iter()
                    .find(|v| v.vr == *vr && v.causality == Causality::Parameter)
                    .map(|v| v.name.as_str())
            })
            .collect();
        // Outputs, calculated and local variables are never set; fixed parameters only
        // before initialization ends.
        let unsettable = vrs.iter().any(|vr| {
            md.variables.iter().any(|v| {
                v.vr == *vr
                    && (matches!(
                        v.causality.as_str(),
                        "output" | "calculatedParameter" | "local"
                    ) || (v.causality == Causality::Parameter
                        && v.variability == Variability::Fixed
                        && shadow == Shadow::StepComplete))
            })
        });
        let bad = bad || unsettable;
        let tuning = shadow == Shadow::StepComplete && names.iter().any(Option::is_some);
        let next = self.live[i].params.clone().map(|mut p| {
            for (name, v) in names.iter().zip(vals) {
                if let Some(name) = name {
                    p.insert(name.to_string(), *v);
                }
            }
            p
        });
        let known = if tuning {
            self.broken_rule(i, next.as_ref())
        } else {
            None
        };
        let refused = matches!(known, Some(Some(_)));
        let settable = matches!(
            shadow,
            Shadow::Instantiated | Shadow::Init | Shadow::StepComplete
        );
        let text = self.post(i, f, s, bad || refused, |t| {
            if settable {
                t.params = next;
            }
        });
        if !bad {
            self.judge_prediction("tunable change", &known, f, s, &text);
        }
    }

    /// One random call on live instance `i`.
    fn random_call(&mut self, i: usize) {
        let (c, foreign) = self.comp(i);
        let l = self.live[i].inst.lib.clone();
        let b = &l.table;
        if foreign {
            // Any entry point on a null/foreign/freed component: fmi2Error, nothing read.
            let s = match self.base.rng.gen_range(0..8) {
                0 => unsafe { b.fmi2DoStep(c, 0.0, 1e-3, 1) },
                1 => unsafe { b.fmi2Reset(c) },
                2 => {
                    let mut v = [0.0];
                    unsafe { b.fmi2GetReal(c, [0u32].as_ptr(), 1, v.as_mut_ptr()) }
                }
                3 => {
                    let mut v = 0.0;
                    unsafe { b.fmi2GetRealStatus(c, fmi2StatusKind_fmi2LastSuccessfulTime, &mut v) }
                }
                4 => unsafe { b.fmi2SetReal(c, [0u32].as_ptr(), 1, [1.0].as_ptr()) },
                5 => unsafe { b.fmi2ExitInitializationMode(c) },
                6 => {
                    // A double free (or a free of a foreign pointer) is ignored; the next
                    // call must still be refused.
                    unsafe { b.fmi2FreeInstance(c) };
                    unsafe { b.fmi2Terminate(c) }
                }
                _ => {
                    let mut st: fmi2FMUstate = ptr::null_mut();
                    unsafe { b.fmi2GetFMUstate(c, &mut st) }
                }
            };
            self.base.recorder.expect(
                "(null, foreign or freed component)",
                s,
                ERROR,
                "call on a null/foreign/freed component",
            );
            return;
        }
        let which = Which::of(&l);
        let shadow = self.live[i].shadow;
        match self.base.rng.gen_range(0..100) {
            0..=3 => {
                let start = if self.base.rng.gen_bool(0.8) {
                    0.0
                } else {
                    real_value(&mut self.base.rng)
                };
                let stop = match self.base.rng.gen_range(0..4) {
                    0 => Some(start + 0.05),
                    1 => Some(real_value(&mut self.base.rng)),
                    _ => None,
                };
                let bad = !start.is_finite() || stop.is_some_and(|s| s.is_nan() || s < start);
                let s = unsafe {
                    b.fmi2SetupExperiment(
                        c,
                        self.base.rng.gen_bool(0.5) as i32,
                        1e-6,
                        start,
                        stop.is_some() as i32,
                        stop.unwrap_or(0.0),
                    )
                };
                self.post(i, "fmi2SetupExperiment", s, bad, |t| {
                    t.time = start;
                    t.stop = stop;
                });
            }
            4..=7 => {
                let s = unsafe { b.fmi2EnterInitializationMode(c) };
                self.post(i, "fmi2EnterInitializationMode", s, false, |t| {
                    t.shadow = Shadow::Init
                });
            }
            8..=12 => self.exit_init(i, c),
            13..=32 => self.op_step(i, c),
            33..=45 => self.op_set_real(i, c),
            46..=49 => {
                let (vrs, bad) = self.vrs(i, |v| v.is_integer_access());
                let vals: Vec<i32> = vrs
                    .iter()
                    .map(|_| match self.base.rng.gen_range(0..5) {
                        0 => 7,
                        1 => i32::MIN,
                        2 => 0,
                        _ => self.base.rng.gen_range(1..5),
                    })
                    .collect();
                let null = self.base.rng.gen_bool(0.05) && !vrs.is_empty();
                let s = unsafe {
                    b.fmi2SetInteger(
                        c,
                        vrs.as_ptr(),
                        vrs.len(),
                        if null { ptr::null() } else { vals.as_ptr() },
                    )
                };
                let bad = bad
                    || null
                    || (which == Which::Etsmc && vals.iter().any(|&v| !(1..=4).contains(&v)));
                let vals: Vec<f64> = vals.iter().map(|&v| f64::from(v)).collect();
                self.post_parameter_set(i, "fmi2SetInteger", s, bad, &vrs, &vals);
            }
            50..=52 => {
                let (vrs, bad) = self.vrs(i, |v| v.ty == VarType::Boolean);
                let vals: Vec<i32> = vrs.iter().map(|_| self.base.rng.gen_range(-1..3)).collect();
                let s = unsafe { b.fmi2SetBoolean(c, vrs.as_ptr(), vrs.len(), vals.as_ptr()) };
                self.post(i, "fmi2SetBoolean", s, bad, |_| {});
            }
            53..=54 => {
                let (vrs, _) = self.vrs(i, |_| true);
                let strs = [c"x".as_ptr(); 20];
                let s = unsafe { b.fmi2SetString(c, vrs.as_ptr(), vrs.len(), strs.as_ptr()) };
                self.post(i, "fmi2SetString", s, !vrs.is_empty(), |_| {});
                let mut out = [ptr::null::<std::ffi::c_char>(); 20];
                let s = unsafe { b.fmi2GetString(c, vrs.as_ptr(), vrs.len(), out.as_mut_ptr()) };
                self.post(i, "fmi2GetString", s, !vrs.is_empty(), |_| {});
            }
            55..=62 => {
                let (vrs, bad) = self.vrs(i, |v| v.is_real());
                let null = self.base.rng.gen_bool(0.05) && !vrs.is_empty();
                let mut out = vec![0.0; vrs.len()];
                let s = unsafe {
                    b.fmi2GetReal(
                        c,
                        vrs.as_ptr(),
                        vrs.len(),
                        if null {
                            ptr::null_mut()
                        } else {
                            out.as_mut_ptr()
                        },
                    )
                };
                self.post_read(i, "fmi2GetReal", s, bad || null, &vrs);
                if s != OK && shadow == Shadow::Error && !bad && !null {
                    self.base.recorder.violation(format!(
                        "fmi2GetReal in the error state returned {}",
                        status_name(s)
                    ));
                }
            }
            63..=65 => {
                let (vrs, bad) = self.vrs(i, |v| v.is_integer_access());
                let mut out = vec![0; vrs.len()];
                let s = unsafe { b.fmi2GetInteger(c, vrs.as_ptr(), vrs.len(), out.as_mut_ptr()) };
                self.post_read(i, "fmi2GetInteger", s, bad, &vrs);
                let (vrs, bad) = self.vrs(i, |v| v.ty == VarType::Boolean);
                let mut out = vec![0; vrs.len()];
                let s = unsafe { b.fmi2GetBoolean(c, vrs.as_ptr(), vrs.len(), out.as_mut_ptr()) };
                self.post_read(i, "fmi2GetBoolean", s, bad, &vrs);
            }
            66..=68 => {
                let (vrs, _) = self.vrs(i, |v| v.is_real());
                let orders: Vec<i32> = vrs.iter().map(|_| self.base.rng.gen_range(0..3)).collect();
                let vals: Vec<f64> = vrs.iter().map(|_| real_value(&mut self.base.rng)).collect();
                let s = unsafe {
                    b.fmi2SetRealInputDerivatives(
                        c,
                        vrs.as_ptr(),
                        vrs.len(),
                        orders.as_ptr(),
                        vals.as_ptr(),
                    )
                };
                self.post(i, "fmi2SetRealInputDerivatives", s, false, |_| {});
                let mut out = vec![0.0; vrs.len()];
                let s = unsafe {
                    b.fmi2GetRealOutputDerivatives(
                        c,
                        vrs.as_ptr(),
                        vrs.len(),
                        orders.as_ptr(),
                        out.as_mut_ptr(),
                    )
                };
                self.post(i, "fmi2GetRealOutputDerivatives", s, false, |_| {});
            }
            69..=70 => {
                let s = unsafe { b.fmi2Terminate(c) };
                self.post(i, "fmi2Terminate", s, false, |t| {
                    t.shadow = Shadow::Terminated
                });
            }
            71..=73 => {
                let s = unsafe { b.fmi2Reset(c) };
                self.post(i, "fmi2Reset", s, false, Tracked::reset);
            }
            74..=75 => {
                let cats = [
                    c"logEvents".as_ptr(),
                    c"logAll".as_ptr(),
                    c"logStatusError".as_ptr(),
                    c"noSuchCategory".as_ptr(),
                ];
                let n = self.base.rng.gen_range(0..=3usize);
                let start = self.base.rng.gen_range(0..=(4 - n).min(3));
                let slice = &cats[start..start + n];
                let bad = slice.iter().any(|&p| p == cats[3]);
                let null = n > 0 && self.base.rng.gen_bool(0.1);
                // Never switch logStatusError off for good: on with prob. 0.8.
                let on = self.base.rng.gen_bool(0.8) as i32;
                let s = unsafe {
                    b.fmi2SetDebugLogging(c, on, n, if null { ptr::null() } else { slice.as_ptr() })
                };
                self.post(i, "fmi2SetDebugLogging", s, bad || null, |_| {});
            }
            76..=77 => {
                let s = unsafe { b.fmi2CancelStep(c) };
                self.post(i, "fmi2CancelStep", s, true, |_| {});
                let s = unsafe {
                    b.fmi2GetDirectionalDerivative(
                        c,
                        ptr::null(),
                        0,
                        ptr::null(),
                        0,
                        ptr::null(),
                        ptr::null_mut(),
                    )
                };
                self.post(i, "fmi2GetDirectionalDerivative", s, true, |_| {});
            }
            78..=79 => {
                let kind = self.base.rng.gen_range(0..5);
                let null = self.base.rng.gen_bool(0.1);
                let s = match self.base.rng.gen_range(0..5) {
                    0 => {
                        let mut v: fmi2Status = 0;
                        unsafe { b.fmi2GetStatus(c, kind, out_or_null(null, &mut v)) }
                    }
                    1 => {
                        let mut v = 0.0;
                        let s = unsafe { b.fmi2GetRealStatus(c, kind, out_or_null(null, &mut v)) };
                        if s == OK && !null && kind == fmi2StatusKind_fmi2LastSuccessfulTime {
                            let t = self.live[i].time;
                            if self.live[i].shadow == Shadow::StepComplete
                                && v.to_bits() != t.to_bits()
                            {
                                self.base.recorder.violation(format!(
                                    "fmi2LastSuccessfulTime = {v}, expected {t}"
                                ));
                            }
                        }
                        s
                    }
                    2 => {
                        let mut v = 0;
                        unsafe { b.fmi2GetIntegerStatus(c, kind, out_or_null(null, &mut v)) }
                    }
                    3 => {
                        let mut v = 0;
                        unsafe { b.fmi2GetBooleanStatus(c, kind, out_or_null(null, &mut v)) }
                    }
                    _ => {
                        let mut v = ptr::null();
                        unsafe { b.fmi2GetStringStatus(c, kind, out_or_null(null, &mut v)) }
                    }
                };
                self.post(i, "fmi2Get*Status", s, null, |_| {});
            }
            _ => self.op_state(i, c),
        }
    }

    fn op_step(&mut self, i: usize, c: fmi2Component) {
        let (time, stop) = (self.live[i].time, self.live[i].stop);
        let mut bad = false;
        let t = match self.base.rng.gen_range(0..12) {
            0 => time + 1.0,
            1 => time - 1e-3,
            2 => [f64::NAN, f64::INFINITY, -f64::INFINITY][self.base.rng.gen_range(0..3)],
            3 => time + 2.0 * f64::EPSILON * time.abs(), // within the few-ulps tolerance
            _ => time,
        };
        // Off by more than a few ulps (at |t| ~ 1e300, time +- 1e-3 is time itself).
        if !t.is_finite() || (t - time).abs() > 1e-9 * time.abs().max(1e-300) {
            bad = true;
        }
        let h = match self.base.rng.gen_range(0..16) {
            0 => {
                bad = true;
                0.0
            }
            1 => {
                bad = true;
                -1e-3
            }
            2 => {
                bad = true;
                [f64::NAN, f64::INFINITY, -0.0][self.base.rng.gen_range(0..3)]
            }
            3 => {
                let h = [1e300, 1e10, 5e-324, 1e-12][self.base.rng.gen_range(0..4)];
                if self.exclude_tiny_h && h == 5e-324 {
                    1e-300
                } else {
                    h
                }
            }
            4 => self.base.rng.gen_range(1e-5..0.1),
            _ => 1e-3,
        };
        if let Some(stop) = stop
            && t.is_finite()
            && h.is_finite()
            && (t + h) - stop > 1e-9 * (t + h).abs().max(stop.abs()).max(1.0)
        {
            bad = true;
        }
        self.step_call(i, c, t, h, bad);
    }

    fn op_set_real(&mut self, i: usize, c: fmi2Component) {
        let (vrs, mut bad) = self.vrs(i, |v| v.is_real());
        let md = self.live[i].inst.lib.md.clone();
        let mut vals = Vec::with_capacity(vrs.len());
        let shadow = self.live[i].shadow;
        for &vr in &vrs {
            let v = if self.base.rng.gen_bool(0.7) {
                // A plausible value: near the start value's size.
                self.base.rng.gen_range(-2.0..2.0)
            } else {
                real_value(&mut self.base.rng)
            };
            if let Some(var) = md.variables.iter().find(|x| x.vr == vr)
                && var.causality == Causality::Input
                && !v.is_finite()
            {
                bad = true;
            }
            vals.push(v);
        }
        // A tunable change is validated as a whole, after all its values are written: a
        // parameter is refused if the last value the call gives it is not finite (except an
        // actuator limit that is no limit: uMin = -inf, uMax = +inf).
        if shadow == Shadow::StepComplete {
            for (k, vr) in vrs.iter().enumerate() {
                let last = !vrs[k + 1..].contains(vr);
                if last
                    && !vals[k].is_finite()
                    && md.variables.iter().any(|v| {
                        v.vr == *vr
                            && v.causality == Causality::Parameter
                            && param_rules::non_finite_refused(&v.name, vals[k])
                    })
                {
                    bad = true;
                }
            }
        }
        let null = self.base.rng.gen_bool(0.05) && !vrs.is_empty();
        // After initialization a call that names a parameter is a tunable change: refused as
        // a whole, it must change nothing (the valid value references read as before).
        let known: Vec<u32> = vrs
            .iter()
            .copied()
            .filter(|vr| md.variables.iter().any(|v| v.vr == *vr && v.is_real()))
            .collect();
        let tuning = shadow == Shadow::StepComplete
            && vrs.iter().any(|vr| {
                md.variables
                    .iter()
                    .any(|v| v.vr == *vr && v.causality == Causality::Parameter)
            });
        let before = tuning.then(|| self.live[i].inst.read_real(&known).1);
        let s = unsafe {
            self.live[i].inst.lib.table.fmi2SetReal(
                c,
                vrs.as_ptr(),
                vrs.len(),
                if null { ptr::null() } else { vals.as_ptr() },
            )
        };
        if let Some(before) = before
            && s == ERROR
        {
            let (_, after) = self.live[i].inst.read_real(&known);
            if crate::bits(&before) != crate::bits(&after) {
                self.base.recorder.violation(format!(
                    "a refused tunable change of {vrs:?} changed values: {before:?} -> {after:?}"
                ));
            }
        }
        self.post_parameter_set(i, "fmi2SetReal", s, bad || null, &vrs, &vals);
    }

    fn op_state(&mut self, i: usize, c: fmi2Component) {
        let l = self.live[i].inst.lib.clone();
        let b = &l.table;
        let which = Which::of(&l);
        let k = self.base.rng.gen_range(0..12);
        match k {
            0 | 1 => {
                // fmi2GetFMUstate: new, or update an existing one (ours, foreign, freed), or NULL.
                let mode = self.base.rng.gen_range(0..10);
                let mut st: fmi2FMUstate = ptr::null_mut();
                let mut expect_error = false;
                let mut update: Option<usize> = None;
                if mode == 0 {
                    let s = unsafe { b.fmi2GetFMUstate(c, ptr::null_mut()) };
                    self.post(i, "fmi2GetFMUstate", s, true, |_| {});
                    return;
                } else if mode == 1 && !self.saved.is_empty() {
                    let j = self.base.rng.gen_range(0..self.saved.len());
                    st = self.saved[j].ptr;
                    if self.saved[j].which == which {
                        update = Some(j);
                    } else {
                        expect_error = true;
                    }
                } else if mode == 2 && !self.freed.is_empty() {
                    let (w, p) = self.freed[self.base.rng.gen_range(0..self.freed.len())];
                    if !self
                        .saved
                        .iter()
                        .any(|s| s.ptr as usize == p && s.which == which)
                        && !self.in_use_elsewhere.contains(&p)
                    {
                        st = p as fmi2FMUstate;
                        expect_error = true;
                        let _ = w;
                    }
                }
                let s = unsafe { b.fmi2GetFMUstate(c, &mut st) };
                let (sh, t, stop) = (self.live[i].shadow, self.live[i].time, self.live[i].stop);
                let params = self.live[i].params.clone();
                self.post(i, "fmi2GetFMUstate", s, expect_error, |_| {});
                if s == OK {
                    match update {
                        Some(j) => {
                            self.saved[j].shadow = sh;
                            self.saved[j].time = t;
                            self.saved[j].stop = stop;
                            self.saved[j].params = params;
                        }
                        None if !expect_error => {
                            if st.is_null() {
                                self.base.recorder.violation(
                                    "fmi2GetFMUstate returned OK and a NULL state".into(),
                                );
                            } else {
                                self.saved.push(Saved {
                                    which,
                                    ptr: st,
                                    shadow: sh,
                                    time: t,
                                    stop,
                                    params,
                                });
                            }
                        }
                        None => {}
                    }
                }
            }
            2 | 3 => {
                // fmi2SetFMUstate: ours (this or another instance), the other FMU's, freed, NULL.
                let mode = self.base.rng.gen_range(0..10);
                let (st, known): (fmi2FMUstate, Option<Saved>) = if mode == 0 {
                    (ptr::null_mut(), None)
                } else if mode == 1 && !self.freed.is_empty() {
                    let (_, p) = self.freed[self.base.rng.gen_range(0..self.freed.len())];
                    if self.saved.iter().any(|s| s.ptr as usize == p)
                        || self.in_use_elsewhere.contains(&p)
                    {
                        return;
                    }
                    (p as fmi2FMUstate, None)
                } else if !self.saved.is_empty() {
                    let j = self.base.rng.gen_range(0..self.saved.len());
                    let sv = self.saved[j].clone();
                    if sv.which == which {
                        (sv.ptr, Some(sv))
                    } else {
                        (sv.ptr, None)
                    }
                } else {
                    return;
                };
                let s = unsafe { b.fmi2SetFMUstate(c, st) };
                let expect_error = known.is_none();
                self.post(i, "fmi2SetFMUstate", s, expect_error, |t| {
                    if let Some(sv) = &known {
                        t.restore(sv);
                    }
                });
                // A state of unknown content (a mutated blob the FMU accepted) may hold
                // another interface's code, which fmi2SetFMUstate refuses.
                if known
                    .as_ref()
                    .is_some_and(|sv| sv.shadow != Shadow::Unknown)
                    && s != OK
                {
                    self.base.recorder.violation(format!(
                        "fmi2SetFMUstate with a live state of this FMU returned {}",
                        status_name(s)
                    ));
                }
            }
            4 => {
                // fmi2FreeFMUstate: ours, foreign, NULL pointer, pointer to NULL.
                let mode = self.base.rng.gen_range(0..8);
                if mode == 0 {
                    let s = unsafe { b.fmi2FreeFMUstate(c, ptr::null_mut()) };
                    self.post(i, "fmi2FreeFMUstate", s, false, |_| {});
                    return;
                }
                if mode == 1 {
                    let mut st: fmi2FMUstate = ptr::null_mut();
                    let s = unsafe { b.fmi2FreeFMUstate(c, &mut st) };
                    self.post(i, "fmi2FreeFMUstate", s, false, |_| {});
                    return;
                }
                if self.saved.is_empty() {
                    return;
                }
                let j = self.base.rng.gen_range(0..self.saved.len());
                let mut st = self.saved[j].ptr;
                let ours = self.saved[j].which == which;
                let s = unsafe { b.fmi2FreeFMUstate(c, &mut st) };
                self.post(i, "fmi2FreeFMUstate", s, !ours, |_| {});
                if s == OK && ours {
                    if !st.is_null() {
                        self.base
                            .recorder
                            .violation("fmi2FreeFMUstate did not set the state to NULL".into());
                    }
                    let sv = self.saved.swap_remove(j);
                    self.freed.push((sv.which, sv.ptr as usize));
                    if self.freed.len() > 64 {
                        self.freed.remove(0);
                    }
                } else if ours && self.live[i].shadow != Shadow::Unknown {
                    self.base.recorder.violation(format!(
                        "fmi2FreeFMUstate of a live state returned {}",
                        status_name(s)
                    ));
                }
            }
            5 | 6 => {
                // Serialize a saved state (sizes right or wrong, null buffers).
                if self.saved.is_empty() {
                    let s =
                        unsafe { b.fmi2SerializedFMUstateSize(c, ptr::null_mut(), &mut 0usize) };
                    self.post(i, "fmi2SerializedFMUstateSize", s, true, |_| {});
                    return;
                }
                let j = self.base.rng.gen_range(0..self.saved.len());
                let sv = self.saved[j].clone();
                let ours = sv.which == which;
                let null_size = self.base.rng.gen_bool(0.05);
                let mut size = 0usize;
                let s = unsafe {
                    b.fmi2SerializedFMUstateSize(c, sv.ptr, out_or_null(null_size, &mut size))
                };
                self.post(
                    i,
                    "fmi2SerializedFMUstateSize",
                    s,
                    !ours || null_size,
                    |_| {},
                );
                if s != OK {
                    return;
                }
                let (req, mut bad) = match self.base.rng.gen_range(0..10) {
                    0 => (size + 1, true),
                    1 => (size.saturating_sub(1), true),
                    _ => (size, false),
                };
                let null = self.base.rng.gen_bool(0.05);
                bad |= null;
                let mut buf = vec![0u8; req];
                let s = unsafe {
                    b.fmi2SerializeFMUstate(
                        c,
                        sv.ptr,
                        if null {
                            ptr::null_mut()
                        } else {
                            buf.as_mut_ptr() as *mut fmi2Byte
                        },
                        req,
                    )
                };
                self.post(i, "fmi2SerializeFMUstate", s, bad, |_| {});
                if s == OK && !bad {
                    self.blobs.push(Blob {
                        which,
                        bytes: buf,
                        shadow: sv.shadow,
                        time: sv.time,
                        stop: sv.stop,
                        params: sv.params,
                    });
                    if self.blobs.len() > 32 {
                        self.blobs.remove(0);
                    }
                }
            }
            _ => self.op_deserialize(i, c),
        }
        // Keep the number of saved states bounded (free the oldest through its own library).
        if self.saved.len() > 48 {
            let sv = self.saved.remove(0);
            if let Some(t) = self.live.iter().find(|t| t.inst.which() == sv.which) {
                let mut p = sv.ptr;
                let s = unsafe { t.inst.lib.table.fmi2FreeFMUstate(t.inst.c, &mut p) };
                if s == OK {
                    self.freed.push((sv.which, sv.ptr as usize));
                } else {
                    self.saved.insert(0, sv); // instance in a state that refuses: retry later
                }
            } else {
                self.saved.insert(0, sv);
            }
        }
    }

    fn op_deserialize(&mut self, i: usize, c: fmi2Component) {
        let l = self.live[i].inst.lib.clone();
        let which = Which::of(&l);
        let base = if self.blobs.is_empty() {
            None
        } else {
            Some(self.blobs[self.base.rng.gen_range(0..self.blobs.len())].clone())
        };
        // (bytes, must fail, restorable shadow when accepted)
        let (bytes, must_fail, known): (Vec<u8>, bool, Option<Blob>) =
            match (self.base.rng.gen_range(0..8), base) {
                (0, Some(bl)) if bl.which == which => (bl.bytes.clone(), false, Some(bl)),
                (0 | 1, Some(bl)) if bl.which != which => (bl.bytes, true, None), // foreign
                (1 | 2, Some(mut bl)) => {
                    // 1..3 bit flips: the CRC-32 catches all of them.
                    let flips = self.base.rng.gen_range(1..=3);
                    let mut positions = Vec::new();
                    while positions.len() < flips {
                        let p = self.base.rng.gen_range(0..bl.bytes.len() * 8);
                        if !positions.contains(&p) {
                            positions.push(p);
                        }
                    }
                    for p in positions {
                        bl.bytes[p / 8] ^= 1 << (p % 8);
                    }
                    (bl.bytes, flips == 1, None)
                }
                (3, Some(mut bl)) => {
                    let n = self.base.rng.gen_range(0..bl.bytes.len());
                    bl.bytes.truncate(n);
                    (bl.bytes, true, None)
                }
                (4, Some(mut bl)) => {
                    let extra = self.base.rng.gen_range(1..9);
                    bl.bytes
                        .extend((0..extra).map(|_| self.base.rng.r#gen::<u8>()));
                    (bl.bytes, true, None)
                }
                (5, Some(mut bl)) => {
                    // Payload changed with a recomputed CRC: may be accepted; must not crash.
                    let guid_len =
                        u32::from_le_bytes(bl.bytes[12..16].try_into().unwrap()) as usize;
                    let start = 24 + guid_len;
                    let end = bl.bytes.len() - 4;
                    if end > start {
                        for _ in 0..self.base.rng.gen_range(1..4) {
                            let p = self.base.rng.gen_range(start..end);
                            bl.bytes[p] = match self.base.rng.gen_range(0..4) {
                                0 => 0xff,
                                1 => 0x7f,
                                2 => 0,
                                _ => self.base.rng.r#gen(),
                            };
                        }
                        let crc = crc32fast::hash(&bl.bytes[..end]);
                        bl.bytes[end..].copy_from_slice(&crc.to_le_bytes());
                    }
                    (bl.bytes, false, None)
                }
                _ => {
                    let n = self.base.rng.gen_range(0..300);
                    let mut v: Vec<u8> = (0..n).map(|_| self.base.rng.r#gen()).collect();
                    if self.base.rng.gen_bool(0.5) && v.len() >= 8 {
                        v[..8].copy_from_slice(b"FMI2STAT");
                    }
                    (v, true, None)
                }
            };
        let null_bytes = !bytes.is_empty() && self.base.rng.gen_bool(0.03);
        let null_out = self.base.rng.gen_bool(0.03);
        let mut st: fmi2FMUstate = ptr::null_mut();
        let s = unsafe {
            l.table.fmi2DeSerializeFMUstate(
                c,
                if null_bytes {
                    ptr::null()
                } else {
                    bytes.as_ptr() as *const fmi2Byte
                },
                bytes.len(),
                out_or_null(null_out, &mut st),
            )
        };
        let expect_error = must_fail || null_bytes || null_out;
        self.post(i, "fmi2DeSerializeFMUstate", s, expect_error, |_| {});
        if s == OK && !null_out {
            if st.is_null() {
                self.base
                    .recorder
                    .violation("fmi2DeSerializeFMUstate returned OK and a NULL state".into());
                return;
            }
            let (shadow, time, stop, params) = match &known {
                Some(bl) => (bl.shadow, bl.time, bl.stop, bl.params.clone()),
                None => (Shadow::Unknown, f64::NAN, None, None),
            };
            self.saved.push(Saved {
                which,
                ptr: st,
                shadow,
                time,
                stop,
                params,
            });
        }
        if known.is_some() && s != OK && !null_bytes && !null_out {
            self.base.recorder.violation(format!(
                "fmi2DeSerializeFMUstate of an intact blob returned {}",
                status_name(s)
            ));
        }
    }

    /// The next call of a valid protocol for the instance's state (recovery from errors
    /// by fmi2Reset or fmi2SetFMUstate), so that sequences reach deep states.
    fn guided_call(&mut self, i: usize) {
        let l = self.live[i].inst.lib.clone();
        let c = self.live[i].inst.c;
        let b = &l.table;
        let which = Which::of(&l);
        let md = &l.md;
        let inputs: Vec<u32> = md
            .filter(|v| v.causality == Causality::Input && v.is_real())
            .iter()
            .map(|v| v.vr)
            .collect();
        let set_inputs = |h: &mut Harness, i: usize| {
            let vals: Vec<f64> = inputs
                .iter()
                .map(|_| h.base.rng.gen_range(-1.0..1.0))
                .collect();
            let s = unsafe { b.fmi2SetReal(c, inputs.as_ptr(), inputs.len(), vals.as_ptr()) };
            h.post(i, "fmi2SetReal", s, false, |_| {});
            if s != OK && h.live[i].shadow != Shadow::Unknown {
                let m = h.live[i].inst.last_message();
                h.base.recorder.violation(format!(
                    "fmi2SetReal of finite inputs returned {} [{m}]",
                    status_name(s)
                ));
            }
        };
        match self.live[i].shadow {
            // Rare: a discarded step costs the whole work budget (tens of ms).
            Shadow::Instantiated if which == Which::Etsmc && self.base.rng.gen_bool(0.002) => {
                self.discard_probe(i);
            }
            Shadow::Instantiated => {
                if self.base.rng.gen_bool(0.5) {
                    let stop = if self.base.rng.gen_bool(0.3) {
                        Some(0.5)
                    } else {
                        None
                    };
                    let s = unsafe {
                        b.fmi2SetupExperiment(
                            c,
                            0,
                            0.0,
                            0.0,
                            stop.is_some() as i32,
                            stop.unwrap_or(0.0),
                        )
                    };
                    self.post(i, "fmi2SetupExperiment", s, false, |t| {
                        t.time = 0.0;
                        t.stop = stop;
                    });
                } else {
                    let s = unsafe { b.fmi2EnterInitializationMode(c) };
                    self.post(i, "fmi2EnterInitializationMode", s, false, |t| {
                        t.shadow = Shadow::Init
                    });
                }
            }
            Shadow::Init => {
                if which == Which::Etsmc && self.base.rng.gen_bool(0.3) {
                    let m = self.base.rng.gen_range(1..=4);
                    let vr = crate::vr(md, "trigger");
                    let s = unsafe { b.fmi2SetInteger(c, &vr, 1, &m) };
                    self.post_parameter_set(i, "fmi2SetInteger", s, false, &[vr], &[f64::from(m)]);
                } else if self.base.rng.gen_bool(0.4) {
                    set_inputs(self, i);
                } else {
                    self.exit_init(i, c);
                }
            }
            Shadow::StepComplete => {
                let steps = self.base.rng.gen_range(1..20);
                for _ in 0..steps {
                    if self.live[i].shadow != Shadow::StepComplete {
                        break;
                    }
                    let (t, stop) = (self.live[i].time, self.live[i].stop);
                    let h = if self.base.rng.gen_bool(0.8) {
                        1e-3
                    } else {
                        self.base.rng.gen_range(1e-4..2e-2)
                    };
                    if stop.is_some_and(|s| t + h > s) {
                        let s = unsafe { b.fmi2Terminate(c) };
                        self.post(i, "fmi2Terminate", s, false, |t| {
                            t.shadow = Shadow::Terminated
                        });
                        break;
                    }
                    set_inputs(self, i);
                    self.step_call(i, c, t, h, false);
                }
                if self.base.rng.gen_bool(0.2) {
                    self.op_state(i, c);
                }
                if self.base.rng.gen_bool(0.15) && self.live[i].shadow == Shadow::StepComplete {
                    self.tune(i, c);
                }
            }
            // Error, unknown, terminated, step failed (the Model Exchange states never occur).
            _ => {
                let own: Vec<Saved> = self
                    .saved
                    .iter()
                    .filter(|s| s.which == which && s.shadow != Shadow::Unknown)
                    .cloned()
                    .collect();
                if !own.is_empty() && self.base.rng.gen_bool(0.5) {
                    let sv = own[self.base.rng.gen_range(0..own.len())].clone();
                    let s = unsafe { b.fmi2SetFMUstate(c, sv.ptr) };
                    self.post(i, "fmi2SetFMUstate", s, false, |t| t.restore(&sv));
                    if s != OK {
                        self.base.recorder.violation(format!(
                            "recovery by fmi2SetFMUstate returned {}",
                            status_name(s)
                        ));
                    }
                } else {
                    let s = unsafe { b.fmi2Reset(c) };
                    self.post(i, "fmi2Reset", s, false, Tracked::reset);
                    if s != OK {
                        self.base.recorder.violation(format!(
                            "recovery by fmi2Reset returned {}",
                            status_name(s)
                        ));
                    }
                }
            }
        }
    }

    /// A change of one tunable Real parameter at step complete: a value near its own, or
    /// one that may break a rule (0, negative, huge, non-finite).
    fn tune(&mut self, i: usize, c: fmi2Component) {
        let l = self.live[i].inst.lib.clone();
        let tunable = l.md.filter(|v| {
            v.is_real()
                && v.causality == Causality::Parameter
                && v.variability == Variability::Tunable
        });
        let var = tunable[self.base.rng.gen_range(0..tunable.len())];
        let held = self.live[i].params.as_ref().map_or(1.0, |p| p[&var.name]);
        let value = match self.base.rng.gen_range(0..8) {
            0 => 0.0,
            1 => -held,
            2 => real_value(&mut self.base.rng),
            _ => held * self.base.rng.gen_range(0.5..2.0),
        };
        let s = unsafe { l.table.fmi2SetReal(c, &var.vr, 1, &value) };
        self.post_parameter_set(i, "fmi2SetReal", s, false, &[var.vr], &[value]);
    }

    /// Drives a controller into a step over the work budget (a case of the adversarial
    /// search `worst_step`): the step must return fmi2Discard, leave the instance at the
    /// step's start (fmi2LastSuccessfulTime) and refuse another step; what follows is random.
    fn discard_probe(&mut self, i: usize) {
        let inst = &self.live[i].inst;
        let (b, c) = (&inst.lib.table, inst.c);
        let md = inst.lib.md.clone();
        // From the start values: earlier random sets would change the case.
        let mut ok = unsafe { b.fmi2Reset(c) } == OK
            && unsafe { b.fmi2SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0) } == OK
            && unsafe { b.fmi2EnterInitializationMode(c) } == OK;
        for (name, v) in [
            ("epsilon", 1e-9),
            ("rho", 1e3),
            ("estimatorTolerance", 1e-6),
            ("B[2]", 1.0),
        ] {
            ok &= unsafe { b.fmi2SetReal(c, &crate::vr(&md, name), 1, &v) } == OK;
        }
        ok &= unsafe { b.fmi2SetInteger(c, &crate::vr(&md, "trigger"), 1, &2) } == OK;
        let vrs = [
            crate::vr(&md, "x[1]"),
            crate::vr(&md, "x[2]"),
            crate::vr(&md, "y"),
        ];
        let x = [0.34211509281380525, -0.03006669364019348];
        let y0 = 0.8 * x[0] + 1.5 * x[1];
        ok &= unsafe { b.fmi2SetReal(c, vrs.as_ptr(), 3, [x[0], x[1], y0].as_ptr()) } == OK;
        ok &= unsafe { b.fmi2ExitInitializationMode(c) } == OK;
        ok &= unsafe { b.fmi2SetReal(c, &vrs[2], 1, &(y0 + 7.739741704426706e-6)) } == OK;
        let der = [5.006193671132478, 0.002186996253537033, 1.09454478413082e-3];
        ok &= unsafe {
            b.fmi2SetRealInputDerivatives(c, vrs.as_ptr(), 3, [1, 1, 1].as_ptr(), der.as_ptr())
        } == OK;
        self.base.recorder.report.calls += 13;
        if !ok {
            self.base
                .recorder
                .violation("discard probe: the setup was refused".into());
            self.live[i].shadow = Shadow::Unknown;
            self.live[i].params = None;
            return;
        }
        let mut params = start_values(Which::Etsmc);
        for (name, v) in [
            ("epsilon", 1e-9),
            ("rho", 1e3),
            ("estimatorTolerance", 1e-6),
            ("B[2]", 1.0),
            ("trigger", 2.0),
        ] {
            params.insert(name.into(), v);
        }
        self.live[i].shadow = Shadow::StepComplete;
        self.live[i].time = 0.0;
        self.live[i].stop = None;
        self.live[i].params = Some(params);
        self.step_call(i, c, 0.0, 4.496598806216698e-4, false);
        if self.live[i].shadow != Shadow::StepFailed {
            self.base
                .recorder
                .violation("discard probe: the step over budget did not return Discard".into());
            return;
        }
        let mut t = f64::NAN;
        let s = unsafe {
            self.live[i].inst.lib.table.fmi2GetRealStatus(
                c,
                fmi2StatusKind_fmi2LastSuccessfulTime,
                &mut t,
            )
        };
        self.post(i, "fmi2Get*Status", s, false, |_| {});
        if s != OK || t != 0.0 {
            self.base.recorder.violation(format!(
                "discard probe: fmi2LastSuccessfulTime returned {} with {t}",
                status_name(s)
            ));
        }
    }

    /// Frees the instances that returned fmi2Fatal (freeing is all that is left to them).
    pub(crate) fn drop_dead(&mut self) {
        self.live.retain(|t| !t.dead);
    }
}

impl Pool for Harness {
    fn base(&mut self) -> &mut Scaffold {
        &mut self.base
    }
    fn release(&mut self) {
        for sv in std::mem::take(&mut self.saved) {
            let mut p = sv.ptr;
            let freed = self.live.iter().any(|t| {
                t.inst.which() == sv.which
                    && unsafe { t.inst.lib.table.fmi2FreeFMUstate(t.inst.c, &mut p) } == OK
            });
            if !freed {
                // No live instance of that FMU in a state that allows it: a fresh one.
                let tmp = Inst::instantiate_with(
                    sv.which,
                    InstanceOptions {
                        keep_messages: false,
                        ..Default::default()
                    },
                )
                .unwrap();
                unsafe { tmp.lib.table.fmi2FreeFMUstate(tmp.c, &mut p) };
            }
        }
    }
    fn live(&self) -> usize {
        self.live.len()
    }
    fn full(&self) -> bool {
        self.live.len() >= MAX_LIVE
    }
    fn create(&mut self) {
        let which = self.which();
        let l = lib(which);
        let mut bad = false;
        let guid;
        let mut fmu_type = fmi2Type_fmi2CoSimulation;
        let name = format!(
            "abuse-{}-{}",
            which.identifier(),
            self.base.recorder.report.instances_created
        );
        match self.base.rng.gen_range(0..10) {
            0 => {
                guid = "{00000000-bad-guid}".to_string();
                bad = true;
            }
            1 => {
                guid = lib(which.other()).md.guid.clone();
                bad = true;
            }
            2 => {
                guid = l.md.guid.clone();
                // Neither fmi2ModelExchange nor fmi2CoSimulation.
                fmu_type = if self.base.rng.gen_bool(0.5) { 2 } else { 7 };
                bad = true;
            }
            _ => guid = l.md.guid.clone(),
        }
        let logging_on = self.base.rng.gen_bool(0.3);
        let r = Inst::instantiate_with(
            which,
            InstanceOptions {
                name: &name,
                token: Some(&guid),
                interface: fmu_type,
                logging_on,
                keep_messages: true,
                ..Default::default()
            },
        );
        match r {
            Ok(inst) => {
                if bad {
                    self.base.recorder.violation(format!("fmi2Instantiate with a bad GUID/fmuType returned an instance ({guid}, {fmu_type})"));
                }
                self.live.push(Tracked {
                    dead: false,
                    inst,
                    shadow: Shadow::Instantiated,
                    time: 0.0,
                    stop: None,
                    params: Some(start_values(which)),
                });
                self.base
                    .recorder
                    .instantiated("fmi2Instantiate", "non-NULL", self.live.len());
            }
            Err(_) => {
                self.base.recorder.tally("fmi2Instantiate", "NULL");
                if !bad {
                    self.base
                        .recorder
                        .violation("fmi2Instantiate with the right GUID returned NULL".into());
                }
            }
        }
    }
    fn free(&mut self, i: usize) {
        let t = self.live.swap_remove(i);
        if self.freed_components.len() < 64 {
            self.freed_components
                .push((t.inst.which(), t.inst.c as usize));
        }
        self.base.recorder.report.messages_logged += t.inst.log.count();
        self.base.recorder.tally("fmi2FreeInstance", "void");
        drop(t); // fmi2FreeInstance
    }
    fn guided(&mut self, i: usize) {
        self.guided_call(i);
        self.drop_dead();
    }
    fn op(&mut self, i: usize) {
        self.random_call(i);
        self.drop_dead();
    }
    fn guided_share(&self) -> f64 {
        0.6
    }
    /// Invariants after a sequence, on every live instance.
    fn check(&mut self) {
        for i in 0..self.live.len() {
            let l = self.live[i].inst.lib.clone();
            let c = self.live[i].inst.c;
            let md = &l.md;
            let out_vr = md.filter(|v| v.causality == Causality::Output && v.is_real())[0].vr;
            let in_vr = md.filter(|v| v.causality == Causality::Input && v.is_real())[0].vr;
            match self.live[i].shadow {
                Shadow::Error => {
                    let t = self.live[i].time;
                    let s = unsafe { l.table.fmi2DoStep(c, t, 1e-3, 0) };
                    self.base.recorder.expect(
                        "check: DoStep in error state",
                        s,
                        ERROR,
                        "DoStep in the error state",
                    );
                    let s = unsafe { l.table.fmi2SetReal(c, &in_vr, 1, &0.25) };
                    self.base.recorder.expect(
                        "check: SetReal in error state",
                        s,
                        ERROR,
                        "SetReal in the error state",
                    );
                    let mut v = 0.0;
                    let s = unsafe { l.table.fmi2GetReal(c, &out_vr, 1, &mut v) };
                    self.base.recorder.expect(
                        "check: GetReal in error state",
                        s,
                        OK,
                        "GetReal in the error state",
                    );
                }
                Shadow::StepFailed => {
                    // Standing at the failed step's start; no further step until restored.
                    let mut t = f64::NAN;
                    let s = unsafe {
                        l.table
                            .fmi2GetRealStatus(c, fmi2StatusKind_fmi2LastSuccessfulTime, &mut t)
                    };
                    self.base
                        .recorder
                        .rec("check: LastSuccessfulTime in step failed", s);
                    if s != OK || t.to_bits() != self.live[i].time.to_bits() {
                        self.base.recorder.violation(format!(
                            "LastSuccessfulTime in step failed: {} {t}, expected {}",
                            status_name(s),
                            self.live[i].time
                        ));
                    }
                    let s = unsafe { l.table.fmi2DoStep(c, t, 1e-3, 0) };
                    self.base.recorder.expect(
                        "check: DoStep in step failed",
                        s,
                        ERROR,
                        "DoStep in the step-failed state",
                    );
                    self.live[i].shadow = Shadow::Error;
                }
                Shadow::StepComplete => {
                    // Determinism: save, step, restore, step again: bit-identical outputs.
                    let t = self.live[i].time;
                    let stop = self.live[i].stop;
                    if stop.is_some_and(|s| t + 1e-3 > s) || !t.is_finite() {
                        continue;
                    }
                    let mut st: fmi2FMUstate = ptr::null_mut();
                    if unsafe { l.table.fmi2GetFMUstate(c, &mut st) } != OK {
                        self.base
                            .recorder
                            .violation("GetFMUstate in step complete failed".into());
                        continue;
                    }
                    let outs: Vec<u32> = md
                        .filter(|v| v.causality == Causality::Output && v.is_real())
                        .iter()
                        .map(|v| v.vr)
                        .collect();
                    let mut runs = Vec::new();
                    for _ in 0..2 {
                        let s1 = unsafe { l.table.fmi2SetReal(c, &in_vr, 1, &0.125) };
                        let s2 = unsafe { l.table.fmi2DoStep(c, t, 1e-3, 0) };
                        let mut v = vec![0.0; outs.len()];
                        let s3 = unsafe {
                            l.table
                                .fmi2GetReal(c, outs.as_ptr(), outs.len(), v.as_mut_ptr())
                        };
                        runs.push((s1, s2, s3, crate::bits(&v)));
                        let s = unsafe { l.table.fmi2SetFMUstate(c, st) };
                        self.base
                            .recorder
                            .rec("check: SetFMUstate (determinism)", s);
                    }
                    if runs[0] != runs[1] {
                        self.base.recorder.violation(format!(
                            "re-running a step from a saved state differs: {:?} vs {:?}",
                            runs[0].1, runs[1].1
                        ));
                    }
                    let s = unsafe { l.table.fmi2FreeFMUstate(c, &mut st) };
                    self.base.recorder.rec("check: FreeFMUstate", s);
                    if s != OK {
                        // still live: track it so that its address is never taken for a freed one
                        self.saved.push(Saved {
                            which: Which::of(&l),
                            ptr: st,
                            shadow: Shadow::Unknown,
                            time: f64::NAN,
                            stop: None,
                            params: None,
                        });
                    }
                }
                _ => {}
            }
        }
    }
}

/// Runs `sequences` sequences from `seed`.
pub fn run(seed: u64, sequences: u64) -> Report {
    run_with(seed, sequences, false)
}

pub fn run_with(seed: u64, sequences: u64, exclude_tiny_h: bool) -> Report {
    let mut h = Harness::new(seed);
    h.exclude_tiny_h = exclude_tiny_h;
    harness::run(h, sequences)
}
