//! sin φ and cos φ together, inlined, for the analytic right-hand side's one angle
//! φ = θ + β (seed eq. A–B). A sweep spends a quarter of its time in libm's `sincos`; the
//! physically relevant range is |φ| < 3π/4 (the run stops at |φ| = π/2), where one
//! Cody–Waite step and fdlibm's kernels give the same ≤ 1 ulp accuracy without a call.
//! Everything else, and the cancellation band around ±π/2, goes to `f64::sin_cos`.
//! Why hand-written, and the measurement: docs/decisions.md. Tests: tests/trig.rs.

// fdlibm k_sin.c / k_cos.c (as in musl): minimax polynomials on [-π/4, π/4]. The digits
// are fdlibm's, verbatim, so they can be checked against it; each rounds to one double.
#![allow(clippy::excessive_precision)]
const S1: f64 = -1.666_666_666_666_663_24e-1;
const S2: f64 = 8.333_333_333_322_489_46e-3;
const S3: f64 = -1.984_126_982_985_794_93e-4;
const S4: f64 = 2.755_731_370_707_006_77e-6;
const S5: f64 = -2.505_076_025_340_686_34e-8;
const S6: f64 = 1.589_690_995_211_550_10e-10;
const C1: f64 = 4.166_666_666_666_660_19e-2;
const C2: f64 = -1.388_888_888_887_410_96e-3;
const C3: f64 = 2.480_158_728_947_672_94e-5;
const C4: f64 = -2.755_731_435_139_066_33e-7;
const C5: f64 = 2.087_572_321_298_174_83e-9;
const C6: f64 = -1.135_964_755_778_819_48e-11;
// π/2 = PIO2_1 + PIO2_1T (e_rem_pio2.c): the first 33 bits, then the next 53.
const PIO2_1: f64 = 1.570_796_326_734_125_61;
const PIO2_1T: f64 = 6.077_100_506_506_192_25e-11;
const PIO4: f64 = std::f64::consts::FRAC_PI_4;
const PIO4X3: f64 = 3.0 * std::f64::consts::FRAC_PI_4;

/// sin(x + y) for |x| ≤ π/4, y a tail below half an ulp of x.
#[inline(always)]
fn k_sin(x: f64, y: f64) -> f64 {
    let z = x * x;
    let w = z * z;
    let r = S2 + z * (S3 + z * S4) + z * w * (S5 + z * S6);
    let v = z * x;
    x - ((z * (0.5 * y - v * r) - y) - v * S1)
}

/// cos(x + y) for |x| ≤ π/4.
#[inline(always)]
fn k_cos(x: f64, y: f64) -> f64 {
    let z = x * x;
    let w = z * z;
    let r = z * (C1 + z * (C2 + z * C3)) + w * w * (C4 + z * (C5 + z * C6));
    let hz = 0.5 * z;
    let w = 1.0 - hz;
    w + (((1.0 - w) - hz) + (z * r - x * y))
}

/// (sin x, cos x).
#[inline(always)]
pub fn sin_cos(x: f64) -> (f64, f64) {
    let a = x.abs();
    if a <= PIO4 {
        return (k_sin(x, 0.0), k_cos(x, 0.0));
    }
    // Near ±π/2 the 33-bit head cancels too many bits (e_rem_pio2.c's test on the top
    // 20 mantissa bits); beyond 3π/4 more reduction steps are needed.
    if outside(x) {
        return x.sin_cos();
    }
    if x > 0.0 {
        // x = π/2 + r: sin x = cos r, cos x = −sin r.
        let z = x - PIO2_1;
        let y0 = z - PIO2_1T;
        let y1 = (z - y0) - PIO2_1T;
        (k_cos(y0, y1), -k_sin(y0, y1))
    } else {
        // x = −π/2 + r: sin x = −cos r, cos x = sin r.
        let z = x + PIO2_1;
        let y0 = z + PIO2_1T;
        let y1 = (z - y0) + PIO2_1T;
        (-k_cos(y0, y1), k_sin(y0, y1))
    }
}

/// [`sin_cos`] of every lane, bit for bit: each lane's reduction and kernel are the
/// scalar ones, computed for all lanes and selected per lane (so that they vectorise);
/// a lane outside the inlined range takes the scalar fallback on its own.
#[inline(always)]
pub fn sin_cos_lanes<const W: usize>(x: &[f64; W]) -> ([f64; W], [f64; W]) {
    let mut u = [0.0; W];
    let mut v = [0.0; W];
    let mut fallback = false;
    for i in 0..W {
        let xi = x[i];
        let small = xi.abs() <= PIO4;
        let (zp, zm) = (xi - PIO2_1, xi + PIO2_1);
        let (y0p, y0m) = (zp - PIO2_1T, zm + PIO2_1T);
        let (y1p, y1m) = ((zp - y0p) - PIO2_1T, (zm - y0m) + PIO2_1T);
        (u[i], v[i]) = match (small, xi > 0.0) {
            (true, _) => (xi, 0.0),
            (false, true) => (y0p, y1p),
            (false, false) => (y0m, y1m),
        };
        fallback |= !small && outside(xi);
    }
    let mut s = [0.0; W];
    let mut c = [0.0; W];
    for i in 0..W {
        let (ks, kc) = (k_sin(u[i], v[i]), k_cos(u[i], v[i]));
        (s[i], c[i]) = match (x[i].abs() <= PIO4, x[i] > 0.0) {
            (true, _) => (ks, kc),
            (false, true) => (kc, -ks),
            (false, false) => (-kc, ks),
        };
    }
    if fallback {
        for i in 0..W {
            if x[i].abs() > PIO4 && outside(x[i]) {
                (s[i], c[i]) = x[i].sin_cos();
            }
        }
    }
    (s, c)
}

/// Beyond 3π/4, or near ±π/2 where the 33-bit head cancels too many bits: the scalar
/// fallback's range (for |x| > π/4).
#[inline(always)]
fn outside(x: f64) -> bool {
    let near_pio2 = (x.to_bits() >> 32) & 0xf_ffff == 0x9_21fb;
    x.abs() > PIO4X3 || near_pio2
}
