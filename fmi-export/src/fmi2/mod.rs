//! The FMI 2.0 front end: the `fmi2*` entry points ([`ffi`], emitted by
//! [`crate::export_fmi2!`]) and modelDescription.xml ([`model_description`]) over the
//! version-neutral instance.

/// The C ABI behind [`crate::export_fmi2!`]: public only so that the macro's expansion in a
/// model's crate can call it; not an API of its own.
#[doc(hidden)]
pub mod ffi;
pub mod model_description;

/// Emits every FMI 2.0 entry point (Co-Simulation and Model Exchange) for `$model` with
/// state dimension `$n`. [`crate::export_fmu!`] calls it.
///
/// Each entry point is its C signature and one call: of [`crate::entry`] for what both
/// versions share, of [`ffi`] for what only FMI 2.0 has. In the call, `F` is the function's
/// name and `I` the instance type.
#[macro_export]
macro_rules! export_fmi2 {
    ($model:ty, $n:expr) => {
        mod fmi2_entry_points {
            #![allow(non_snake_case, clippy::missing_safety_doc)]
            use super::*;
            use std::os::raw::c_char;
            use $crate::fmi_sys::fmi2::*;
            use $crate::fmi2::ffi;
            use $crate::{entry, state_abi};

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

            $crate::export_fmi2! { @entries
                fmi2SetDebugLogging(c: fmi2Component, on: fmi2Boolean, n: usize, cats: *const fmi2String)
                    => entry::set_debug_logging::<I>(c, F, on != 0, n, cats);
                fmi2SetupExperiment(c: fmi2Component, _tol_defined: fmi2Boolean, _tol: fmi2Real, start: fmi2Real, stop_defined: fmi2Boolean, stop: fmi2Real)
                    => ffi::setup_experiment::<M>(c, start, stop_defined, stop);
                fmi2EnterInitializationMode(c: fmi2Component) => ffi::enter_initialization_mode::<M>(c);
                fmi2ExitInitializationMode(c: fmi2Component) => entry::exit_initialization_mode::<I>(c, F);
                fmi2Terminate(c: fmi2Component) => entry::terminate::<I>(c, F);
                fmi2Reset(c: fmi2Component) => entry::reset::<I>(c, F);


                fmi2GetFMUstate(c: fmi2Component, state: *mut fmi2FMUstate) => state_abi::get::<I>(c, F, state);
                fmi2SetFMUstate(c: fmi2Component, state: fmi2FMUstate) => state_abi::set::<I>(c, F, state);
                fmi2FreeFMUstate(c: fmi2Component, state: *mut fmi2FMUstate) => state_abi::free::<I>(c, F, state);
                fmi2SerializedFMUstateSize(c: fmi2Component, state: fmi2FMUstate, size: *mut usize)
                    => state_abi::size::<I>(c, F, state, size);
                fmi2SerializeFMUstate(c: fmi2Component, state: fmi2FMUstate, bytes: *mut fmi2Byte, size: usize)
                    => state_abi::serialize::<I>(c, F, state, bytes as *mut u8, size);
                fmi2DeSerializeFMUstate(c: fmi2Component, bytes: *const fmi2Byte, size: usize, state: *mut fmi2FMUstate)
                    => state_abi::deserialize::<I>(c, F, bytes as *const u8, size, state);

                fmi2GetDirectionalDerivative(c: fmi2Component, vu: *const fmi2ValueReference, nu: usize, vk: *const fmi2ValueReference, nk: usize, dvk: *const fmi2Real, dvu: *mut fmi2Real)
                    => entry::get_directional_derivative::<I>(c, F, vu, nu, vk, nk, dvk, nk, dvu, nu, |i, request| i.directional_derivative(F, request));
                fmi2SetRealInputDerivatives(c: fmi2Component, vr: *const fmi2ValueReference, nvr: usize, order: *const fmi2Integer, value: *const fmi2Real)
                    => ffi::set_real_input_derivatives::<M>(c, vr, nvr, order, value);
                fmi2GetRealOutputDerivatives(c: fmi2Component, vr: *const fmi2ValueReference, nvr: usize, order: *const fmi2Integer, value: *mut fmi2Real)
                    => ffi::get_real_output_derivatives::<M>(c, vr, nvr, order, value);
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
                fmi2CompletedIntegratorStep(c: fmi2Component, _no_set_prior: fmi2Boolean, enter_event_mode: *mut fmi2Boolean, terminate_simulation: *mut fmi2Boolean)
                    => entry::completed_integrator_step::<I, _>(c, F, enter_event_mode, terminate_simulation);
                fmi2SetTime(c: fmi2Component, time: fmi2Real) => entry::set_time::<I>(c, F, time);
                fmi2SetContinuousStates(c: fmi2Component, x: *const fmi2Real, nx: usize)
                    => entry::set_continuous_states::<I>(c, F, "x", x, nx);
                fmi2GetDerivatives(c: fmi2Component, derivatives: *mut fmi2Real, nx: usize)
                    => entry::get_array::<I>(c, F, $crate::state_machine::Call::GetContinuousStates, derivatives, nx, |i, v| i.get_derivatives(v));
                fmi2GetEventIndicators(c: fmi2Component, indicators: *mut fmi2Real, ni: usize)
                    => entry::get_array::<I>(c, F, $crate::state_machine::Call::GetContinuousStates, indicators, ni, |i, v| i.get_event_indicators(v));
                fmi2GetContinuousStates(c: fmi2Component, x: *mut fmi2Real, nx: usize)
                    => entry::get_array::<I>(c, F, $crate::state_machine::Call::GetContinuousStates, x, nx, |i, v| i.get_continuous_states(v));
                fmi2GetNominalsOfContinuousStates(c: fmi2Component, nominals: *mut fmi2Real, nx: usize)
                    => entry::get_array::<I>(c, F, $crate::state_machine::Call::GetNominalsOfContinuousStates, nominals, nx, |i, v| i.get_nominals_of_continuous_states(v));
            }
            $crate::export_fmi2! { @values
                fmi2GetReal fmi2SetReal fmi2Real: |i, v, o| i.get_real(v, o), |i, v, x| i.set_real(v, x);
                fmi2GetInteger fmi2SetInteger fmi2Integer: |i, v, o| i.get_integer(v, o), |i, v, x| i.set_integer(v, x);
                fmi2GetBoolean fmi2SetBoolean fmi2Boolean: |i, v, o| i.get_boolean(v, o), |i, v, x| i.set_boolean(v, x);
                fmi2GetString fmi2SetString fmi2String: |i, v, _| i.get_string(v), |i, v, _| i.set_string(v);
            }
        }
    };
    // One `#[no_mangle]` entry point per row: its C signature (the return type is fmi2Status
    // unless the row names none) and the call it makes, with `F` its name.
    (@entries $( $name:ident ( $($arg:ident : $ty:ty),* ) => $call:expr ; )*) => {
        $(
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn $name($($arg: $ty),*) -> fmi2Status {
                #[allow(dead_code)]
                const F: &str = stringify!($name);
                unsafe { $call }
            }
        )*
    };
    // The getter and setter of one C type by value reference, per row: their names, the
    // C type and what each does with the instance, the value references and the values.
    (@values $( $get:ident $set:ident $c_type:ty : $read:expr, $write:expr ; )*) => {
        $crate::export_fmi2! { @entries $(
            $get(c: fmi2Component, vr: *const fmi2ValueReference, nvr: usize, value: *mut $c_type)
                => entry::get::<I, _>(c, F, vr, nvr, value, nvr, $read);
            $set(c: fmi2Component, vr: *const fmi2ValueReference, nvr: usize, value: *const $c_type)
                => entry::set::<I, _>(c, F, vr, nvr, value, nvr, $write);
        )* }
    };
}
