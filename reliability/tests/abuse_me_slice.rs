//! A seeded slice of the Model Exchange abuse harness: no invariant violation, no caught panic.
#[test]
fn abuse_model_exchange_slice() {
    let mut total = 0;
    let mut deep = 0;
    for seed in [21u64, 22] {
        let report = reliability::abuse_me::run(seed, 300);
        total += report.calls;
        deep += report
            .histogram
            .get("fmi2NewDiscreteStates")
            .and_then(|h| h.get("OK"))
            .copied()
            .unwrap_or(0);
        if report.violation_count > 0 || report.fatal > 0 {
            report.print();
            panic!(
                "seed {seed}: {} violations, {} caught panics",
                report.violation_count, report.fatal
            );
        }
    }
    assert!(total > 10_000, "{total} calls");
    assert!(deep > 100, "{deep} event updates");
}
