//! AFL target `study`: the bytes as a study file (seed corpus: studies/*.toml).
//! The checks are tests/fuzz/harness.rs, which `cargo test --test fuzz` runs too.

#[path = "../../../tests/fuzz/harness.rs"]
mod harness;

fn main() {
    afl::fuzz!(|data: &[u8]| harness::study(data));
}
