//! Exact decimal ranges: `0.10 + 0.01·i` is formed in decimal and rounded once, so the
//! 15th value is the double nearest 0.24, never an accumulated floating-point sum.

/// A finite decimal `mantissa · 10^-scale`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Decimal {
    pub mantissa: i128,
    pub scale: u32,
}

impl Decimal {
    /// Parses plain decimal text (`250`, `-0.01`, `1.5e-3`).
    pub fn parse(text: &str) -> Option<Decimal> {
        let t = text.trim();
        let (num, exp) = match t.find(['e', 'E']) {
            Some(i) => (&t[..i], t[i + 1..].parse::<i32>().ok()?),
            None => (t, 0),
        };
        let (neg, digits) = match num.strip_prefix('-') {
            Some(d) => (true, d),
            None => (false, num.strip_prefix('+').unwrap_or(num)),
        };
        let (int, frac) = digits.split_once('.').unwrap_or((digits, ""));
        if int.is_empty() && frac.is_empty()
            || !int.chars().chain(frac.chars()).all(|c| c.is_ascii_digit())
        {
            return None;
        }
        let mut mantissa: i128 = 0;
        for c in int.chars().chain(frac.chars()) {
            mantissa = mantissa
                .checked_mul(10)?
                .checked_add(i128::from(c as u8 - b'0'))?;
        }
        let mut scale = frac.len() as i64 - i64::from(exp);
        while scale < 0 {
            mantissa = mantissa.checked_mul(10)?;
            scale += 1;
        }
        if scale > 30 {
            return None;
        }
        Some(Decimal {
            mantissa: if neg { -mantissa } else { mantissa },
            scale: scale as u32,
        })
    }

    /// The decimal that `f64`'s shortest round-trip text denotes (what a person typed).
    pub fn from_f64(v: f64) -> Option<Decimal> {
        if !v.is_finite() {
            return None;
        }
        Decimal::parse(&format!("{v}"))
    }

    fn rescale(self, scale: u32) -> Option<i128> {
        self.mantissa
            .checked_mul(10i128.checked_pow(scale - self.scale)?)
    }

    /// The nearest f64 (one correctly rounded conversion, via the decimal text).
    pub fn to_f64(self) -> f64 {
        let neg = self.mantissa < 0;
        let digits = self.mantissa.unsigned_abs().to_string();
        let s = self.scale as usize;
        let text = if digits.len() > s {
            format!(
                "{}.{}",
                &digits[..digits.len() - s],
                &digits[digits.len() - s..]
            )
        } else {
            format!("0.{}{}", "0".repeat(s - digits.len()), digits)
        };
        let v: f64 = text.parse().expect("decimal text parses");
        if neg { -v } else { v }
    }
}

/// `from, from + step, …` up to and including `to` when it is reached exactly.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct DecimalRange {
    from: i128,
    step: i128,
    count: u64,
    scale: u32,
}

#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum RangeError {
    #[error("step must be positive")]
    Step,
    #[error("from must not exceed to")]
    Order,
    #[error("the values must be decimals with at most 30 digits after the point")]
    Digits,
}

impl DecimalRange {
    pub fn new(from: Decimal, to: Decimal, step: Decimal) -> Result<Self, RangeError> {
        if step.mantissa <= 0 {
            return Err(RangeError::Step);
        }
        let scale = from.scale.max(to.scale).max(step.scale);
        let (f, t, s) = (
            from.rescale(scale).ok_or(RangeError::Digits)?,
            to.rescale(scale).ok_or(RangeError::Digits)?,
            step.rescale(scale).ok_or(RangeError::Digits)?,
        );
        if f > t {
            return Err(RangeError::Order);
        }
        let count = u64::try_from((t - f) / s + 1).map_err(|_| RangeError::Digits)?;
        Ok(DecimalRange {
            from: f,
            step: s,
            count,
            scale,
        })
    }

    pub fn len(&self) -> u64 {
        self.count
    }

    pub fn is_empty(&self) -> bool {
        self.count == 0
    }

    pub fn get(&self, i: u64) -> Decimal {
        Decimal {
            mantissa: self.from + self.step * i128::from(i),
            scale: self.scale,
        }
    }
}
