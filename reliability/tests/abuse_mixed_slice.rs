//! A seeded slice of the mixed abuse harness (Co-Simulation and Model Exchange instances in
//! one sequence, calls and states across the interfaces): no violation, no caught panic.
#[test]
fn abuse_mixed_interfaces_slice() {
    let mut total = 0;
    let mut refused_states = 0;
    for seed in [31u64, 32] {
        let report = reliability::abuse_mixed::run(seed, 300);
        total += report.calls;
        refused_states += report
            .histogram
            .get("fmi2SetFMUstate (other interface)")
            .and_then(|h| h.get("Error"))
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
    assert!(total > 10_000, "{total} calls");
    assert!(
        refused_states > 50,
        "{refused_states} states set across the interfaces"
    );
}
