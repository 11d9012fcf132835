//! Seeded slices of the four abuse harnesses (Co-Simulation, Model Exchange, both
//! interfaces mixed, FMI 3.0): no invariant violation, no caught panic, and enough happened.

use std::sync::Mutex;

use reliability::harness::Report;

/// The slices run one at a time: the libraries' registries of live instances and states are
/// the process's, so a harness calling a component or state it freed could otherwise reach
/// one that another harness's thread has just been given at that address, and count its
/// success as a violation.
static ONE_AT_A_TIME: Mutex<()> = Mutex::new(());

/// Runs `sequences` sequences of each seed; panics with the report on any violation, and
/// unless more than 10,000 calls were made and `(function, status)` was counted more than
/// `at_least` times.
fn slice(
    run: fn(u64, u64) -> Report,
    seeds: [u64; 2],
    sequences: u64,
    count: (&str, &str),
    at_least: u64,
) {
    let _turn = ONE_AT_A_TIME.lock().unwrap_or_else(|e| e.into_inner());
    let (mut calls, mut counted) = (0, 0);
    for seed in seeds {
        let report = run(seed, sequences);
        calls += report.calls;
        counted += report
            .histogram
            .get(count.0)
            .and_then(|h| h.get(count.1))
            .copied()
            .unwrap_or(0);
        if !report.clean() {
            report.print();
            panic!(
                "seed {seed}: {} violations, {} caught panics",
                report.violation_count, report.fatal
            );
        }
    }
    assert!(calls > 10_000, "{calls} calls");
    assert!(
        counted > at_least,
        "{counted} times {} returned {}",
        count.0,
        count.1
    );
}

#[test]
fn co_simulation_slice() {
    slice(
        reliability::abuse::run,
        [11, 12],
        400,
        ("fmi2DoStep", "OK"),
        1_000,
    );
}

#[test]
fn model_exchange_slice() {
    slice(
        reliability::abuse_me::run,
        [21, 22],
        300,
        ("fmi2NewDiscreteStates", "OK"),
        100,
    );
}

#[test]
fn mixed_interfaces_slice() {
    let states_set_across = ("fmi2SetFMUstate (other interface)", "Error");
    slice(
        reliability::abuse_mixed::run,
        [31, 32],
        300,
        states_set_across,
        50,
    );
}

#[test]
fn fmi3_slice() {
    slice(
        reliability::abuse3::run,
        [41, 42],
        300,
        ("fmi3* (FMI 2.0 component)", "Error"),
        50,
    );
    // configuration mode, step mode and event mode were all reached
    let _turn = ONE_AT_A_TIME.lock().unwrap_or_else(|e| e.into_inner());
    let report = reliability::abuse3::run(43, 300);
    for (f, at_least) in [
        ("fmi3ExitConfigurationMode", 50),
        ("fmi3DoStep", 200),
        ("fmi3UpdateDiscreteStates", 50),
        ("fmi3SetFMUState (freed state)", 0),
    ] {
        let ok = report.histogram.get(f).and_then(|h| h.get("OK")).copied();
        let error = report
            .histogram
            .get(f)
            .and_then(|h| h.get("Error"))
            .copied();
        let counted = if f.contains("freed") { error } else { ok };
        assert!(
            counted.unwrap_or(0) > at_least,
            "{f}: {:?}",
            report.histogram.get(f)
        );
    }
    assert!(report.clean());
}
