//! AFL target `components`: the bytes as a component file (seed corpus: models/*.toml).
//! The checks are tests/fuzz/harness.rs, which `cargo test --test fuzz` runs too.

#[path = "../../../tests/fuzz/harness.rs"]
mod harness;

fn main() {
    afl::fuzz!(|data: &[u8]| harness::components(data));
}
