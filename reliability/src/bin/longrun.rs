//! `cargo run --release -p reliability --bin longrun [-- --steps N] [--held]`: 10^7
//! controller steps (h = 1e-3) coupled natively to the plant FMU (reference master with
//! u's derivative; `--held` holds u instead), printing VmRSS at start, middle and end.
use reliability::sim::Coupled;

fn main() {
    let mut steps: u64 = 10_000_000;
    let mut derivative = true;
    let args: Vec<String> = std::env::args().skip(1).collect();
    let mut it = args.iter();
    while let Some(a) = it.next() {
        match a.as_str() {
            "--steps" => steps = it.next().and_then(|v| v.parse().ok()).expect("--steps N"),
            "--held" => derivative = false,
            _ => {
                eprintln!("usage: longrun [--steps N] [--held]");
                std::process::exit(2);
            }
        }
    }
    let h = 1e-3;
    let t0 = std::time::Instant::now();
    let mut sim = Coupled::new("longrun", None, derivative);
    let rss = |label: &str, k: u64, last: &[f64; 4]| {
        println!(
            "{label:>6}: step {k:>9}, t = {:>10.3} s, VmRSS = {} kB, u = {:.6e}, x = [{:.6e}, {:.6e}], elapsed {:.1} s",
            k as f64 * h,
            reliability::vm_rss_kb().unwrap_or(0),
            last[0],
            last[1],
            last[2],
            t0.elapsed().as_secs_f64()
        )
    };
    rss("start", 0, &[f64::NAN; 4]);
    let mut last = [0.0; 4];
    let mut rss_mid = 0;
    for k in 1..=steps {
        last = sim.step(h).unwrap_or_else(|e| panic!("step {k}: {e}"));
        if k == steps / 2 {
            rss("middle", k, &last);
            rss_mid = reliability::vm_rss_kb().unwrap_or(0);
        }
    }
    rss("end", steps, &last);
    let events = sim.ctrl.read_integer(&[sim.ctrl.vr("eventCount")]).1[0];
    println!(
        "events: {events}, all finite: {}",
        last.iter().all(|v| v.is_finite())
    );
    let end = reliability::vm_rss_kb().unwrap_or(0);
    println!(
        "RSS growth middle -> end: {} kB",
        end as i64 - rss_mid as i64
    );
}
