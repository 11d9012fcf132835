//! The `pendulum` shared library: the FMI 2.0 entry points for
//! [`pendulum_model::PendulumFmu`] (its dimension is 2 whatever `FMU_STATE_DIM` says).

fmi_export::export_fmu!(pendulum_model::PendulumFmu, 2);
