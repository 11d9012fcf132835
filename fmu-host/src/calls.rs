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
