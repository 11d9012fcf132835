//! What the `packaging` command writes (`src/main.rs`): the list of FMUs ([`fmus`]), their
//! archives, documentation pages, the README's interface tables and the closed loop's SSP
//! archive, all from the models' descriptions.

pub mod archive;
pub mod documentation;
pub mod fmus;
pub mod interface;
pub mod ssp;
