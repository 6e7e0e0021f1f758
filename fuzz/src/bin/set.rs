//! AFL target `set`: a bundled scenario (picked by the first byte) and one `--set KEY=VALUE` a line (seed corpus: fuzz/corpus/set).
//! The checks are tests/fuzz/harness.rs, which `cargo test --test fuzz` runs too.

#[path = "../../../tests/fuzz/harness.rs"]
mod harness;

fn main() {
    afl::fuzz!(|data: &[u8]| harness::set(data));
}
