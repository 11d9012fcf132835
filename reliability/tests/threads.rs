//! N = 4 instances of each FMU stepped concurrently in N threads give results
//! bit-identical to the same runs done one after another.
use reliability::sim::Coupled;

fn run(i: usize) -> Vec<u64> {
    // Different trigger modes and couplings per run, so that the runs differ.
    let mut sim = Coupled::new(
        &format!("thread{i}"),
        Some(1 + (i % 4) as i32),
        i.is_multiple_of(2),
    );
    let mut out = Vec::new();
    for _ in 0..3000 {
        let v = sim.step(1e-3).expect("step");
        out.extend(reliability::bits(&v));
    }
    out
}

#[test]
fn concurrent_runs_equal_sequential_runs() {
    const N: usize = 4;
    let sequential: Vec<Vec<u64>> = (0..N).map(run).collect();
    let handles: Vec<_> = (0..N).map(|i| std::thread::spawn(move || run(i))).collect();
    let concurrent: Vec<Vec<u64>> = handles.into_iter().map(|h| h.join().unwrap()).collect();
    for i in 0..N {
        assert!(
            sequential[i] == concurrent[i],
            "run {i} differs between threads and sequence"
        );
    }
    assert!(
        sequential[0] != sequential[1],
        "runs should differ between modes"
    );
}
