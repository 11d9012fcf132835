//! The shape of an unchecked call of either version: `name(args) [precondition] =>
//! fmiFunction(C arguments)`
//! defines `Instance::name(&self, args) -> Status`, which asserts the precondition (the
//! slices' lengths agree: a C function reads as many values as it is told) and passes the
//! component and the C arguments on as they are.

macro_rules! status_calls {
    ($($name:ident($($arg:ident: $ty:ty),*) $([$pre:expr])? => $c:ident($($c_arg:expr),*);)*) => {$(
        #[inline]
        pub fn $name(&self, $($arg: $ty),*) -> Status {
            $(assert!($pre, concat!(stringify!($name), ": slices of different lengths"));)?
            // SAFETY: FMI calls take any component and state pointer (the FMU checks them);
            // the value pointers are the slices' own, with their lengths.
            unsafe { self.table().$c(self.c, $($c_arg),*) }
        }
    )*};
}

/// The getter and setter of each value type: `value_calls! { counting: get, set: T => fmiGet,
/// fmiSet; ... }` defines `get(vrs, out: &mut [T])` and `set(vrs, vals: &[T])` through
/// [`status_calls!`]. `one_value_per_reference` (FMI 2.0): the slices' lengths must agree;
/// `values_counted` (FMI 3.0): the number of values is passed too, whatever the value
/// references hold.
macro_rules! value_calls {
    (one_value_per_reference: $($get:ident, $set:ident: $t:ty => $c_get:ident, $c_set:ident;)*) => {
        status_calls! {$(
            $get(vrs: &[u32], out: &mut [$t]) [vrs.len() == out.len()]
                => $c_get(vrs.as_ptr(), vrs.len(), out.as_mut_ptr());
            $set(vrs: &[u32], vals: &[$t]) [vrs.len() == vals.len()]
                => $c_set(vrs.as_ptr(), vrs.len(), vals.as_ptr());
        )*}
    };
    (values_counted: $($get:ident, $set:ident: $t:ty => $c_get:ident, $c_set:ident;)*) => {
        status_calls! {$(
            $get(vrs: &[u32], out: &mut [$t])
                => $c_get(vrs.as_ptr(), vrs.len(), out.as_mut_ptr(), out.len());
            $set(vrs: &[u32], vals: &[$t])
                => $c_set(vrs.as_ptr(), vrs.len(), vals.as_ptr(), vals.len());
        )*}
    };
}

/// The FMU-state calls that hand out a state or bytes, alike in both versions but for the
/// names: `fmu_state_calls!(Get, SerializedSize, Serialize, Deserialize, byte type)` defines
/// `get_fmu_state`, `serialize_fmu_state` (the size, then the bytes) and
/// `deserialize_fmu_state`, each passing its arguments on unchecked.
macro_rules! fmu_state_calls {
    ($get:ident, $size:ident, $serialize:ident, $deserialize:ident, $byte:ty) => {
        /// A new FMU state of the instance now.
        pub fn get_fmu_state(&self) -> (Status, FmuState) {
            let mut s: FmuState = std::ptr::null_mut();
            // SAFETY: a pointer to a state variable the FMU writes.
            let st = unsafe { self.table().$get(self.c, &mut s) };
            (st, s)
        }

        /// The serialized size of `s`, then its bytes.
        pub fn serialize_fmu_state(&self, s: FmuState) -> (Status, Vec<u8>) {
            let mut size = 0usize;
            // SAFETY: FMI calls take any state pointer (the FMU checks it); size is written
            // by the FMU.
            let st = unsafe { self.table().$size(self.c, s, &mut size) };
            if st != $crate::status::OK {
                return (st, Vec::new());
            }
            let mut bytes = vec![0u8; size];
            // SAFETY: a buffer of the size the FMU asked for.
            let st = unsafe {
                self.table()
                    .$serialize(self.c, s, bytes.as_mut_ptr() as *mut $byte, size)
            };
            (st, bytes)
        }

        /// A new FMU state from `bytes`.
        pub fn deserialize_fmu_state(&self, bytes: &[u8]) -> (Status, FmuState) {
            let mut s: FmuState = std::ptr::null_mut();
            // SAFETY: a byte slice and its length; the FMU writes the new state.
            let st = unsafe {
                self.table().$deserialize(
                    self.c,
                    bytes.as_ptr() as *const $byte,
                    bytes.len(),
                    &mut s,
                )
            };
            (st, s)
        }
    };
}
