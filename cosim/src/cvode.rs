//! SUNDIALS CVODE (BDF, Newton iteration with the dense direct linear solver and its
//! difference-quotient Jacobian, root finding) through `sundials-sys`, one accepted step at a
//! time towards a stop time, with its dense output and restarts: what the Model Exchange
//! runner needs, in the configuration of `etsmc_tools.me_solvers.Cvode` (the fmpy reference).
//!
//! The right-hand side and the root functions are an [`OdeSystem`] handed to each call that
//! may evaluate them; an error there stops CVODE (the callback returns -1) and is returned by
//! that call with its message. CVODE's own messages are kept, not printed.

use std::ffi::{CStr, c_char, c_int, c_long, c_void};
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::ptr;

use sundials_sys::{
    CV_BDF, CV_ONE_STEP, CV_ROOT_RETURN, CV_TSTOP_RETURN, CVode, CVodeCreate, CVodeFree,
    CVodeGetDky, CVodeGetNumRhsEvals, CVodeInit, CVodeReInit, CVodeRootInit, CVodeSVtolerances,
    CVodeSetLinearSolver, CVodeSetMaxNumSteps, CVodeSetMaxStep, CVodeSetNoInactiveRootWarn,
    CVodeSetStopTime, CVodeSetUserData, N_VDestroy, N_VGetArrayPointer, N_VNew_Serial, N_Vector,
    SUNContext, SUNContext_ClearErrHandlers, SUNContext_Create, SUNContext_Free,
    SUNContext_PushErrHandler, SUNDenseMatrix, SUNErrCode, SUNLinSol_Dense, SUNLinSolFree,
    SUNLinearSolver, SUNMatDestroy, SUNMatrix, comm_no_mpi,
};

/// The equations CVODE integrates: z' = f(t, z) and the root functions g(t, z).
pub trait OdeSystem {
    fn rhs(&mut self, t: f64, z: &[f64], dz: &mut [f64]) -> Result<(), String>;
    fn roots(&mut self, t: f64, z: &[f64], g: &mut [f64]) -> Result<(), String>;
}

/// How a step ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum StepEnd {
    /// An ordinary accepted step.
    Step,
    /// The stop time was reached (exactly).
    StopTime,
    /// A root function changed sign in the step; the returned time is where CVODE located it.
    Root,
}

/// The solver settings.
#[derive(Clone, Copy, Debug)]
pub struct Settings {
    pub rtol: f64,
    /// Largest step (infinity: no limit).
    pub max_step: f64,
    /// Steps CVODE may take towards one call's output time.
    pub max_steps: c_long,
}

/// What a callback needs: the system, its sizes, the first error.
struct Call<'s> {
    sys: &'s mut dyn OdeSystem,
    n: usize,
    nroots: usize,
    error: Option<String>,
}

/// The text of CVODE's last message.
#[derive(Default)]
struct LastMessage(String);

/// A CVODE integrator of n states with m root functions.
pub struct Cvode {
    ctx: SUNContext,
    mem: *mut c_void,
    y: N_Vector,
    dense: N_Vector,
    abstol: N_Vector,
    matrix: SUNMatrix,
    solver: SUNLinearSolver,
    n: usize,
    nroots: usize,
    /// CVODE's last error message (its error handler writes here: boxed, so that its
    /// address stays put when the integrator moves).
    message: Box<LastMessage>,
    /// Right-hand sides counted before the last restart (CVodeReInit resets the counter).
    rhs_before: u64,
    /// The current time (the end of the last step, or the restart time).
    pub t: f64,
}

// SAFETY: the CVODE memory is used through `&mut self` only and has no thread affinity.
unsafe impl Send for Cvode {}

unsafe extern "C" fn rhs_fn(t: f64, y: N_Vector, ydot: N_Vector, data: *mut c_void) -> c_int {
    // SAFETY: `data` is the `Call` that `Cvode::with_call` set for the duration of the CVODE
    // call, and y, ydot are serial vectors of n values.
    unsafe {
        let call = &mut *(data as *mut Call);
        let z = std::slice::from_raw_parts(N_VGetArrayPointer(y), call.n);
        let dz = std::slice::from_raw_parts_mut(N_VGetArrayPointer(ydot), call.n);
        finish(call, |s| s.rhs(t, z, dz))
    }
}

unsafe extern "C" fn root_fn(t: f64, y: N_Vector, g: *mut f64, data: *mut c_void) -> c_int {
    // SAFETY: as in rhs_fn; g has nroots values.
    unsafe {
        let call = &mut *(data as *mut Call);
        let z = std::slice::from_raw_parts(N_VGetArrayPointer(y), call.n);
        let g = std::slice::from_raw_parts_mut(g, call.nroots);
        finish(call, |s| s.roots(t, z, g))
    }
}

/// Runs a callback body: 0 on success, -1 (CVODE stops) on an error or a panic, kept in `call`.
fn finish(call: &mut Call, body: impl FnOnce(&mut dyn OdeSystem) -> Result<(), String>) -> c_int {
    let sys = &mut *call.sys;
    match catch_unwind(AssertUnwindSafe(|| body(sys))) {
        Ok(Ok(())) => 0,
        Ok(Err(e)) => {
            call.error.get_or_insert(e);
            -1
        }
        Err(_) => {
            call.error
                .get_or_insert_with(|| "a panic in the right-hand side or root function".into());
            -1
        }
    }
}

unsafe extern "C" fn error_handler(
    _line: c_int,
    function: *const c_char,
    _file: *const c_char,
    msg: *const c_char,
    _code: SUNErrCode,
    data: *mut c_void,
    _ctx: SUNContext,
) {
    // SAFETY: `data` is the Cvode's LastMessage; the strings are SUNDIALS' NUL-terminated ones.
    unsafe {
        let text = |p: *const c_char| {
            if p.is_null() {
                String::new()
            } else {
                CStr::from_ptr(p).to_string_lossy().into_owned()
            }
        };
        (*(data as *mut LastMessage)).0 = format!("{}: {}", text(function), text(msg));
    }
}

impl Cvode {
    /// A CVODE integrator at (t0, z0) with nroots root functions, relative tolerance
    /// `s.rtol` and the absolute tolerances `atol` (one per state).
    pub fn new(
        t0: f64,
        z0: &[f64],
        atol: &[f64],
        nroots: usize,
        s: Settings,
    ) -> Result<Self, String> {
        let n = z0.len();
        assert_eq!(atol.len(), n);
        if n == 0 {
            return Err("CVODE needs at least one continuous state".into());
        }
        let mut me = Self {
            ctx: ptr::null_mut(),
            mem: ptr::null_mut(),
            y: ptr::null_mut(),
            dense: ptr::null_mut(),
            abstol: ptr::null_mut(),
            matrix: ptr::null_mut(),
            solver: ptr::null_mut(),
            n,
            nroots,
            message: Box::default(),
            rhs_before: 0,
            t: t0,
        };
        // SAFETY: the SUNDIALS constructors; every object is freed once in Drop, which also
        // handles the ones not made when a step here fails.
        unsafe {
            let flag = SUNContext_Create(comm_no_mpi(), &mut me.ctx);
            me.flag(flag, "SUNContext_Create")?;
            // CVODE's errors are kept in `message` (SUNDIALS' own handler would print them)
            let msg = &mut *me.message as *mut LastMessage as *mut c_void;
            me.flag(
                SUNContext_ClearErrHandlers(me.ctx),
                "SUNContext_ClearErrHandlers",
            )?;
            me.flag(
                SUNContext_PushErrHandler(me.ctx, Some(error_handler), msg),
                "SUNContext_PushErrHandler",
            )?;
            me.y = N_VNew_Serial(n as _, me.ctx);
            me.dense = N_VNew_Serial(n as _, me.ctx);
            me.abstol = N_VNew_Serial(n as _, me.ctx);
            if me.y.is_null() || me.dense.is_null() || me.abstol.is_null() {
                return Err("CVODE: N_VNew_Serial failed".into());
            }
            me.values_mut(me.y).copy_from_slice(z0);
            me.values_mut(me.abstol).copy_from_slice(atol);
            me.mem = CVodeCreate(CV_BDF as c_int, me.ctx);
            if me.mem.is_null() {
                return Err("CVODE: CVodeCreate failed".into());
            }
            me.flag(CVodeInit(me.mem, Some(rhs_fn), t0, me.y), "CVodeInit")?;
            me.flag(
                CVodeSVtolerances(me.mem, s.rtol, me.abstol),
                "CVodeSVtolerances",
            )?;
            if nroots > 0 {
                me.flag(
                    CVodeRootInit(me.mem, nroots as c_int, Some(root_fn)),
                    "CVodeRootInit",
                )?;
                me.flag(
                    CVodeSetNoInactiveRootWarn(me.mem),
                    "CVodeSetNoInactiveRootWarn",
                )?;
            }
            me.matrix = SUNDenseMatrix(n as _, n as _, me.ctx);
            me.solver = SUNLinSol_Dense(me.y, me.matrix, me.ctx);
            if me.matrix.is_null() || me.solver.is_null() {
                return Err("CVODE: the dense linear solver could not be made".into());
            }
            me.flag(
                CVodeSetLinearSolver(me.mem, me.solver, me.matrix),
                "CVodeSetLinearSolver",
            )?;
            me.flag(CVodeSetMaxStep(me.mem, s.max_step), "CVodeSetMaxStep")?;
            me.flag(
                CVodeSetMaxNumSteps(me.mem, s.max_steps),
                "CVodeSetMaxNumSteps",
            )?;
        }
        Ok(me)
    }

    /// The values of a serial vector of this integrator.
    ///
    /// # Safety
    /// `v` is one of this integrator's vectors (n values).
    unsafe fn values_mut<'a>(&self, v: N_Vector) -> &'a mut [f64] {
        // SAFETY: per the contract.
        unsafe { std::slice::from_raw_parts_mut(N_VGetArrayPointer(v), self.n) }
    }

    fn failure(&self, flag: c_int, what: &str) -> String {
        format!("CVODE: {what} failed with flag {flag}: {}", self.message.0)
    }

    fn flag(&self, flag: c_int, what: &str) -> Result<(), String> {
        if flag < 0 {
            Err(self.failure(flag, what))
        } else {
            Ok(())
        }
    }

    /// Runs a CVODE call that may evaluate the system, with the system as its user data.
    fn with_call(
        &mut self,
        sys: &mut dyn OdeSystem,
        what: impl FnOnce(&Self) -> c_int,
    ) -> (c_int, Option<String>) {
        let mut call = Call {
            sys,
            n: self.n,
            nroots: self.nroots,
            error: None,
        };
        // SAFETY: the pointer is valid for the call below, and reset before `call` ends.
        unsafe { CVodeSetUserData(self.mem, &mut call as *mut Call as *mut c_void) };
        let flag = what(self);
        // SAFETY: as above.
        unsafe { CVodeSetUserData(self.mem, ptr::null_mut()) };
        (flag, call.error)
    }

    /// One accepted step, at most to `tstop`. Returns where it ended and how; `state()` is the
    /// state there (at a root: the state at the located root).
    pub fn step(&mut self, sys: &mut dyn OdeSystem, tstop: f64) -> Result<(f64, StepEnd), String> {
        // SAFETY: a live CVODE memory.
        self.flag(
            unsafe { CVodeSetStopTime(self.mem, tstop) },
            "CVodeSetStopTime",
        )?;
        let mut tret = self.t;
        let (flag, error) = self.with_call(sys, |me| {
            // SAFETY: a live CVODE memory and its own state vector.
            unsafe { CVode(me.mem, tstop, me.y, &mut tret, CV_ONE_STEP as c_int) }
        });
        if let Some(e) = error {
            return Err(e);
        }
        if flag < 0 {
            return Err(self.failure(flag, &format!("CVode at t = {}", self.t)));
        }
        self.t = tret;
        let end = match flag {
            f if f == CV_ROOT_RETURN as c_int => StepEnd::Root,
            f if f == CV_TSTOP_RETURN as c_int => StepEnd::StopTime,
            _ => StepEnd::Step,
        };
        Ok((tret, end))
    }

    /// The state at the current time.
    pub fn state(&self) -> &[f64] {
        // SAFETY: the integrator's own state vector.
        unsafe { self.values_mut(self.y) }
    }

    /// The dense output at `t` within the last step.
    pub fn interpolate(&mut self, t: f64) -> Result<&[f64], String> {
        // SAFETY: a live CVODE memory and its own output vector.
        self.flag(
            unsafe { CVodeGetDky(self.mem, t, 0, self.dense) },
            "CVodeGetDky",
        )?;
        // SAFETY: the integrator's own vector.
        Ok(unsafe { self.values_mut(self.dense) })
    }

    /// Restarts at (t, z) (after an event).
    pub fn reinit(&mut self, t: f64, z: &[f64]) -> Result<(), String> {
        self.rhs_before = self.rhs_count();
        // SAFETY: the integrator's own state vector, then a live CVODE memory.
        unsafe {
            self.values_mut(self.y).copy_from_slice(z);
            self.flag(CVodeReInit(self.mem, t, self.y), "CVodeReInit")?;
        }
        self.t = t;
        Ok(())
    }

    /// Right-hand-side evaluations so far (CVODE's count, over all restarts).
    pub fn rhs_count(&self) -> u64 {
        let mut n: c_long = 0;
        // SAFETY: a live CVODE memory.
        unsafe { CVodeGetNumRhsEvals(self.mem, &mut n) };
        self.rhs_before + n as u64
    }
}

impl Drop for Cvode {
    fn drop(&mut self) {
        // SAFETY: each object was made by this integrator and is freed once (null: not made).
        unsafe {
            if !self.mem.is_null() {
                CVodeFree(&mut self.mem);
            }
            if !self.solver.is_null() {
                SUNLinSolFree(self.solver);
            }
            if !self.matrix.is_null() {
                SUNMatDestroy(self.matrix);
            }
            for v in [self.y, self.dense, self.abstol] {
                if !v.is_null() {
                    N_VDestroy(v);
                }
            }
            if !self.ctx.is_null() {
                SUNContext_Free(&mut self.ctx);
            }
        }
    }
}
