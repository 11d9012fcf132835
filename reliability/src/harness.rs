//! What the abuse harnesses (`abuse`, `abuse_me`, `abuse_mixed`) share: the report, the
//! recorder of statuses and violations, the random order of creating, freeing and calling
//! instances, the random argument values, and the start values of the parameters.

use std::collections::{BTreeMap, HashMap};
use std::sync::{Mutex, OnceLock};

use rand::Rng;
use rand::SeedableRng;
use rand::rngs::StdRng;

use crate::fmi2::*;
use crate::param_rules::Values;
use crate::shadow::{Rule, Shadow};
use crate::{Inst, Which};
use fmu_host::fmi2::instance::InstanceOptions;
use fmu_host::fmi2::model_description::Causality;
use fmu_host::status::{ERROR, FATAL, OK, WARNING, status_name};

/// What a harness found.
#[derive(Default, Debug)]
pub struct Report {
    pub sequences: u64,
    pub calls: u64,
    pub instances_created: u64,
    pub max_live_instances: usize,
    /// function -> status name -> count
    pub histogram: BTreeMap<&'static str, BTreeMap<&'static str, u64>>,
    pub violations: Vec<String>,
    pub violation_count: u64,
    pub fatal: u64,
    /// fmi2DoStep calls that returned fmi2Discard (step failed, instance intact).
    pub discarded_steps: u64,
    /// Calls made with a freed or double-freed component (all must return fmi2Error).
    pub freed_component_calls: u64,
    /// Judged calls with an invalid argument, e.g. an unknown value reference (all must
    /// return fmi2Error).
    pub invalid_argument_calls: u64,
    pub messages_logged: u64,
}

impl Report {
    pub fn print(&self) {
        println!("sequences: {}", self.sequences);
        println!("calls: {}", self.calls);
        println!(
            "instances created: {}, max live at once: {}",
            self.instances_created, self.max_live_instances
        );
        println!("messages logged: {}", self.messages_logged);
        println!("status histogram per function:");
        for (f, h) in &self.histogram {
            let cells: Vec<String> = h.iter().map(|(s, n)| format!("{s}={n}")).collect();
            println!("  {f:<40} {}", cells.join(" "));
        }
        println!("invariant violations: {}", self.violation_count);
        for v in &self.violations {
            println!("  VIOLATION: {v}");
        }
        println!("fatal (caught panics): {}", self.fatal);
        println!(
            "discarded steps (step failed, then recovered or freed): {}",
            self.discarded_steps
        );
        println!(
            "calls on freed or double-freed components: {}",
            self.freed_component_calls
        );
        println!(
            "calls with an invalid argument (e.g. an unknown value reference): {}",
            self.invalid_argument_calls
        );
        println!("crashes: 0");
    }

    /// Adds `other` (a part of the same run) to this report.
    pub fn absorb(&mut self, other: Report) {
        self.calls += other.calls;
        self.instances_created += other.instances_created;
        for (f, h) in other.histogram {
            let mine = self.histogram.entry(f).or_default();
            for (s, n) in h {
                *mine.entry(s).or_default() += n;
            }
        }
        let room = 40usize.saturating_sub(self.violations.len());
        self.violations
            .extend(other.violations.into_iter().take(room));
        self.violation_count += other.violation_count;
        self.fatal += other.fatal;
        self.discarded_steps += other.discarded_steps;
        self.invalid_argument_calls += other.invalid_argument_calls;
        self.freed_component_calls += other.freed_component_calls;
        self.messages_logged += other.messages_logged;
    }

    /// No violation and no caught panic.
    pub fn clean(&self) -> bool {
        self.violation_count == 0 && self.fatal == 0
    }
}

/// Counts calls and statuses, and records violations with the sequence they happened in.
pub struct Recorder {
    pub report: Report,
    /// The current sequence (1-based), for the violation messages.
    pub seq: u64,
    /// Which harness, in the violation messages.
    label: &'static str,
}

impl Recorder {
    pub fn new(label: &'static str) -> Recorder {
        Recorder {
            report: Report::default(),
            seq: 0,
            label,
        }
    }

    pub fn violation(&mut self, msg: String) {
        self.report.violation_count += 1;
        if self.report.violations.len() < 40 {
            self.report
                .violations
                .push(format!("{} seq {}: {msg}", self.label, self.seq));
        }
    }

    /// Records a status; checks that it is neither fmi2Fatal (a caught panic) nor invalid.
    pub fn rec(&mut self, f: &'static str, s: fmi2Status) -> fmi2Status {
        self.tally(f, status_name(s));
        if s == FATAL {
            self.report.fatal += 1;
            self.violation(format!("{f} returned fmi2Fatal (a caught panic)"));
        } else if s > FATAL {
            self.violation(format!("{f} returned status {s}"));
        }
        s
    }

    /// Records a status that must be `expected`; any other is a violation "`what` returned
    /// (the status)".
    pub fn expect(&mut self, f: &'static str, s: fmi2Status, expected: fmi2Status, what: &str) {
        self.rec(f, s);
        if s != expected {
            self.violation(format!("{what} returned {}", status_name(s)));
        }
    }

    /// Counts an instantiation `call` that returned an instance (`outcome` in the
    /// histogram), after which `live` instances are live.
    pub fn instantiated(&mut self, call: &'static str, outcome: &'static str, live: usize) {
        self.tally(call, outcome);
        self.report.instances_created += 1;
        self.live_at_once(live);
    }

    /// `live` instances are live at once.
    pub fn live_at_once(&mut self, live: usize) {
        self.report.max_live_instances = self.report.max_live_instances.max(live);
    }

    /// Counts a call whose outcome is not a status (fmi2Instantiate, fmi2FreeInstance).
    pub fn tally(&mut self, f: &'static str, outcome: &'static str) {
        self.report.calls += 1;
        self.mark(f, outcome);
    }

    /// Counts, in the histogram only, a kind of call already recorded under its own name.
    pub fn mark(&mut self, what: &'static str, outcome: &'static str) {
        *self
            .report
            .histogram
            .entry(what)
            .or_default()
            .entry(outcome)
            .or_default() += 1;
    }

    /// Checks a recorded status against the state table's `rule` and the arguments: a
    /// forbidden call is an fmi2Error (whose message, when `text` is given, names the call
    /// and the state), an invalid argument is an fmi2Error, and with `exact` a valid call
    /// in an allowed state succeeds.
    pub fn judge(&mut self, j: Judged) {
        let Judged {
            f,
            s,
            rule,
            bad,
            exact,
            state,
            text,
        } = j;
        if bad {
            self.report.invalid_argument_calls += 1;
        }
        match rule {
            Rule::Forbidden if s != ERROR => self.violation(format!(
                "{f} in {} returned {} (must be Error)",
                state.name(),
                status_name(s)
            )),
            Rule::Forbidden => {
                if let Some(text) = text
                    && state != Shadow::Error
                    && !names_call_and_state(text, f, state)
                {
                    self.violation(format!(
                        "{f} refused in {} without naming the call and the state: {text}",
                        state.name()
                    ));
                }
            }
            _ if bad && s != ERROR && state != Shadow::Unknown => self.violation(format!(
                "{f} with an invalid argument in {} returned {}",
                state.name(),
                status_name(s)
            )),
            Rule::Allowed if exact && !bad && s != OK && s != WARNING => self.violation(format!(
                "{f} with valid arguments in {} returned {}: {}",
                state.name(),
                status_name(s),
                text.unwrap_or("")
            )),
            _ => {}
        }
    }
}

/// A call to check with [`Recorder::judge`].
pub struct Judged<'a> {
    pub f: &'static str,
    pub s: fmi2Status,
    pub rule: Rule,
    /// An argument is invalid: the call must return fmi2Error.
    pub bad: bool,
    /// The harness knows everything the outcome depends on: a valid call must succeed.
    pub exact: bool,
    pub state: Shadow,
    /// The messages the call logged, when they are checked.
    pub text: Option<&'a str>,
}

/// Does a refusal's message name the call and the state (semantics section 9)?
/// fmi2CancelStep is the exception: the FMU refuses it in every state without looking the
/// state up (no step is ever in progress), and its message names the call and that reason.
pub fn names_call_and_state(text: &str, f: &str, state: Shadow) -> bool {
    if f == "fmi2CancelStep" {
        return text.contains("fmi2CancelStep: no step is in progress");
    }
    text.contains(f) && text.contains(&format!("state {}", state.name()))
}

/// What every harness runs on: its random generator and its recorder.
pub struct Scaffold {
    pub rng: StdRng,
    pub recorder: Recorder,
}

impl Scaffold {
    /// Seeded; `label` names the harness in the violation messages.
    pub fn new(seed: u64, label: &'static str) -> Self {
        Self {
            rng: StdRng::seed_from_u64(seed),
            recorder: Recorder::new(label),
        }
    }
}

/// A pool of instances that a random sequence creates, frees and calls.
pub trait Pool {
    fn base(&mut self) -> &mut Scaffold;
    /// How many instances are live.
    fn live(&self) -> usize;
    /// No room for another instance: `create` is not called.
    fn full(&self) -> bool {
        false
    }
    fn create(&mut self);
    fn free(&mut self, i: usize);
    /// Frees every live instance.
    fn free_all(&mut self) {
        while self.live() > 0 {
            self.free(0);
        }
    }
    /// The next call of a valid protocol for instance `i`, so that sequences reach deep states.
    fn guided(&mut self, i: usize);
    /// One random call, with random (often invalid) arguments, on instance `i`.
    fn op(&mut self, i: usize);
    /// The share of guided calls among the calls on instances.
    fn guided_share(&self) -> f64;
    /// Invariants checked after each sequence.
    fn check(&mut self) {}
    /// Frees what the harness keeps besides its instances (saved FMU states).
    fn release(&mut self) {}
    /// Frees what is left and returns the report.
    fn finish(mut self) -> Report
    where
        Self: Sized,
    {
        self.release();
        self.free_all();
        std::mem::take(&mut self.base().recorder.report)
    }
}

/// `sequences` random sequences on `pool`, then its report.
pub fn run<P: Pool>(mut pool: P, sequences: u64) -> Report {
    for _ in 0..sequences {
        sequence(&mut pool);
    }
    pool.finish()
}

/// One random action: create (4 %), free (3 %), else a guided or a random call.
pub fn action<P: Pool>(p: &mut P) {
    let r = p.base().rng.gen_range(0..100);
    if p.live() == 0 || r < 4 {
        if !p.full() {
            p.create();
        }
    } else if r < 7 {
        let n = p.live();
        let i = p.base().rng.gen_range(0..n);
        p.free(i);
    } else {
        let n = p.live();
        let i = p.base().rng.gen_range(0..n);
        let share = p.guided_share();
        if p.base().rng.gen_bool(share) {
            p.guided(i);
        } else {
            p.op(i);
        }
    }
}

/// One sequence: a burst of 10 to 59 actions, then the invariant checks.
pub fn sequence<P: Pool>(p: &mut P) {
    p.base().recorder.seq += 1;
    let n = p.base().rng.gen_range(10..60);
    for _ in 0..n {
        action(p);
    }
    p.check();
    p.base().recorder.report.sequences += 1;
}

/// The output argument `v`, or NULL for a call that is to be given none.
pub fn out_or_null<T>(null: bool, v: &mut T) -> *mut T {
    if null { std::ptr::null_mut() } else { v }
}

/// A Real argument: mostly plain, often NaN, infinite, huge, subnormal or a signed zero.
pub fn real_value(rng: &mut StdRng) -> f64 {
    match rng.gen_range(0..20) {
        0 => f64::NAN,
        1 => f64::INFINITY,
        2 => f64::NEG_INFINITY,
        3 => f64::MAX,
        4 => -f64::MAX,
        5 => 1e300,
        6 => 5e-324,
        7 => -0.0,
        8 => 0.0,
        9 => 1e-300,
        10 => -1.0,
        _ => rng.gen_range(-5.0..5.0),
    }
}

/// The start values of `which`'s Real and Integer parameters, read once per process from a
/// fresh instance in initialization mode (parameters are not calculated: the reads cannot
/// fail).
pub fn start_values(which: Which) -> Values {
    static STARTS: OnceLock<Mutex<HashMap<Which, Values>>> = OnceLock::new();
    let starts = STARTS.get_or_init(Default::default);
    if let Some(v) = starts.lock().unwrap().get(&which) {
        return v.clone();
    }
    let tmp = Inst::instantiate_with(
        which,
        InstanceOptions {
            keep_messages: false,
            ..Default::default()
        },
    )
    .expect("instantiate");
    let mut ok =
        tmp.setup_experiment(0.0, None, None) == OK && tmp.enter_initialization_mode() == OK;
    let mut v = Values::new();
    for var in tmp
        .lib
        .md
        .variables
        .iter()
        .filter(|v| v.causality == Causality::Parameter)
    {
        let x = if var.is_real() {
            let (s, x) = tmp.read_real(&[var.vr]);
            ok &= s == OK;
            x[0]
        } else if var.is_integer_access() {
            let (s, x) = tmp.read_integer(&[var.vr]);
            ok &= s == OK;
            f64::from(x[0])
        } else {
            continue;
        };
        v.insert(var.name.clone(), x);
    }
    assert!(ok, "reading the start values of {which:?}");
    starts.lock().unwrap().insert(which, v.clone());
    v
}
