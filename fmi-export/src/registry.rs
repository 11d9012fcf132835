//! The C ABI's registry of live instances and FMU states, shared by the FMI 2.0 and the
//! FMI 3.0 entry points, and the pointer conversions both use.
//!
//! A component or an in-memory FMU state is only dereferenced if this library allocated it
//! and has not freed it: two registries of live addresses (with the type they hold) are
//! checked before any dereference. The type is that of the front end's component
//! (`Component<fmi2 instance>` or `Component<fmi3 instance>`), so that a component of one
//! version passed to the other, or a state passed as a component, is refused.

use std::any::TypeId;
use std::collections::BTreeMap;
use std::ffi::{CStr, c_char, c_void};
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};

/// Live addresses this library handed out, each with the type behind it.
type Registry = Mutex<BTreeMap<usize, TypeId>>;

/// The live components (`Box<Component<_>>`).
static LIVE_INSTANCES: Registry = Mutex::new(BTreeMap::new());
/// The live in-memory FMU states.
static LIVE_STATES: Registry = Mutex::new(BTreeMap::new());

fn lock(registry: &'static Registry) -> std::sync::MutexGuard<'static, BTreeMap<usize, TypeId>> {
    registry
        .lock()
        .unwrap_or_else(|poisoned| poisoned.into_inner())
}

/// Whether `ptr` is a live allocation of this library holding a `T`.
fn is_live<T: 'static>(registry: &'static Registry, ptr: *const c_void) -> bool {
    !ptr.is_null() && lock(registry).get(&(ptr as usize)) == Some(&TypeId::of::<T>())
}

/// Slots of the lock-free cache of live components.
const LIVE_SLOTS: usize = 64;

/// A cache of [`LIVE_INSTANCES`] on the path of every call: each slot holds 0 or the address
/// of a live component of this library, by address bits. Slots are only filled and cleared
/// under the registry's lock, by the lookup that found the address live and by
/// [`free_component`], so a slot never holds a freed address. (A process-wide array of
/// atomics, not a thread-local: in a shared library, a thread-local costs a `__tls_get_addr`
/// call.)
static LIVE_SLOT: [AtomicUsize; LIVE_SLOTS] = [const { AtomicUsize::new(0) }; LIVE_SLOTS];

fn live_slot(address: usize) -> &'static AtomicUsize {
    &LIVE_SLOT[(address >> 4 ^ address >> 10) % LIVE_SLOTS]
}

/// What a component points to: the front end's instance behind a header that names its
/// type, at the same offset for every instance type (`repr(C)`), so that a cached address
/// can be checked for the type without knowing it.
#[repr(C)]
struct Component<I> {
    instance_type: TypeId,
    instance: I,
}

/// Whether `ptr` is a live component of this library holding an `I`: one atomic load and
/// a type compare when cached, else the registry (which then caches it).
#[inline]
fn is_live_component<I: 'static>(ptr: *const c_void) -> bool {
    let address = ptr as usize;
    if address != 0 && live_slot(address).load(Ordering::Acquire) == address {
        // SAFETY: the slot holds only live components of this library (see `LIVE_SLOT`),
        // each a `Box<Component<_>>` whose first field is its type.
        return unsafe { *(ptr as *const TypeId) } == TypeId::of::<Component<I>>();
    }
    is_live_component_uncached::<I>(ptr)
}

/// The registry lookup of [`is_live_component`] on a cache miss; caches a live answer.
#[cold]
#[inline(never)]
fn is_live_component_uncached<I: 'static>(ptr: *const c_void) -> bool {
    let live = lock(&LIVE_INSTANCES);
    let found = !ptr.is_null() && live.get(&(ptr as usize)) == Some(&TypeId::of::<Component<I>>());
    if found {
        live_slot(ptr as usize).store(ptr as usize, Ordering::Release);
    }
    found
}

/// Boxes `value` and registers its address as live.
fn register<T: 'static>(registry: &'static Registry, value: T) -> *mut T {
    let ptr = Box::into_raw(Box::new(value));
    lock(registry).insert(ptr as usize, TypeId::of::<T>());
    ptr
}

/// Unregisters `ptr` if it is a live `T`, handing back ownership of its box.
fn unregister<T: 'static>(registry: &'static Registry, ptr: *mut c_void) -> Option<Box<T>> {
    let mut live = lock(registry);
    if ptr.is_null() || live.get(&(ptr as usize)) != Some(&TypeId::of::<T>()) {
        return None;
    }
    live.remove(&(ptr as usize));
    // Under the lock, as every fill: from here on no slot holds the freed address.
    let _ = live_slot(ptr as usize).compare_exchange(
        ptr as usize,
        0,
        Ordering::AcqRel,
        Ordering::Relaxed,
    );
    // SAFETY: the registry held this address for a `Box<T>` made by `register`, and
    // removing it under the lock makes this the only owner.
    Some(unsafe { Box::from_raw(ptr as *mut T) })
}

/// A new live component holding `instance`.
pub(crate) fn register_component<I: 'static>(instance: I) -> *mut c_void {
    let component = Component {
        instance_type: TypeId::of::<Component<I>>(),
        instance,
    };
    register(&LIVE_INSTANCES, component) as *mut c_void
}

/// Resolves a component to its instance, or None unless it is a live component holding an
/// `I` (nothing is read from a pointer that is not).
///
/// # Safety
/// The importer uses an instance from one thread at a time (FMI 2.0 and 3.0 both ask so):
/// the reference is the only one while the call runs.
pub(crate) unsafe fn component<'a, I: 'static>(ptr: *mut c_void) -> Option<&'a mut I> {
    if !is_live_component::<I>(ptr) {
        return None;
    }
    // SAFETY: a live box made by `register_component`.
    Some(unsafe { &mut (*(ptr as *mut Component<I>)).instance })
}

/// Frees a live component holding an `I`; a null, foreign, freed or double-freed pointer is
/// ignored without being read. A panic of the instance's drop is caught.
pub(crate) fn free_component<I: 'static>(ptr: *mut c_void) {
    if let Some(boxed) = unregister::<Component<I>>(&LIVE_INSTANCES, ptr) {
        let _ = catch_unwind(AssertUnwindSafe(move || drop(boxed)));
    }
}

/// A new live in-memory FMU state.
pub(crate) fn register_state<T: 'static>(state: T) -> *mut c_void {
    register(&LIVE_STATES, state) as *mut c_void
}

/// Resolves a live in-memory state holding a `T`, or None.
///
/// # Safety
/// As [`component`]: the importer does not use the state from another thread meanwhile.
pub(crate) unsafe fn state<'a, T: 'static>(ptr: *mut c_void) -> Option<&'a mut T> {
    if !is_live::<T>(&LIVE_STATES, ptr) {
        return None;
    }
    // SAFETY: the registry holds exactly the live boxes made by `register_state`.
    Some(unsafe { &mut *(ptr as *mut T) })
}

/// Unregisters a live state holding a `T` and hands it back; None unless live.
pub(crate) fn unregister_state<T: 'static>(ptr: *mut c_void) -> Option<Box<T>> {
    unregister::<T>(&LIVE_STATES, ptr)
}

/// The text of a caught panic.
pub(crate) fn panic_message(payload: &(dyn std::any::Any + Send)) -> String {
    if let Some(s) = payload.downcast_ref::<&str>() {
        (*s).to_string()
    } else if let Some(s) = payload.downcast_ref::<String>() {
        s.clone()
    } else {
        "unknown panic".to_string()
    }
}

/// A slice from a C array; None when the pointer is null but the count is not zero.
///
/// # Safety
/// A non-null `ptr` points to `n` elements (the FMI argument contract).
pub(crate) unsafe fn slice<'a, T>(ptr: *const T, n: usize) -> Option<&'a [T]> {
    if n == 0 {
        Some(&[])
    } else if ptr.is_null() {
        None
    } else {
        // SAFETY: the importer passes an array of n elements.
        Some(unsafe { std::slice::from_raw_parts(ptr, n) })
    }
}

/// As [`slice`], for an output array.
///
/// # Safety
/// As [`slice`].
pub(crate) unsafe fn slice_mut<'a, T>(ptr: *mut T, n: usize) -> Option<&'a mut [T]> {
    if n == 0 {
        Some(&mut [])
    } else if ptr.is_null() {
        None
    } else {
        // SAFETY: as for `slice`, for the output array.
        Some(unsafe { std::slice::from_raw_parts_mut(ptr, n) })
    }
}

/// A C string argument as UTF-8; None when null or not UTF-8.
///
/// # Safety
/// A non-null `s` is NUL-terminated.
pub(crate) unsafe fn c_str<'a>(s: *const c_char) -> Option<&'a str> {
    if s.is_null() {
        None
    } else {
        // SAFETY: the importer passes NUL-terminated strings.
        unsafe { CStr::from_ptr(s) }.to_str().ok()
    }
}
