//! `cargo run --release -p reliability --bin abuse -- --seed S --sequences N [--harness H]`
//!
//! Runs the Co-Simulation harness (N sequences), the Model Exchange one (N / 2), the mixed
//! one (N / 2) and the FMI 3.0 one (N), or only the one `--harness cs|me|mixed|fmi3` names
//! (N sequences).
use reliability::harness::Report;

fn main() {
    let mut seed = 1u64;
    let mut sequences = 2000u64;
    let mut exclude_tiny_h = false;
    let mut only: Option<String> = None;
    let args: Vec<String> = std::env::args().skip(1).collect();
    let mut it = args.iter();
    let usage = || -> ! {
        eprintln!(
            "usage: abuse [--seed S] [--sequences N] [--harness cs|me|mixed|fmi3] [--exclude-tiny-h]"
        );
        std::process::exit(2);
    };
    while let Some(a) = it.next() {
        match a.as_str() {
            "--seed" => {
                seed = it
                    .next()
                    .and_then(|v| v.parse().ok())
                    .unwrap_or_else(|| usage())
            }
            "--exclude-tiny-h" => exclude_tiny_h = true,
            "--sequences" => {
                sequences = it
                    .next()
                    .and_then(|v| v.parse().ok())
                    .unwrap_or_else(|| usage())
            }
            "--harness" => match it.next().map(String::as_str) {
                Some(h @ ("cs" | "me" | "mixed" | "fmi3")) => only = Some(h.to_string()),
                _ => usage(),
            },
            _ => usage(),
        }
    }
    if std::env::var("ETSMC_LIB_DIR").as_deref() == Ok("fmu") {
        println!(
            "libraries: the binaries inside {}/*.fmu",
            reliability::fmu_dir().display()
        );
    } else {
        println!("libraries: {}", reliability::lib_dir().display());
    }
    let share = |name: &str| match &only {
        None if name == "cs" || name == "fmi3" => Some(sequences),
        None => Some(sequences / 2),
        Some(h) if h == name => Some(sequences),
        Some(_) => None,
    };
    let mut clean = true;
    let mut part = |title: String, run: &dyn Fn() -> Report| {
        println!("\n{title}");
        let t0 = std::time::Instant::now();
        let report = run();
        report.print();
        println!("elapsed: {:.1} s", t0.elapsed().as_secs_f64());
        clean &= report.clean();
    };
    if let Some(n) = share("cs") {
        let note = if exclude_tiny_h {
            " (h = 5e-324 excluded)"
        } else {
            ""
        };
        part(
            format!("Co-Simulation: seed {seed}, {n} sequences{note}"),
            &|| reliability::abuse::run_with(seed, n, exclude_tiny_h),
        );
    }
    // Model Exchange instances (semantics section 10): their own state machine and calls.
    if let Some(n) = share("me") {
        part(
            format!("Model Exchange: seed {seed}, {n} sequences"),
            &|| reliability::abuse_me::run(seed, n),
        );
    }
    // Both interfaces in one sequence, with calls and states across them.
    if let Some(n) = share("mixed") {
        part(
            format!("Mixed interfaces: seed {seed}, {n} sequences"),
            &|| reliability::abuse_mixed::run(seed, n),
        );
    }
    // FMI 3.0 instances of the same libraries (configuration and event mode, freed and
    // cross-version pointers).
    if let Some(n) = share("fmi3") {
        part(format!("FMI 3.0: seed {seed}, {n} sequences"), &|| {
            reliability::abuse3::run(seed, n)
        });
    }
    if !clean {
        std::process::exit(1);
    }
}
