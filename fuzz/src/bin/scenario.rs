//! AFL target `scenario`: the bytes as a scenario file (seed corpus: scenarios/*.toml).
//! The checks are tests/fuzz/harness.rs, which `cargo test --test fuzz` runs too.

#[path = "../../../tests/fuzz/harness.rs"]
mod harness;

fn main() {
    afl::fuzz!(|data: &[u8]| harness::scenario(data));
}
