//! A small seeded slice of the abuse harness: no invariant violation, no caught panic.
#[test]
fn abuse_slice() {
    let mut total = 0;
    for seed in [11u64, 12] {
        let report = reliability::abuse::run(seed, 400);
        total += report.calls;
        if report.violation_count > 0 || report.fatal > 0 {
            report.print();
            panic!(
                "seed {seed}: {} violations, {} caught panics",
                report.violation_count, report.fatal
            );
        }
    }
    assert!(total > 10_000);
}
