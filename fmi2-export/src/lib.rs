pub use fmi_sys;
