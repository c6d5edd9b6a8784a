//! Benchmarks: filled in by a later commit of this branch.
fn main() {
    divan::main();
}
