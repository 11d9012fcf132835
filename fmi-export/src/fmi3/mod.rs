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

/// The largest state dimension `n` one binary serves (its descriptions are made on first
/// use, one per n).
pub const MAX_DIMENSION: usize = 16;

/// Emits every FMI 3.0 entry point (Co-Simulation and Model Exchange) for `$model`, whose
/// structural parameter `n` starts at `$n`. [`crate::export_fmu!`] calls it.
#[macro_export]
macro_rules! export_fmi3 {
    ($model:ty, $n:expr) => {
        mod fmi3_entry_points {
            #![allow(non_snake_case, clippy::missing_safety_doc, clippy::too_many_arguments)]
            use super::*;
            use std::os::raw::c_char;
            use $crate::fmi_sys::fmi3::*;
            use $crate::fmi3::ffi;

            type M = $model;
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
                ffi::get_version()
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetDebugLogging(
                instance: fmi3Instance,
                on: fmi3Boolean,
                n: usize,
                cats: *const fmi3String
            ) -> fmi3Status {
                unsafe { ffi::set_debug_logging::<M>(instance, on, n, cats) }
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
                unsafe { ffi::free_instance::<M>(instance) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3EnterInitializationMode(
                instance: fmi3Instance,
                tol_defined: fmi3Boolean,
                tol: fmi3Float64,
                start: fmi3Float64,
                stop_defined: fmi3Boolean,
                stop: fmi3Float64
            ) -> fmi3Status {
                unsafe { ffi::enter_initialization_mode::<M>(instance, tol_defined, tol, start, stop_defined, stop) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3ExitInitializationMode(
                instance: fmi3Instance
            ) -> fmi3Status {
                unsafe { ffi::exit_initialization_mode::<M>(instance) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3Terminate(
                instance: fmi3Instance
            ) -> fmi3Status {
                unsafe { ffi::terminate::<M>(instance) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3Reset(
                instance: fmi3Instance
            ) -> fmi3Status {
                unsafe { ffi::reset::<M>(instance) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3EnterConfigurationMode(
                instance: fmi3Instance
            ) -> fmi3Status {
                unsafe { ffi::enter_configuration_mode::<M>(instance) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3ExitConfigurationMode(
                instance: fmi3Instance
            ) -> fmi3Status {
                unsafe { ffi::exit_configuration_mode::<M>(instance) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3EnterEventMode(
                instance: fmi3Instance
            ) -> fmi3Status {
                unsafe { ffi::enter_event_mode::<M>(instance) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3EnterContinuousTimeMode(
                instance: fmi3Instance
            ) -> fmi3Status {
                unsafe { ffi::enter_continuous_time_mode::<M>(instance) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetFloat32(
                instance: fmi3Instance,
                vr: *const fmi3ValueReference,
                nvr: usize,
                _value: *mut fmi3Float32,
                _n_values: usize
            ) -> fmi3Status {
                unsafe { ffi::other_type::<M>(instance, "fmi3GetFloat32", "Float32", vr, nvr) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetFloat32(
                instance: fmi3Instance,
                vr: *const fmi3ValueReference,
                nvr: usize,
                _value: *const fmi3Float32,
                _n_values: usize
            ) -> fmi3Status {
                unsafe { ffi::other_type::<M>(instance, "fmi3SetFloat32", "Float32", vr, nvr) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetFloat64(
                instance: fmi3Instance,
                vr: *const fmi3ValueReference,
                nvr: usize,
                value: *mut fmi3Float64,
                n_values: usize
            ) -> fmi3Status {
                unsafe { ffi::get::<M, _>(instance, "fmi3GetFloat64", vr, nvr, value, n_values, |i, v, o| i.get_float64(v, o)) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetFloat64(
                instance: fmi3Instance,
                vr: *const fmi3ValueReference,
                nvr: usize,
                value: *const fmi3Float64,
                n_values: usize
            ) -> fmi3Status {
                unsafe { ffi::set::<M, _>(instance, "fmi3SetFloat64", vr, nvr, value, n_values, |i, v, o| i.set_float64(v, o)) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetInt8(
                instance: fmi3Instance,
                vr: *const fmi3ValueReference,
                nvr: usize,
                _value: *mut fmi3Int8,
                _n_values: usize
            ) -> fmi3Status {
                unsafe { ffi::other_type::<M>(instance, "fmi3GetInt8", "Int8", vr, nvr) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetInt8(
                instance: fmi3Instance,
                vr: *const fmi3ValueReference,
                nvr: usize,
                _value: *const fmi3Int8,
                _n_values: usize
            ) -> fmi3Status {
                unsafe { ffi::other_type::<M>(instance, "fmi3SetInt8", "Int8", vr, nvr) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetUInt8(
                instance: fmi3Instance,
                vr: *const fmi3ValueReference,
                nvr: usize,
                _value: *mut fmi3UInt8,
                _n_values: usize
            ) -> fmi3Status {
                unsafe { ffi::other_type::<M>(instance, "fmi3GetUInt8", "UInt8", vr, nvr) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetUInt8(
                instance: fmi3Instance,
                vr: *const fmi3ValueReference,
                nvr: usize,
                _value: *const fmi3UInt8,
                _n_values: usize
            ) -> fmi3Status {
                unsafe { ffi::other_type::<M>(instance, "fmi3SetUInt8", "UInt8", vr, nvr) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetInt16(
                instance: fmi3Instance,
                vr: *const fmi3ValueReference,
                nvr: usize,
                _value: *mut fmi3Int16,
                _n_values: usize
            ) -> fmi3Status {
                unsafe { ffi::other_type::<M>(instance, "fmi3GetInt16", "Int16", vr, nvr) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetInt16(
                instance: fmi3Instance,
                vr: *const fmi3ValueReference,
                nvr: usize,
                _value: *const fmi3Int16,
                _n_values: usize
            ) -> fmi3Status {
                unsafe { ffi::other_type::<M>(instance, "fmi3SetInt16", "Int16", vr, nvr) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetUInt16(
                instance: fmi3Instance,
                vr: *const fmi3ValueReference,
                nvr: usize,
                _value: *mut fmi3UInt16,
                _n_values: usize
            ) -> fmi3Status {
                unsafe { ffi::other_type::<M>(instance, "fmi3GetUInt16", "UInt16", vr, nvr) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetUInt16(
                instance: fmi3Instance,
                vr: *const fmi3ValueReference,
                nvr: usize,
                _value: *const fmi3UInt16,
                _n_values: usize
            ) -> fmi3Status {
                unsafe { ffi::other_type::<M>(instance, "fmi3SetUInt16", "UInt16", vr, nvr) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetInt32(
                instance: fmi3Instance,
                vr: *const fmi3ValueReference,
                nvr: usize,
                value: *mut fmi3Int32,
                n_values: usize
            ) -> fmi3Status {
                unsafe { ffi::get::<M, _>(instance, "fmi3GetInt32", vr, nvr, value, n_values, |i, v, o| i.get_int32(v, o)) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetInt32(
                instance: fmi3Instance,
                vr: *const fmi3ValueReference,
                nvr: usize,
                value: *const fmi3Int32,
                n_values: usize
            ) -> fmi3Status {
                unsafe { ffi::set::<M, _>(instance, "fmi3SetInt32", vr, nvr, value, n_values, |i, v, o| i.set_int32(v, o)) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetUInt32(
                instance: fmi3Instance,
                vr: *const fmi3ValueReference,
                nvr: usize,
                _value: *mut fmi3UInt32,
                _n_values: usize
            ) -> fmi3Status {
                unsafe { ffi::other_type::<M>(instance, "fmi3GetUInt32", "UInt32", vr, nvr) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetUInt32(
                instance: fmi3Instance,
                vr: *const fmi3ValueReference,
                nvr: usize,
                _value: *const fmi3UInt32,
                _n_values: usize
            ) -> fmi3Status {
                unsafe { ffi::other_type::<M>(instance, "fmi3SetUInt32", "UInt32", vr, nvr) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetInt64(
                instance: fmi3Instance,
                vr: *const fmi3ValueReference,
                nvr: usize,
                _value: *mut fmi3Int64,
                _n_values: usize
            ) -> fmi3Status {
                unsafe { ffi::other_type::<M>(instance, "fmi3GetInt64", "Int64", vr, nvr) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetInt64(
                instance: fmi3Instance,
                vr: *const fmi3ValueReference,
                nvr: usize,
                _value: *const fmi3Int64,
                _n_values: usize
            ) -> fmi3Status {
                unsafe { ffi::other_type::<M>(instance, "fmi3SetInt64", "Int64", vr, nvr) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetUInt64(
                instance: fmi3Instance,
                vr: *const fmi3ValueReference,
                nvr: usize,
                value: *mut fmi3UInt64,
                n_values: usize
            ) -> fmi3Status {
                unsafe { ffi::get::<M, _>(instance, "fmi3GetUInt64", vr, nvr, value, n_values, |i, v, o| i.get_dimension(v, o)) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetUInt64(
                instance: fmi3Instance,
                vr: *const fmi3ValueReference,
                nvr: usize,
                value: *const fmi3UInt64,
                n_values: usize
            ) -> fmi3Status {
                unsafe { ffi::set::<M, _>(instance, "fmi3SetUInt64", vr, nvr, value, n_values, |i, v, o| i.set_dimension(v, o)) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetBoolean(
                instance: fmi3Instance,
                vr: *const fmi3ValueReference,
                nvr: usize,
                value: *mut fmi3Boolean,
                n_values: usize
            ) -> fmi3Status {
                unsafe { ffi::get::<M, _>(instance, "fmi3GetBoolean", vr, nvr, value, n_values, |i, v, o| i.get_boolean(v, o)) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetBoolean(
                instance: fmi3Instance,
                vr: *const fmi3ValueReference,
                nvr: usize,
                value: *const fmi3Boolean,
                n_values: usize
            ) -> fmi3Status {
                unsafe { ffi::set::<M, _>(instance, "fmi3SetBoolean", vr, nvr, value, n_values, |i, v, o| i.set_boolean(v, o)) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetString(
                instance: fmi3Instance,
                vr: *const fmi3ValueReference,
                nvr: usize,
                _value: *mut fmi3String,
                _n_values: usize
            ) -> fmi3Status {
                unsafe { ffi::other_type::<M>(instance, "fmi3GetString", "String", vr, nvr) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetString(
                instance: fmi3Instance,
                vr: *const fmi3ValueReference,
                nvr: usize,
                _value: *const fmi3String,
                _n_values: usize
            ) -> fmi3Status {
                unsafe { ffi::other_type::<M>(instance, "fmi3SetString", "String", vr, nvr) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetBinary(
                instance: fmi3Instance,
                vr: *const fmi3ValueReference,
                nvr: usize,
                _sizes: *mut usize,
                _value: *mut fmi3Binary,
                _n_values: usize
            ) -> fmi3Status {
                unsafe { ffi::other_type::<M>(instance, "fmi3GetBinary", "Binary", vr, nvr) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetBinary(
                instance: fmi3Instance,
                vr: *const fmi3ValueReference,
                nvr: usize,
                _sizes: *const usize,
                _value: *const fmi3Binary,
                _n_values: usize
            ) -> fmi3Status {
                unsafe { ffi::other_type::<M>(instance, "fmi3SetBinary", "Binary", vr, nvr) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetClock(
                instance: fmi3Instance,
                vr: *const fmi3ValueReference,
                nvr: usize,
                _value: *mut fmi3Clock
            ) -> fmi3Status {
                unsafe { ffi::other_type::<M>(instance, "fmi3GetClock", "Clock", vr, nvr) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetClock(
                instance: fmi3Instance,
                vr: *const fmi3ValueReference,
                nvr: usize,
                _value: *const fmi3Clock
            ) -> fmi3Status {
                unsafe { ffi::other_type::<M>(instance, "fmi3SetClock", "Clock", vr, nvr) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetIntervalDecimal(
                instance: fmi3Instance,
                _vr: *const fmi3ValueReference,
                _nvr: usize,
                _intervals: *mut fmi3Float64,
                _qualifiers: *mut fmi3IntervalQualifier
            ) -> fmi3Status {
                unsafe { ffi::unsupported::<M>(instance, "fmi3GetIntervalDecimal", "this FMU has no clocks") }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetIntervalFraction(
                instance: fmi3Instance,
                _vr: *const fmi3ValueReference,
                _nvr: usize,
                _counters: *mut fmi3UInt64,
                _resolutions: *mut fmi3UInt64,
                _qualifiers: *mut fmi3IntervalQualifier
            ) -> fmi3Status {
                unsafe { ffi::unsupported::<M>(instance, "fmi3GetIntervalFraction", "this FMU has no clocks") }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetShiftDecimal(
                instance: fmi3Instance,
                _vr: *const fmi3ValueReference,
                _nvr: usize,
                _shifts: *mut fmi3Float64
            ) -> fmi3Status {
                unsafe { ffi::unsupported::<M>(instance, "fmi3GetShiftDecimal", "this FMU has no clocks") }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetShiftFraction(
                instance: fmi3Instance,
                _vr: *const fmi3ValueReference,
                _nvr: usize,
                _counters: *mut fmi3UInt64,
                _resolutions: *mut fmi3UInt64
            ) -> fmi3Status {
                unsafe { ffi::unsupported::<M>(instance, "fmi3GetShiftFraction", "this FMU has no clocks") }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetIntervalDecimal(
                instance: fmi3Instance,
                _vr: *const fmi3ValueReference,
                _nvr: usize,
                _intervals: *const fmi3Float64
            ) -> fmi3Status {
                unsafe { ffi::unsupported::<M>(instance, "fmi3SetIntervalDecimal", "this FMU has no clocks") }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetIntervalFraction(
                instance: fmi3Instance,
                _vr: *const fmi3ValueReference,
                _nvr: usize,
                _counters: *const fmi3UInt64,
                _resolutions: *const fmi3UInt64
            ) -> fmi3Status {
                unsafe { ffi::unsupported::<M>(instance, "fmi3SetIntervalFraction", "this FMU has no clocks") }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetShiftDecimal(
                instance: fmi3Instance,
                _vr: *const fmi3ValueReference,
                _nvr: usize,
                _shifts: *const fmi3Float64
            ) -> fmi3Status {
                unsafe { ffi::unsupported::<M>(instance, "fmi3SetShiftDecimal", "this FMU has no clocks") }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetShiftFraction(
                instance: fmi3Instance,
                _vr: *const fmi3ValueReference,
                _nvr: usize,
                _counters: *const fmi3UInt64,
                _resolutions: *const fmi3UInt64
            ) -> fmi3Status {
                unsafe { ffi::unsupported::<M>(instance, "fmi3SetShiftFraction", "this FMU has no clocks") }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetNumberOfVariableDependencies(
                instance: fmi3Instance,
                _vr: fmi3ValueReference,
                _n: *mut usize
            ) -> fmi3Status {
                unsafe { ffi::unsupported::<M>(instance, "fmi3GetNumberOfVariableDependencies", "the dependencies are those of modelDescription.xml's ModelStructure") }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetVariableDependencies(
                instance: fmi3Instance,
                _dependent: fmi3ValueReference,
                _element_dependent: *mut usize,
                _independents: *mut fmi3ValueReference,
                _element_independents: *mut usize,
                _kinds: *mut fmi3DependencyKind,
                _n: usize
            ) -> fmi3Status {
                unsafe { ffi::unsupported::<M>(instance, "fmi3GetVariableDependencies", "the dependencies are those of modelDescription.xml's ModelStructure") }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetFMUState(
                instance: fmi3Instance,
                state: *mut fmi3FMUState
            ) -> fmi3Status {
                unsafe { ffi::get_fmu_state::<M>(instance, state) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetFMUState(
                instance: fmi3Instance,
                state: fmi3FMUState
            ) -> fmi3Status {
                unsafe { ffi::set_fmu_state::<M>(instance, state) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3FreeFMUState(
                instance: fmi3Instance,
                state: *mut fmi3FMUState
            ) -> fmi3Status {
                unsafe { ffi::free_fmu_state::<M>(instance, state) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SerializedFMUStateSize(
                instance: fmi3Instance,
                state: fmi3FMUState,
                size: *mut usize
            ) -> fmi3Status {
                unsafe { ffi::serialized_fmu_state_size::<M>(instance, state, size) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SerializeFMUState(
                instance: fmi3Instance,
                state: fmi3FMUState,
                bytes: *mut fmi3Byte,
                size: usize
            ) -> fmi3Status {
                unsafe { ffi::serialize_fmu_state::<M>(instance, state, bytes, size) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3DeserializeFMUState(
                instance: fmi3Instance,
                bytes: *const fmi3Byte,
                size: usize,
                state: *mut fmi3FMUState
            ) -> fmi3Status {
                unsafe { ffi::deserialize_fmu_state::<M>(instance, bytes, size, state) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetDirectionalDerivative(
                instance: fmi3Instance,
                _unknowns: *const fmi3ValueReference,
                _n_unknowns: usize,
                _knowns: *const fmi3ValueReference,
                _n_knowns: usize,
                _seed: *const fmi3Float64,
                _n_seed: usize,
                _sensitivity: *mut fmi3Float64,
                _n_sensitivity: usize
            ) -> fmi3Status {
                unsafe { ffi::unsupported::<M>(instance, "fmi3GetDirectionalDerivative", "not supported (providesDirectionalDerivative and providesAdjointDerivative are false)") }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetAdjointDerivative(
                instance: fmi3Instance,
                _unknowns: *const fmi3ValueReference,
                _n_unknowns: usize,
                _knowns: *const fmi3ValueReference,
                _n_knowns: usize,
                _seed: *const fmi3Float64,
                _n_seed: usize,
                _sensitivity: *mut fmi3Float64,
                _n_sensitivity: usize
            ) -> fmi3Status {
                unsafe { ffi::unsupported::<M>(instance, "fmi3GetAdjointDerivative", "not supported (providesDirectionalDerivative and providesAdjointDerivative are false)") }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3EvaluateDiscreteStates(
                instance: fmi3Instance
            ) -> fmi3Status {
                unsafe { ffi::unsupported::<M>(instance, "fmi3EvaluateDiscreteStates", "this FMU has no clocked partitions") }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3UpdateDiscreteStates(
                instance: fmi3Instance,
                needs_update: *mut fmi3Boolean,
                terminate: *mut fmi3Boolean,
                nominals_changed: *mut fmi3Boolean,
                values_changed: *mut fmi3Boolean,
                next_defined: *mut fmi3Boolean,
                next_time: *mut fmi3Float64
            ) -> fmi3Status {
                unsafe { ffi::update_discrete_states::<M>(instance, needs_update, terminate, nominals_changed, values_changed, next_defined, next_time) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3CompletedIntegratorStep(
                instance: fmi3Instance,
                _no_set_prior: fmi3Boolean,
                enter_event_mode: *mut fmi3Boolean,
                terminate: *mut fmi3Boolean
            ) -> fmi3Status {
                unsafe { ffi::completed_integrator_step::<M>(instance, enter_event_mode, terminate) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetTime(
                instance: fmi3Instance,
                time: fmi3Float64
            ) -> fmi3Status {
                unsafe { ffi::set_time::<M>(instance, time) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetContinuousStates(
                instance: fmi3Instance,
                x: *const fmi3Float64,
                nx: usize
            ) -> fmi3Status {
                unsafe { ffi::set_continuous_states::<M>(instance, x, nx) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetContinuousStateDerivatives(
                instance: fmi3Instance,
                values: *mut fmi3Float64,
                n: usize
            ) -> fmi3Status {
                unsafe { ffi::get_derivatives::<M>(instance, values, n) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetEventIndicators(
                instance: fmi3Instance,
                values: *mut fmi3Float64,
                n: usize
            ) -> fmi3Status {
                unsafe { ffi::get_event_indicators::<M>(instance, values, n) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetContinuousStates(
                instance: fmi3Instance,
                values: *mut fmi3Float64,
                n: usize
            ) -> fmi3Status {
                unsafe { ffi::get_continuous_states::<M>(instance, values, n) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetNominalsOfContinuousStates(
                instance: fmi3Instance,
                values: *mut fmi3Float64,
                n: usize
            ) -> fmi3Status {
                unsafe { ffi::get_nominals_of_continuous_states::<M>(instance, values, n) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetNumberOfEventIndicators(
                instance: fmi3Instance,
                n: *mut usize
            ) -> fmi3Status {
                unsafe { ffi::get_number_of_event_indicators::<M>(instance, n) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetNumberOfContinuousStates(
                instance: fmi3Instance,
                n: *mut usize
            ) -> fmi3Status {
                unsafe { ffi::get_number_of_continuous_states::<M>(instance, n) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3EnterStepMode(
                instance: fmi3Instance
            ) -> fmi3Status {
                unsafe { ffi::unsupported::<M>(instance, "fmi3EnterStepMode", "this FMU has no event mode in Co-Simulation (hasEventMode=false): it is in step mode after initialization") }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetOutputDerivatives(
                instance: fmi3Instance,
                vr: *const fmi3ValueReference,
                nvr: usize,
                orders: *const fmi3Int32,
                values: *mut fmi3Float64,
                n_values: usize
            ) -> fmi3Status {
                unsafe { ffi::get_output_derivatives::<M>(instance, vr, nvr, orders, values, n_values) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3DoStep(
                instance: fmi3Instance,
                t: fmi3Float64,
                h: fmi3Float64,
                _no_set_prior: fmi3Boolean,
                event_handling_needed: *mut fmi3Boolean,
                terminate: *mut fmi3Boolean,
                early_return: *mut fmi3Boolean,
                last_successful_time: *mut fmi3Float64
            ) -> fmi3Status {
                unsafe { ffi::do_step::<M>(instance, t, h, event_handling_needed, terminate, early_return, last_successful_time) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3ActivateModelPartition(
                instance: fmi3Instance,
                _clock: fmi3ValueReference,
                _time: fmi3Float64
            ) -> fmi3Status {
                unsafe { ffi::unsupported::<M>(instance, "fmi3ActivateModelPartition", "this FMU offers no Scheduled Execution") }
            }
        }
    };
}
