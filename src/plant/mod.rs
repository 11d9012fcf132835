//! The LTI plant core (SPEC section 6).
