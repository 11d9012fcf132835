//! semantics section 1 constants against hand computation, the defaults of semantics section 5, and parameter
//! validation (every rule names its parameter).

use etsmc::controller::{Constants, Parameters, TriggerMode};
use etsmc::linear_model::LinearModel;
use nalgebra::{DMatrix, DVector};

fn close(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol * (1.0 + b.abs())
}

/// ||A|| for A = [[0, 0.5], [-15, -0.5]]: A^T A = [[225, 7.5], [7.5, 0.5]], whose largest
/// eigenvalue is (225.5 + sqrt(225.5^2 - 4 * 56.25)) / 2.
fn norm_a_va() -> f64 {
    let lmax = (225.5 + (225.5f64 * 225.5 - 4.0 * 56.25).sqrt()) / 2.0;
    lmax.sqrt()
}

#[test]
fn section_va_constants_by_hand() {
    let c = Constants::new(&Parameters::section_va(2)).unwrap();
    // CB = 0.8 * 0 + 1.5 * 0.02
    assert!(close(c.cb, 0.03, 1e-15));
    // CA = [1.5 * -15, 0.8 * 0.5 + 1.5 * -0.5]
    assert!(close(c.ca[0], -22.5, 1e-15) && close(c.ca[1], -0.35, 1e-15));
    // CAA = [-0.35 * -15, -22.5 * 0.5 + -0.35 * -0.5] = [5.25, -11.075]; kx = CAA + 20 CA
    assert!(close(c.kx[0], -444.75, 1e-14) && close(c.kx[1], -18.075, 1e-14));
    // ku = CAB + 20 CB = -0.35 * 0.02 + 0.6
    assert!(close(c.ku, 0.593, 1e-14));
    // sx = CA + 20 C
    assert!(close(c.sx[0], -6.5, 1e-14) && close(c.sx[1], 29.65, 1e-14));
    let na = norm_a_va();
    assert!(close(c.norm_a, na, 1e-13), "{} vs {na}", c.norm_a);
    assert!(close(c.norm_c, 1.7, 1e-15));
    assert!(close(c.g, na * na + 20.0 * na, 1e-13));
    assert!(close(c.rho1_gain, na + 20.0 * 1.7, 1e-13));
    assert!(close(c.beta1, 1.0 / na, 1e-13));
    assert!(close(c.s_band, 1.0 / na, 1e-13));
}

#[test]
fn spring_mass_damper_constants_by_hand() {
    let c = Constants::new(&Parameters::spring_mass_damper()).unwrap();
    assert!(close(c.cb, 0.0085, 1e-14));
    // CA = [8.5 * -30, 1 + 8.5 * -0.65]
    assert!(close(c.ca[0], -255.0, 1e-14) && close(c.ca[1], -4.525, 1e-14));
    // sx = CA + 0.05 C
    assert!(close(c.sx[0], -254.95, 1e-14) && close(c.sx[1], -4.1, 1e-14));
    // CAB = -4.525e-3, ku = CAB + 0.05 CB
    assert!(close(c.ku, -4.525e-3 + 0.05 * 0.0085, 1e-13));
}

#[test]
fn defaults_match_the_spec() {
    let p = Parameters::section_va(2);
    assert_eq!(p.model, LinearModel::section_va(2));
    assert_eq!(
        (p.lambda, p.k, p.beta, p.rho, p.epsilon, p.gamma, p.theta),
        (20.0, 50.0, 0.1, 50.0, 0.5, 1.0, 0.5)
    );
    assert_eq!(p.trigger, TriggerMode::EstimateSampling);
    assert_eq!((p.sample_period, p.tau_min, p.u_start), (0.0, 1e-3, 0.0));
    assert!(!p.start_on_surface);
    assert_eq!(p.estimator_tolerance, 1e-10);
    assert_eq!(p, Parameters::default());

    let p1 = Parameters::section_va(1);
    assert_eq!(p1.model, LinearModel::section_va(1));
    p1.validate().unwrap();
    let p4 = Parameters::section_va(4);
    assert_eq!(p4.model, LinearModel::section_va(4));
    let c4 = Constants::new(&p4).unwrap();
    assert!(close(c4.cb, 0.03, 1e-15));

    let s = Parameters::spring_mass_damper();
    assert!(s.start_on_surface);
    assert_eq!(
        (s.gamma, s.lambda, s.beta, s.rho, s.epsilon, s.k, s.theta),
        (0.1, 0.05, 2.0, 5.0, 1e-5, 0.001, 0.5)
    );
}

#[test]
fn trigger_mode_enumeration() {
    for (i, m) in TriggerMode::ALL.into_iter().enumerate() {
        assert_eq!(m as i32, i as i32 + 1);
        assert_eq!(TriggerMode::from_i32(m as i32), Some(m));
    }
    assert_eq!(TriggerMode::from_i32(0), None);
    assert_eq!(TriggerMode::from_i32(5), None);
    let names: Vec<_> = TriggerMode::ALL.iter().map(|m| m.name()).collect();
    assert_eq!(
        names,
        [
            "periodic",
            "outputSampling",
            "estimateSampling",
            "intermittent"
        ]
    );
}

fn rejects(p: Parameters, parameter: &str, fragment: &str) {
    let err = p.validate().expect_err(parameter);
    assert_eq!(err.parameter, parameter, "{err}");
    let text = err.to_string();
    assert!(text.contains(parameter), "{text}");
    assert!(text.contains(fragment), "{text} lacks {fragment}");
    assert_eq!(Constants::new(&p).unwrap_err(), err);
}

#[test]
fn bad_parameters_name_the_parameter() {
    let d = Parameters::section_va;
    rejects(
        Parameters {
            model: LinearModel {
                c: DVector::from_column_slice(&[1.0, 0.0]),
                ..d(2).model
            },
            ..d(2)
        },
        "C",
        "CB = C B = 0",
    );
    rejects(
        Parameters {
            epsilon: -1.0,
            ..d(2)
        },
        "epsilon",
        "epsilon = -1 must be > 0",
    );
    rejects(
        Parameters {
            epsilon: 0.0,
            ..d(2)
        },
        "epsilon",
        "> 0",
    );
    rejects(Parameters { rho: 0.0, ..d(2) }, "rho", "> 0");
    rejects(
        Parameters {
            gamma: -1.0,
            ..d(2)
        },
        "gamma",
        "> 0",
    );
    rejects(Parameters { theta: 0.0, ..d(2) }, "theta", "> 0");
    rejects(Parameters { beta: -0.1, ..d(2) }, "beta", ">= 0");
    rejects(Parameters { k: -1.0, ..d(2) }, "K", ">= 0");
    rejects(
        Parameters {
            sample_period: -1.0,
            ..d(2)
        },
        "samplePeriod",
        ">= 0",
    );
    rejects(
        Parameters {
            tau_min: -1e-3,
            ..d(2)
        },
        "tauMin",
        ">= 0",
    );
    rejects(
        Parameters {
            estimator_tolerance: 0.0,
            ..d(2)
        },
        "estimatorTolerance",
        "> 0",
    );
    rejects(
        Parameters {
            estimator_tolerance: f64::NAN,
            ..d(2)
        },
        "estimatorTolerance",
        "finite",
    );
    rejects(
        Parameters {
            lambda: f64::INFINITY,
            ..d(2)
        },
        "lambda",
        "finite",
    );
    rejects(
        Parameters {
            u_start: f64::NAN,
            ..d(2)
        },
        "uStart",
        "finite",
    );
    let mut a = d(2).model.a;
    a[(1, 0)] = f64::NAN;
    rejects(
        Parameters {
            model: LinearModel { a, ..d(2).model },
            ..d(2)
        },
        "A",
        "A[2,1] = NaN must be finite",
    );
    rejects(
        Parameters {
            model: LinearModel {
                b: DVector::from_column_slice(&[0.0, f64::INFINITY]),
                ..d(2).model
            },
            ..d(2)
        },
        "B",
        "B[2]",
    );
    rejects(
        Parameters {
            model: LinearModel {
                b: DVector::from_column_slice(&[0.0, 0.02, 0.0]),
                ..d(2).model
            },
            ..d(2)
        },
        "B",
        "n = 2",
    );
    rejects(
        Parameters {
            model: LinearModel {
                c: DVector::from_column_slice(&[1.0]),
                ..d(2).model
            },
            ..d(2)
        },
        "C",
        "n = 2",
    );
    rejects(
        Parameters {
            model: LinearModel {
                a: DMatrix::zeros(2, 3),
                ..d(2).model
            },
            ..d(2)
        },
        "A",
        "square",
    );
    rejects(
        Parameters {
            model: LinearModel {
                a: DMatrix::zeros(2, 2),
                ..d(2).model
            },
            ..d(2)
        },
        "A",
        "||A|| = 0",
    );
    rejects(d(0), "A", "at least 1");
    // beta = 0 and K = 0 are allowed.
    Parameters {
        beta: 0.0,
        k: 0.0,
        ..d(2)
    }
    .validate()
    .unwrap();
}
