//! `cargo run --release -p reliability --bin abuse -- --seed S --sequences N`
fn main() {
    let mut seed = 1u64;
    let mut sequences = 2000u64;
    let mut exclude_tiny_h = false;
    let args: Vec<String> = std::env::args().skip(1).collect();
    let mut it = args.iter();
    while let Some(a) = it.next() {
        match a.as_str() {
            "--seed" => seed = it.next().and_then(|v| v.parse().ok()).expect("--seed N"),
            "--exclude-tiny-h" => exclude_tiny_h = true,
            "--sequences" => {
                sequences = it
                    .next()
                    .and_then(|v| v.parse().ok())
                    .expect("--sequences N")
            }
            _ => {
                eprintln!("usage: abuse [--seed S] [--sequences N] [--exclude-tiny-h]");
                std::process::exit(2);
            }
        }
    }
    println!(
        "abuse harness: seed {seed}, {sequences} sequences{}",
        if exclude_tiny_h {
            " (h = 5e-324 excluded)"
        } else {
            ""
        }
    );
    if std::env::var("ETSMC_LIB_DIR").as_deref() == Ok("fmu") {
        println!(
            "libraries: the binaries inside {}/*.fmu",
            reliability::fmu_dir().display()
        );
    } else {
        println!("libraries: {}", reliability::lib_dir().display());
    }
    let t0 = std::time::Instant::now();
    let report = reliability::abuse::run_with(seed, sequences, exclude_tiny_h);
    report.print();
    println!("elapsed: {:.1} s", t0.elapsed().as_secs_f64());
    // Model Exchange instances (semantics section 10): their own state machine and calls.
    let t1 = std::time::Instant::now();
    println!("\nModel Exchange: seed {seed}, {} sequences", sequences / 2);
    let me = reliability::abuse_me::run(seed, sequences / 2);
    me.print();
    println!("elapsed: {:.1} s", t1.elapsed().as_secs_f64());
    if report.violation_count > 0 || report.fatal > 0 || me.violation_count > 0 || me.fatal > 0 {
        std::process::exit(1);
    }
}
