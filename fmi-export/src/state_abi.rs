//! The FMU-state functions of the C ABI (get, set, free, serialized size, serialize,
//! deserialize), shared by both front ends: each version's instance says how it saves and
//! restores itself ([`crate::state_abi::SavesStates`]); the states live in the registry,
//! typed by the version's saved state, so that a state of the other version is refused.
//! Each function is the whole entry point: it looks the instance up and runs inside
//! `catch_unwind` ([`crate::entry::with_instance`]).

use std::ffi::c_void;

use crate::entry::{CStatus, FrontEnd, null_argument, with_instance};
use crate::instance::Status;
use crate::registry::{register_state, slice, slice_mut, state as saved, unregister_state};

/// What a front end's instance offers the FMU-state functions.
pub trait SavesStates {
    type Saved: 'static;
    /// The version's name of the state argument (`FMUstate`, `FMUState`).
    const STATE_ARGUMENT: &'static str;
    /// The version's name of the serialized-size function.
    const SIZE_FUNCTION: &'static str;

    /// Checks that an FMU-state function may be called now.
    fn check_state_call(&mut self, function: &str) -> Result<(), Status>;
    fn save(&mut self) -> Result<Self::Saved, Status>;
    /// Overwrites a saved state with the instance's state now.
    fn save_into(&mut self, saved: &mut Self::Saved) -> Status;
    fn restore(&mut self, saved: &Self::Saved) -> Status;
    fn serialize(&self, saved: &Self::Saved) -> Vec<u8>;
    fn deserialize(&mut self, bytes: &[u8]) -> Result<Self::Saved, Status>;
}

fn not_a_state<I: FrontEnd>(inst: &mut I, function: &str) -> Status {
    inst.core().fail(&format!(
        "{function}: the state is null, already freed, or not from this FMU"
    ))
}
/// Get*FMUstate: a new state, or the one `*state` points to overwritten.
///
/// # Safety
/// As [`with_instance`]; a non-null `state` points to a state handle (the FMI argument
/// contract).
pub unsafe fn get<I: FrontEnd>(c: *mut c_void, function: &str, state: *mut *mut c_void) -> CStatus {
    let call = |inst: &mut I| {
        if state.is_null() {
            return null_argument(inst, function, I::STATE_ARGUMENT);
        }
        // SAFETY: non-null, per the contract.
        let existing = unsafe { *state };
        if !existing.is_null() {
            // SAFETY: the importer does not use the state from another thread meanwhile.
            let Some(saved) = (unsafe { saved::<I::Saved>(existing) }) else {
                return inst.core().fail(&format!(
                    "{function}: *{} is not a state of this FMU (pass NULL for a new one)",
                    I::STATE_ARGUMENT
                ));
            };
            return inst.save_into(saved);
        }
        match inst.save() {
            Ok(snapshot) => {
                // SAFETY: as above.
                unsafe { *state = register_state(snapshot) };
                Status::Ok
            }
            Err(s) => s,
        }
    };
    // SAFETY: forwarded contract.
    unsafe { with_instance::<I>(c, function, call) }
}

/// Set*FMUstate.
///
/// # Safety
/// As [`with_instance`].
pub unsafe fn set<I: FrontEnd>(c: *mut c_void, function: &str, state: *mut c_void) -> CStatus {
    let call = |inst: &mut I| {
        // SAFETY: the importer does not use the state from another thread meanwhile.
        match unsafe { saved::<I::Saved>(state) } {
            Some(saved) => inst.restore(saved),
            None => not_a_state(inst, function),
        }
    };
    // SAFETY: forwarded contract.
    unsafe { with_instance::<I>(c, function, call) }
}

/// Free*FMUstate: freeing nothing is a no-op.
///
/// # Safety
/// As [`with_instance`]; a non-null `state` points to a state handle.
pub unsafe fn free<I: FrontEnd>(
    c: *mut c_void,
    function: &str,
    state: *mut *mut c_void,
) -> CStatus {
    let call = |inst: &mut I| {
        if let Err(s) = inst.check_state_call(function) {
            return s;
        }
        // SAFETY: non-null, per the contract.
        if state.is_null() || unsafe { (*state).is_null() } {
            return Status::Ok;
        }
        // SAFETY: as above.
        if unregister_state::<I::Saved>(unsafe { *state }).is_none() {
            return not_a_state(inst, function);
        }
        // SAFETY: as above.
        unsafe { *state = std::ptr::null_mut() };
        Status::Ok
    };
    // SAFETY: forwarded contract.
    unsafe { with_instance::<I>(c, function, call) }
}

/// Serialized*FMUstateSize.
///
/// # Safety
/// As [`with_instance`]; a non-null `size` points to a writable `usize`.
pub unsafe fn size<I: FrontEnd>(
    c: *mut c_void,
    function: &str,
    state: *mut c_void,
    size: *mut usize,
) -> CStatus {
    let call = |inst: &mut I| {
        if let Err(s) = inst.check_state_call(function) {
            return s;
        }
        if size.is_null() {
            return null_argument(inst, function, "size");
        }
        // SAFETY: the importer does not use the state from another thread meanwhile.
        match unsafe { saved::<I::Saved>(state) } {
            Some(saved) => {
                // SAFETY: non-null, per the contract.
                unsafe { *size = inst.serialize(saved).len() };
                Status::Ok
            }
            None => not_a_state(inst, function),
        }
    };
    // SAFETY: forwarded contract.
    unsafe { with_instance::<I>(c, function, call) }
}

/// Serialize*FMUstate into the importer's buffer of `size` bytes.
///
/// # Safety
/// As [`with_instance`]; a non-null `bytes` points to `size` writable bytes.
pub unsafe fn serialize<I: FrontEnd>(
    c: *mut c_void,
    function: &str,
    state: *mut c_void,
    bytes: *mut u8,
    size: usize,
) -> CStatus {
    let call = |inst: &mut I| {
        if let Err(s) = inst.check_state_call(function) {
            return s;
        }
        // SAFETY: the importer does not use the state from another thread meanwhile.
        let Some(saved) = (unsafe { saved::<I::Saved>(state) }) else {
            return not_a_state(inst, function);
        };
        let data = inst.serialize(saved);
        if data.len() != size {
            return inst.core().fail(&format!(
                "{function}: size {size} does not match {} ({})",
                I::SIZE_FUNCTION,
                data.len()
            ));
        }
        // SAFETY: per the contract.
        let Some(out) = (unsafe { slice_mut(bytes, size) }) else {
            return null_argument(inst, function, "serializedState");
        };
        out.copy_from_slice(&data);
        Status::Ok
    };
    // SAFETY: forwarded contract.
    unsafe { with_instance::<I>(c, function, call) }
}

/// DeSerialize*FMUstate into a new state.
///
/// # Safety
/// As [`with_instance`]; a non-null `bytes` points to `size` bytes, a non-null `state` to a
/// state handle.
pub unsafe fn deserialize<I: FrontEnd>(
    c: *mut c_void,
    function: &str,
    bytes: *const u8,
    size: usize,
    state: *mut *mut c_void,
) -> CStatus {
    let call = |inst: &mut I| {
        if state.is_null() {
            return null_argument(inst, function, I::STATE_ARGUMENT);
        }
        // SAFETY: per the contract.
        let Some(data) = (unsafe { slice(bytes, size) }) else {
            return null_argument(inst, function, "serializedState");
        };
        match inst.deserialize(data) {
            Ok(snapshot) => {
                // SAFETY: non-null, per the contract.
                unsafe { *state = register_state(snapshot) };
                Status::Ok
            }
            Err(s) => s,
        }
    };
    // SAFETY: forwarded contract.
    unsafe { with_instance::<I>(c, function, call) }
}
