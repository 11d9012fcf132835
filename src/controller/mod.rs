//! The controller core (SPEC sections 1-3).
