//! Seeded slices of the three abuse harnesses (Co-Simulation, Model Exchange, both
//! interfaces mixed): no invariant violation, no caught panic, and enough happened.

use reliability::harness::Report;

/// Runs `sequences` sequences of each seed; panics with the report on any violation.
/// Returns the total calls and the total count of `(function, status)`.
fn slice(
    run: fn(u64, u64) -> Report,
    seeds: [u64; 2],
    sequences: u64,
    count: (&str, &str),
) -> (u64, u64) {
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
    (calls, counted)
}

#[test]
fn co_simulation_slice() {
    let (calls, steps) = slice(reliability::abuse::run, [11, 12], 400, ("fmi2DoStep", "OK"));
    assert!(calls > 10_000, "{calls} calls");
    assert!(steps > 1_000, "{steps} steps");
}

#[test]
fn model_exchange_slice() {
    let (calls, events) = slice(
        reliability::abuse_me::run,
        [21, 22],
        300,
        ("fmi2NewDiscreteStates", "OK"),
    );
    assert!(calls > 10_000, "{calls} calls");
    assert!(events > 100, "{events} event updates");
}

#[test]
fn mixed_interfaces_slice() {
    let (calls, refused) = slice(
        reliability::abuse_mixed::run,
        [31, 32],
        300,
        ("fmi2SetFMUstate (other interface)", "Error"),
    );
    assert!(calls > 10_000, "{calls} calls");
    assert!(refused > 50, "{refused} states set across the interfaces");
}
