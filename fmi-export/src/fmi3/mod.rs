//! The FMI 3.0 front end: Co-Simulation and Model Exchange over the version-neutral
//! instance, with the model's scalar table grouped into arrays ([`layout`]) whose
//! dimension is the structural parameter `n`, set in configuration mode
//! ([`instance`]), the `fmi3*` entry points ([`ffi`], emitted by [`crate::export_fmi3!`])
//! and modelDescription.xml ([`model_description`]).

/// The C ABI behind [`crate::export_fmi3!`]: public only so that the macro's expansion in a
/// model's crate can call it; not an API of its own.
#[doc(hidden)]
pub mod ffi;
pub mod instance;
pub mod layout;
pub mod model_description;

use crate::function_names::FunctionNames;

/// The FMI 3.0 names of the functions the version-neutral instance serves.
pub const FUNCTION_NAMES: FunctionNames = FunctionNames {
    set_debug_logging: "fmi3SetDebugLogging",
    setup_experiment: "fmi3EnterInitializationMode",
    enter_initialization_mode: "fmi3EnterInitializationMode",
    exit_initialization_mode: "fmi3ExitInitializationMode",
    terminate: "fmi3Terminate",
    reset: "fmi3Reset",
    get_real: "fmi3GetFloat64",
    get_integer: "fmi3GetInt32",
    get_boolean: "fmi3GetBoolean",
    set_real: "fmi3SetFloat64",
    set_integer: "fmi3SetInt32",
    set_boolean: "fmi3SetBoolean",
    get_real_output_derivatives: "fmi3GetOutputDerivatives",
    do_step: "fmi3DoStep",
    get_fmu_state: "fmi3GetFMUState",
    set_fmu_state: "fmi3SetFMUState",
    deserialize_fmu_state: "fmi3DeserializeFMUState",
    enter_event_mode: "fmi3EnterEventMode",
    new_discrete_states: "fmi3UpdateDiscreteStates",
    enter_continuous_time_mode: "fmi3EnterContinuousTimeMode",
    completed_integrator_step: "fmi3CompletedIntegratorStep",
    set_time: "fmi3SetTime",
    set_continuous_states: "fmi3SetContinuousStates",
    get_continuous_states: "fmi3GetContinuousStates",
    get_derivatives: "fmi3GetContinuousStateDerivatives",
    get_event_indicators: "fmi3GetEventIndicators",
    get_nominals_of_continuous_states: "fmi3GetNominalsOfContinuousStates",
};

/// The largest state dimension `n` one binary serves (its descriptions are made on first
/// use, one per n).
pub const MAX_DIMENSION: usize = 16;

/// Emits every FMI 3.0 entry point (Co-Simulation and Model Exchange) for `$model`, whose
/// structural parameter `n` starts at `$n`. [`crate::export_fmu!`] calls it.
///
/// Each entry point is its C signature and one call: of [`crate::entry`] for what both
/// versions share, of [`ffi`] for what only FMI 3.0 has (see `export_fmu!`'s `@entries`).
#[macro_export]
macro_rules! export_fmi3 {
    ($model:ty, $n:expr) => {
        mod fmi3_entry_points {
            #![allow(non_snake_case, clippy::missing_safety_doc, clippy::too_many_arguments)]
            use super::*;
            use std::os::raw::c_char;
            use $crate::fmi_sys::fmi3::*;
            use $crate::fmi3::ffi;
            use $crate::entry;

            type M = $model;
            type I = $crate::fmi3::instance::Instance3<M>;
            type Description = $crate::ModelDescription<<M as $crate::Model>::Slot>;

            /// The variable table of dimension n (1..=MAX_DIMENSION), made once.
            fn description(n: usize) -> &'static Description {
                static DESCRIPTIONS: [std::sync::OnceLock<Description>; $crate::fmi3::MAX_DIMENSION] =
                    [const { std::sync::OnceLock::new() }; $crate::fmi3::MAX_DIMENSION];
                DESCRIPTIONS[n - 1].get_or_init(|| <M as $crate::Model>::describe(n))
            }

            /// The instantiationToken of modelDescription.xml.
            fn token_of() -> &'static str {
                static TOKEN: std::sync::OnceLock<String> = std::sync::OnceLock::new();
                TOKEN.get_or_init(|| $crate::fmi3::model_description::instantiation_token(description($n)))
            }

            #[unsafe(no_mangle)]
            pub extern "C" fn fmi3GetVersion() -> *const c_char {
                fmi3Version.as_ptr() as *const c_char
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3InstantiateModelExchange(
                name: fmi3String,
                token: fmi3String,
                _resources: fmi3String,
                _visible: fmi3Boolean,
                logging_on: fmi3Boolean,
                environment: fmi3InstanceEnvironment,
                log_message: fmi3LogMessageCallback
            ) -> fmi3Instance {
                unsafe { ffi::instantiate::<M>("fmi3InstantiateModelExchange", $crate::Interface::ModelExchange, description, $n, token_of(), name, token, logging_on, false, environment, log_message) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3InstantiateCoSimulation(
                name: fmi3String,
                token: fmi3String,
                _resources: fmi3String,
                _visible: fmi3Boolean,
                logging_on: fmi3Boolean,
                event_mode_used: fmi3Boolean,
                _early_return_allowed: fmi3Boolean,
                _required: *const fmi3ValueReference,
                _n_required: usize,
                environment: fmi3InstanceEnvironment,
                log_message: fmi3LogMessageCallback,
                _intermediate_update: fmi3IntermediateUpdateCallback
            ) -> fmi3Instance {
                unsafe { ffi::instantiate::<M>("fmi3InstantiateCoSimulation", $crate::Interface::CoSimulation, description, $n, token_of(), name, token, logging_on, event_mode_used, environment, log_message) }
            }
            #[unsafe(no_mangle)]
            pub extern "C" fn fmi3InstantiateScheduledExecution(
                _name: fmi3String,
                _token: fmi3String,
                _resources: fmi3String,
                _visible: fmi3Boolean,
                _logging_on: fmi3Boolean,
                _environment: fmi3InstanceEnvironment,
                _log_message: fmi3LogMessageCallback,
                _clock_update: fmi3ClockUpdateCallback,
                _lock: fmi3LockPreemptionCallback,
                _unlock: fmi3UnlockPreemptionCallback,
            ) -> fmi3Instance {
                // Scheduled Execution is not declared in modelDescription.xml.
                std::ptr::null_mut()
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3FreeInstance(instance: fmi3Instance) {
                unsafe { entry::free_instance::<I>(instance) }
            }

            $crate::export_fmu! { @entries
                fmi3SetDebugLogging(c: fmi3Instance, on: fmi3Boolean, n: usize, cats: *const fmi3String)
                    => entry::set_debug_logging::<I>(c, F, on, n, cats);
                fmi3EnterInitializationMode(c: fmi3Instance, _tol_defined: fmi3Boolean, _tol: fmi3Float64, start: fmi3Float64, stop_defined: fmi3Boolean, stop: fmi3Float64)
                    => entry::with_configured::<I>(c, F, |i| i.enter_initialization_mode(start, stop_defined.then_some(stop)));
                fmi3ExitInitializationMode(c: fmi3Instance) => entry::exit_initialization_mode::<I>(c, F);
                fmi3Terminate(c: fmi3Instance) => entry::terminate::<I>(c, F);
                fmi3Reset(c: fmi3Instance) => entry::reset::<I>(c, F);
                fmi3EnterConfigurationMode(c: fmi3Instance) => entry::with_instance::<I>(c, F, |i| i.enter_configuration_mode());
                fmi3ExitConfigurationMode(c: fmi3Instance) => entry::with_instance::<I>(c, F, |i| i.exit_configuration_mode());
                fmi3EnterEventMode(c: fmi3Instance) => entry::enter_event_mode::<I>(c, F);
                fmi3EnterContinuousTimeMode(c: fmi3Instance) => entry::enter_continuous_time_mode::<I>(c, F);

                fmi3GetBinary(c: fmi3Instance, vr: *const fmi3ValueReference, nvr: usize, _sizes: *mut usize, _value: *mut fmi3Binary, _n_values: usize)
                    => ffi::other_type::<M>(c, F, "Binary", vr, nvr);
                fmi3SetBinary(c: fmi3Instance, vr: *const fmi3ValueReference, nvr: usize, _sizes: *const usize, _value: *const fmi3Binary, _n_values: usize)
                    => ffi::other_type::<M>(c, F, "Binary", vr, nvr);
                fmi3GetClock(c: fmi3Instance, vr: *const fmi3ValueReference, nvr: usize, value: *mut fmi3Clock)
                    => ffi::get_clock::<M>(c, vr, nvr, value);
                fmi3SetClock(c: fmi3Instance, vr: *const fmi3ValueReference, nvr: usize, _value: *const fmi3Clock)
                    => ffi::set_clock::<M>(c, vr, nvr);

                fmi3GetIntervalDecimal(c: fmi3Instance, _vr: *const fmi3ValueReference, _nvr: usize, _intervals: *mut fmi3Float64, _qualifiers: *mut fmi3IntervalQualifier)
                    => ffi::unsupported::<M>(c, F, "the FMU's clocks are triggered output clocks, which have no interval or shift");
                fmi3GetIntervalFraction(c: fmi3Instance, _vr: *const fmi3ValueReference, _nvr: usize, _counters: *mut fmi3UInt64, _resolutions: *mut fmi3UInt64, _qualifiers: *mut fmi3IntervalQualifier)
                    => ffi::unsupported::<M>(c, F, "the FMU's clocks are triggered output clocks, which have no interval or shift");
                fmi3GetShiftDecimal(c: fmi3Instance, _vr: *const fmi3ValueReference, _nvr: usize, _shifts: *mut fmi3Float64)
                    => ffi::unsupported::<M>(c, F, "the FMU's clocks are triggered output clocks, which have no interval or shift");
                fmi3GetShiftFraction(c: fmi3Instance, _vr: *const fmi3ValueReference, _nvr: usize, _counters: *mut fmi3UInt64, _resolutions: *mut fmi3UInt64)
                    => ffi::unsupported::<M>(c, F, "the FMU's clocks are triggered output clocks, which have no interval or shift");
                fmi3SetIntervalDecimal(c: fmi3Instance, _vr: *const fmi3ValueReference, _nvr: usize, _intervals: *const fmi3Float64)
                    => ffi::unsupported::<M>(c, F, "the FMU's clocks are triggered output clocks, which have no interval or shift");
                fmi3SetIntervalFraction(c: fmi3Instance, _vr: *const fmi3ValueReference, _nvr: usize, _counters: *const fmi3UInt64, _resolutions: *const fmi3UInt64)
                    => ffi::unsupported::<M>(c, F, "the FMU's clocks are triggered output clocks, which have no interval or shift");
                fmi3SetShiftDecimal(c: fmi3Instance, _vr: *const fmi3ValueReference, _nvr: usize, _shifts: *const fmi3Float64)
                    => ffi::unsupported::<M>(c, F, "the FMU's clocks are triggered output clocks, which have no interval or shift");
                fmi3SetShiftFraction(c: fmi3Instance, _vr: *const fmi3ValueReference, _nvr: usize, _counters: *const fmi3UInt64, _resolutions: *const fmi3UInt64)
                    => ffi::unsupported::<M>(c, F, "the FMU's clocks are triggered output clocks, which have no interval or shift");
                fmi3GetNumberOfVariableDependencies(c: fmi3Instance, _vr: fmi3ValueReference, _n: *mut usize)
                    => ffi::unsupported::<M>(c, F, "the dependencies are those of modelDescription.xml's ModelStructure");
                fmi3GetVariableDependencies(c: fmi3Instance, _dependent: fmi3ValueReference, _element_dependent: *mut usize, _independents: *mut fmi3ValueReference, _element_independents: *mut usize, _kinds: *mut fmi3DependencyKind, _n: usize)
                    => ffi::unsupported::<M>(c, F, "the dependencies are those of modelDescription.xml's ModelStructure");

                fmi3GetDirectionalDerivative(c: fmi3Instance, unknowns: *const fmi3ValueReference, n_unknowns: usize, knowns: *const fmi3ValueReference, n_knowns: usize, seed: *const fmi3Float64, n_seed: usize, sensitivity: *mut fmi3Float64, n_sensitivity: usize)
                    => entry::get_directional_derivative::<I>(c, F, unknowns, n_unknowns, knowns, n_knowns, seed, n_seed, sensitivity, n_sensitivity, |i, request| i.get_directional_derivative(request));
                fmi3GetAdjointDerivative(c: fmi3Instance, _unknowns: *const fmi3ValueReference, _n_unknowns: usize, _knowns: *const fmi3ValueReference, _n_knowns: usize, _seed: *const fmi3Float64, _n_seed: usize, _sensitivity: *mut fmi3Float64, _n_sensitivity: usize)
                    => ffi::unsupported::<M>(c, F, "not supported (providesAdjointDerivatives is false)");
                fmi3EvaluateDiscreteStates(c: fmi3Instance) => ffi::unsupported::<M>(c, F, "this FMU has no clocked partitions");
                fmi3UpdateDiscreteStates(c: fmi3Instance, needs_update: *mut fmi3Boolean, terminate: *mut fmi3Boolean, nominals_changed: *mut fmi3Boolean, values_changed: *mut fmi3Boolean, next_defined: *mut fmi3Boolean, next_time: *mut fmi3Float64)
                    => ffi::update_discrete_states::<M>(c, needs_update, terminate, nominals_changed, values_changed, next_defined, next_time);
                fmi3GetNumberOfEventIndicators(c: fmi3Instance, n: *mut usize)
                    => ffi::get_number_of_event_indicators::<M>(c, n);
                fmi3GetNumberOfContinuousStates(c: fmi3Instance, n: *mut usize)
                    => ffi::get_number_of_continuous_states::<M>(c, n);
                fmi3EnterStepMode(c: fmi3Instance)
                    => entry::with_configured::<I>(c, F, |i| i.enter_step_mode());
                fmi3GetOutputDerivatives(c: fmi3Instance, vr: *const fmi3ValueReference, nvr: usize, orders: *const fmi3Int32, values: *mut fmi3Float64, n_values: usize)
                    => entry::derivatives::<I, _>(c, F, "valueReferences, orders or values", vr, nvr, orders, values, n_values, |i, v, o, x| i.get_output_derivatives(v, o, x));
                fmi3DoStep(c: fmi3Instance, t: fmi3Float64, h: fmi3Float64, _no_set_prior: fmi3Boolean, event_handling_needed: *mut fmi3Boolean, terminate: *mut fmi3Boolean, early_return: *mut fmi3Boolean, last_successful_time: *mut fmi3Float64)
                    => ffi::do_step::<M>(c, t, h, event_handling_needed, terminate, early_return, last_successful_time);
                fmi3ActivateModelPartition(c: fmi3Instance, _clock: fmi3ValueReference, _time: fmi3Float64)
                    => ffi::unsupported::<M>(c, F, "this FMU offers no Scheduled Execution");
            }
            $crate::export_fmi3! { @no_variables
                fmi3GetFloat32 fmi3SetFloat32 "Float32" fmi3Float32;
                fmi3GetInt8 fmi3SetInt8 "Int8" fmi3Int8;
                fmi3GetUInt8 fmi3SetUInt8 "UInt8" fmi3UInt8;
                fmi3GetInt16 fmi3SetInt16 "Int16" fmi3Int16;
                fmi3GetUInt16 fmi3SetUInt16 "UInt16" fmi3UInt16;
                fmi3GetUInt32 fmi3SetUInt32 "UInt32" fmi3UInt32;
                fmi3GetInt64 fmi3SetInt64 "Int64" fmi3Int64;
                fmi3GetString fmi3SetString "String" fmi3String;
            }
            $crate::export_fmu! { @fmu_state fmi3GetFMUState fmi3SetFMUState fmi3FreeFMUState fmi3SerializedFMUStateSize fmi3SerializeFMUState fmi3DeserializeFMUState fmi3Byte }
            $crate::export_fmu! { @model_exchange fmi3CompletedIntegratorStep fmi3SetTime fmi3SetContinuousStates "continuousStates" fmi3GetContinuousStateDerivatives fmi3GetEventIndicators fmi3GetContinuousStates fmi3GetNominalsOfContinuousStates fmi3Boolean }
            $crate::export_fmu! { @values [, n_values: usize] ;
                fmi3GetFloat64 fmi3SetFloat64 fmi3Float64: |i, v, o| i.get_float64(v, o), |i, v, x| i.set_float64(v, x);
                fmi3GetInt32 fmi3SetInt32 fmi3Int32: |i, v, o| i.get_int32(v, o), |i, v, x| i.set_int32(v, x);
                fmi3GetUInt64 fmi3SetUInt64 fmi3UInt64: |i, v, o| i.get_dimension(v, o), |i, v, x| i.set_dimension(v, x);
                fmi3GetBoolean fmi3SetBoolean fmi3Boolean: |i, v, o| i.get_boolean(v, o), |i, v, x| i.set_boolean(v, x);
            }
        }
    };
    // The getter and setter of a scalar type the FMU has no variables of, refused for any
    // value reference: per row, their names, the type's name in messages and the C type.
    (@no_variables $( $get:ident $set:ident $name:literal $c_type:ty ; )*) => {
        $crate::export_fmu! { @entries $(
            $get(c: fmi3Instance, vr: *const fmi3ValueReference, nvr: usize, _value: *mut $c_type, _n_values: usize)
                => ffi::other_type::<M>(c, F, $name, vr, nvr);
            $set(c: fmi3Instance, vr: *const fmi3ValueReference, nvr: usize, _value: *const $c_type, _n_values: usize)
                => ffi::other_type::<M>(c, F, $name, vr, nvr);
        )* }
    };
}
