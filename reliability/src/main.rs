fn main() {
    println!(
        "reliability: see the binaries `abuse` and `longrun`, the tests under reliability/tests and scripts/memcheck"
    );
}
