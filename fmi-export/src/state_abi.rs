//! The FMU-state functions of the C ABI (get, set, free, serialized size, serialize,
//! deserialize), shared by both front ends: each version's instance says how it saves and
//! restores itself ([`SavesStates`]); the states live in the registry, typed by the
//! version's saved state, so that a state of the other version is refused.

use std::ffi::c_void;

use crate::instance::Status;
use crate::registry::{register_state, slice, slice_mut, state as saved, unregister_state};

/// What a front end's instance offers the FMU-state functions.
pub(crate) trait SavesStates {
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
    /// Reports an error and returns its status.
    fn fail(&mut self, message: &str) -> Status;
}

fn null_argument<I: SavesStates>(inst: &mut I, function: &str, what: &str) -> Status {
    inst.fail(&format!("{function}: {what} is a null pointer"))
}

fn not_a_state<I: SavesStates>(inst: &mut I, function: &str) -> Status {
    inst.fail(&format!(
        "{function}: the state is null, already freed, or not from this FMU"
    ))
}

/// Get*FMUstate: a new state, or the one `*state` points to overwritten.
///
/// # Safety
/// A non-null `state` points to a state handle (the FMI argument contract).
pub(crate) unsafe fn get<I: SavesStates>(
    inst: &mut I,
    function: &str,
    state: *mut *mut c_void,
) -> Status {
    if state.is_null() {
        return null_argument(inst, function, I::STATE_ARGUMENT);
    }
    // SAFETY: non-null, per the contract.
    let existing = unsafe { *state };
    if !existing.is_null() {
        // SAFETY: the importer does not use the state from another thread meanwhile.
        let Some(saved) = (unsafe { saved::<I::Saved>(existing) }) else {
            return inst.fail(&format!(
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
}

/// Set*FMUstate.
pub(crate) fn set<I: SavesStates>(inst: &mut I, function: &str, state: *mut c_void) -> Status {
    // SAFETY: the importer does not use the state from another thread meanwhile.
    match unsafe { saved::<I::Saved>(state) } {
        Some(saved) => inst.restore(saved),
        None => not_a_state(inst, function),
    }
}

/// Free*FMUstate: freeing nothing is a no-op.
///
/// # Safety
/// A non-null `state` points to a state handle.
pub(crate) unsafe fn free<I: SavesStates>(
    inst: &mut I,
    function: &str,
    state: *mut *mut c_void,
) -> Status {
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
}

/// Serialized*FMUstateSize.
///
/// # Safety
/// A non-null `size` points to a writable `usize`.
pub(crate) unsafe fn size<I: SavesStates>(
    inst: &mut I,
    function: &str,
    state: *mut c_void,
    size: *mut usize,
) -> Status {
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
}

/// Serialize*FMUstate into the importer's buffer of `size` bytes.
///
/// # Safety
/// A non-null `bytes` points to `size` writable bytes.
pub(crate) unsafe fn serialize<I: SavesStates>(
    inst: &mut I,
    function: &str,
    state: *mut c_void,
    bytes: *mut u8,
    size: usize,
) -> Status {
    if let Err(s) = inst.check_state_call(function) {
        return s;
    }
    // SAFETY: the importer does not use the state from another thread meanwhile.
    let Some(saved) = (unsafe { saved::<I::Saved>(state) }) else {
        return not_a_state(inst, function);
    };
    let data = inst.serialize(saved);
    if data.len() != size {
        return inst.fail(&format!(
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
}

/// DeSerialize*FMUstate into a new state.
///
/// # Safety
/// A non-null `bytes` points to `size` bytes, a non-null `state` to a state handle.
pub(crate) unsafe fn deserialize<I: SavesStates>(
    inst: &mut I,
    function: &str,
    bytes: *const u8,
    size: usize,
    state: *mut *mut c_void,
) -> Status {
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
}
