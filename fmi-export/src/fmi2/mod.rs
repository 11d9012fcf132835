//! The FMI 2.0 front end: the `fmi2*` entry points ([`ffi`], emitted by
//! [`crate::export_fmi2!`]) and modelDescription.xml ([`model_description`]) over the
//! version-neutral instance.

/// The C ABI behind [`crate::export_fmi2!`]: public only so that the macro's expansion in a
/// model's crate can call it; not an API of its own.
#[doc(hidden)]
pub mod ffi;
pub mod model_description;

use crate::function_names::FunctionNames;

/// The FMI 2.0 names of the functions the version-neutral instance serves.
pub const FUNCTION_NAMES: FunctionNames = FunctionNames {
    set_debug_logging: "fmi2SetDebugLogging",
    setup_experiment: "fmi2SetupExperiment",
    enter_initialization_mode: "fmi2EnterInitializationMode",
    exit_initialization_mode: "fmi2ExitInitializationMode",
    terminate: "fmi2Terminate",
    reset: "fmi2Reset",
    get_real: "fmi2GetReal",
    get_integer: "fmi2GetInteger",
    get_boolean: "fmi2GetBoolean",
    set_real: "fmi2SetReal",
    set_integer: "fmi2SetInteger",
    set_boolean: "fmi2SetBoolean",
    get_real_output_derivatives: "fmi2GetRealOutputDerivatives",
    do_step: "fmi2DoStep",
    get_fmu_state: "fmi2GetFMUstate",
    set_fmu_state: "fmi2SetFMUstate",
    deserialize_fmu_state: "fmi2DeSerializeFMUstate",
    enter_event_mode: "fmi2EnterEventMode",
    new_discrete_states: "fmi2NewDiscreteStates",
    enter_continuous_time_mode: "fmi2EnterContinuousTimeMode",
    completed_integrator_step: "fmi2CompletedIntegratorStep",
    set_time: "fmi2SetTime",
    set_continuous_states: "fmi2SetContinuousStates",
    get_continuous_states: "fmi2GetContinuousStates",
    get_derivatives: "fmi2GetDerivatives",
    get_event_indicators: "fmi2GetEventIndicators",
    get_nominals_of_continuous_states: "fmi2GetNominalsOfContinuousStates",
};

/// Emits every FMI 2.0 entry point (Co-Simulation and Model Exchange) for `$model` with
/// state dimension `$n`. [`crate::export_fmu!`] calls it.
///
/// Each entry point is its C signature and one call: of [`crate::entry`] for what both
/// versions share, of [`ffi`] for what only FMI 2.0 has (see `export_fmu!`'s `@entries`).
#[macro_export]
macro_rules! export_fmi2 {
    ($model:ty, $n:expr) => {
        mod fmi2_entry_points {
            #![allow(non_snake_case, clippy::missing_safety_doc)]
            use super::*;
            use std::os::raw::c_char;
            use $crate::fmi_sys::fmi2::*;
            use $crate::fmi2::ffi;
            use $crate::entry;

            type M = $model;
            type I = $crate::Instance<M>;

            fn description() -> &'static $crate::ModelDescription<<M as $crate::Model>::Slot> {
                static DESCRIPTION: std::sync::OnceLock<
                    $crate::ModelDescription<<M as $crate::Model>::Slot>,
                > = std::sync::OnceLock::new();
                DESCRIPTION.get_or_init(|| <M as $crate::Model>::describe($n))
            }

            #[unsafe(no_mangle)]
            pub extern "C" fn fmi2GetTypesPlatform() -> *const c_char {
                fmi2TypesPlatform.as_ptr() as *const c_char
            }
            #[unsafe(no_mangle)]
            pub extern "C" fn fmi2GetVersion() -> *const c_char {
                fmi2Version.as_ptr() as *const c_char
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2Instantiate(
                name: fmi2String,
                kind: fmi2Type,
                guid: fmi2String,
                resources: fmi2String,
                functions: *const fmi2CallbackFunctions,
                visible: fmi2Boolean,
                logging_on: fmi2Boolean,
            ) -> fmi2Component {
                let d = std::panic::catch_unwind(description).ok();
                match d {
                    Some(d) => unsafe {
                        ffi::instantiate::<M>(
                            d, name, kind, guid, resources, functions, visible, logging_on,
                        )
                    },
                    None => std::ptr::null_mut(),
                }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2FreeInstance(c: fmi2Component) {
                unsafe { entry::free_instance::<I>(c) }
            }

            $crate::export_fmu! { @entries
                fmi2SetDebugLogging(c: fmi2Component, on: fmi2Boolean, n: usize, cats: *const fmi2String)
                    => entry::set_debug_logging::<I>(c, F, on != 0, n, cats);
                fmi2SetupExperiment(c: fmi2Component, _tol_defined: fmi2Boolean, _tol: fmi2Real, start: fmi2Real, stop_defined: fmi2Boolean, stop: fmi2Real)
                    => entry::with_instance::<I>(c, F, |i| i.setup_experiment(start, (stop_defined != 0).then_some(stop)));
                fmi2EnterInitializationMode(c: fmi2Component) => entry::with_instance::<I>(c, F, |i| i.enter_initialization_mode());
                fmi2ExitInitializationMode(c: fmi2Component) => entry::exit_initialization_mode::<I>(c, F);
                fmi2Terminate(c: fmi2Component) => entry::terminate::<I>(c, F);
                fmi2Reset(c: fmi2Component) => entry::reset::<I>(c, F);

                fmi2GetDirectionalDerivative(c: fmi2Component, vu: *const fmi2ValueReference, nu: usize, vk: *const fmi2ValueReference, nk: usize, dvk: *const fmi2Real, dvu: *mut fmi2Real)
                    => entry::get_directional_derivative::<I>(c, F, vu, nu, vk, nk, dvk, nk, dvu, nu, |i, request| i.directional_derivative(F, request));
                fmi2SetRealInputDerivatives(c: fmi2Component, vr: *const fmi2ValueReference, nvr: usize, order: *const fmi2Integer, value: *const fmi2Real)
                    => entry::derivatives::<I, _>(c, F, "vr, order or value", vr, nvr, order, value, nvr, |i, v, o, x| i.set_real_input_derivatives(v, o, x));
                fmi2GetRealOutputDerivatives(c: fmi2Component, vr: *const fmi2ValueReference, nvr: usize, order: *const fmi2Integer, value: *mut fmi2Real)
                    => entry::derivatives::<I, _>(c, F, "vr, order or value", vr, nvr, order, value, nvr, |i, v, o, x| i.get_real_output_derivatives(v, o, x));
                fmi2DoStep(c: fmi2Component, t: fmi2Real, h: fmi2Real, _no_set_prior: fmi2Boolean)
                    => entry::with_instance::<I>(c, F, |i| i.do_step(t, h));
                fmi2CancelStep(c: fmi2Component)
                    => entry::with_instance::<I>(c, F, |i| i.fail("fmi2CancelStep: no step is in progress (fmi2DoStep runs synchronously)"));

                fmi2GetStatus(c: fmi2Component, s: fmi2StatusKind, value: *mut fmi2Status)
                    => ffi::get_status::<M, _>(c, F, s, value, |_, _| None);
                fmi2GetRealStatus(c: fmi2Component, s: fmi2StatusKind, value: *mut fmi2Real)
                    => ffi::get_status::<M, _>(c, F, s, value, |i, k| (k == fmi2StatusKind_fmi2LastSuccessfulTime).then(|| i.time()));
                fmi2GetIntegerStatus(c: fmi2Component, s: fmi2StatusKind, value: *mut fmi2Integer)
                    => ffi::get_status::<M, _>(c, F, s, value, |_, _| None);
                fmi2GetBooleanStatus(c: fmi2Component, s: fmi2StatusKind, value: *mut fmi2Boolean)
                    => ffi::get_status::<M, _>(c, F, s, value, |_, k| (k == fmi2StatusKind_fmi2Terminated).then_some(fmi2False as fmi2Boolean));
                fmi2GetStringStatus(c: fmi2Component, s: fmi2StatusKind, value: *mut fmi2String)
                    => ffi::get_status::<M, _>(c, F, s, value, |_, _| None);

                fmi2EnterEventMode(c: fmi2Component) => entry::enter_event_mode::<I>(c, F);
                fmi2NewDiscreteStates(c: fmi2Component, event_info: *mut fmi2EventInfo)
                    => ffi::new_discrete_states::<M>(c, event_info);
                fmi2EnterContinuousTimeMode(c: fmi2Component) => entry::enter_continuous_time_mode::<I>(c, F);
            }
            $crate::export_fmu! { @fmu_state fmi2GetFMUstate fmi2SetFMUstate fmi2FreeFMUstate fmi2SerializedFMUstateSize fmi2SerializeFMUstate fmi2DeSerializeFMUstate fmi2Byte }
            $crate::export_fmu! { @model_exchange fmi2CompletedIntegratorStep fmi2SetTime fmi2SetContinuousStates "x" fmi2GetDerivatives fmi2GetEventIndicators fmi2GetContinuousStates fmi2GetNominalsOfContinuousStates fmi2Boolean }
            $crate::export_fmu! { @values [] ;
                fmi2GetReal fmi2SetReal fmi2Real: |i, v, o| i.get_real(v, o), |i, v, x| i.set_real(v, x);
                fmi2GetInteger fmi2SetInteger fmi2Integer: |i, v, o| i.get_integer(v, o), |i, v, x| i.set_integer(v, x);
                fmi2GetBoolean fmi2SetBoolean fmi2Boolean: |i, v, o| i.get_boolean(v, o), |i, v, x| i.set_boolean(v, x);
                fmi2GetString fmi2SetString fmi2String: |i, v, _| i.get_string(v), |i, v, _| i.set_string(v);
            }
        }
    };
}
