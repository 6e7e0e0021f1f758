//! Study axes: what one `[vary]` entry varies and its values, parsed from TOML with
//! exact decimal ranges (grid.rs), and zoomed for refinement.

use super::grid::{self, Decimal, DecimalRange};
use super::param::Param;
use super::{Refine, StudyError, bad};
use crate::model::ModelKind;
use crate::scenario::Scenario;
use crate::units::{self, Dim};
use serde::Serialize;

/// One varied key and its values.
#[derive(Debug, Clone, PartialEq)]
pub enum Axis {
    /// A numeric scenario key, values in SI.
    Param(ParamAxis),
    /// `model = [...]`.
    Model(Vec<ModelKind>),
}

#[derive(Debug, Clone, PartialEq)]
pub struct ParamAxis {
    pub key: String,
    pub param: Param,
    pub values: Vec<f64>,
    /// The range it came from, in SI per step (for refinement); None for lists.
    pub range: Option<RangeSpec>,
}

/// One value of an axis, as a row holds it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum AxisValue {
    Num(f64),
    Model(ModelKind),
}

impl AxisValue {
    /// The CSV text.
    pub fn text(self) -> String {
        match self {
            AxisValue::Num(v) => units::fmt_num(v),
            AxisValue::Model(m) => m.name().to_string(),
        }
    }

    pub fn num(self) -> Option<f64> {
        match self {
            AxisValue::Num(v) => Some(v),
            AxisValue::Model(_) => None,
        }
    }
}

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RangeSpec {
    pub from: f64,
    pub to: f64,
    pub step: f64,
    /// The unit the range was written in ("" for SI) and its decimal texts.
    pub unit: String,
    #[serde(skip)]
    pub dec: (Decimal, Decimal, Decimal),
}

impl Axis {
    pub fn key(&self) -> &str {
        match self {
            Axis::Param(p) => &p.key,
            Axis::Model(_) => "model",
        }
    }
    pub fn len(&self) -> usize {
        match self {
            Axis::Model(m) => m.len(),
            Axis::Param(p) => p.values.len(),
        }
    }
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
    /// The numeric parameter, for a numeric axis.
    pub fn param(&self) -> Option<Param> {
        match self {
            Axis::Param(p) => Some(p.param),
            Axis::Model(_) => None,
        }
    }
    /// The numeric values (SI); empty for a model axis.
    pub fn values(&self) -> &[f64] {
        match self {
            Axis::Param(p) => &p.values,
            Axis::Model(_) => &[],
        }
    }
    pub fn range(&self) -> Option<&RangeSpec> {
        match self {
            Axis::Param(p) => p.range.as_ref(),
            Axis::Model(_) => None,
        }
    }
    /// The SI unit of the values ("" for models).
    pub fn unit(&self) -> &'static str {
        self.param().map_or("", |p| p.dim().si_unit())
    }
    pub fn value(&self, i: usize) -> AxisValue {
        match self {
            Axis::Param(p) => AxisValue::Num(p.values[i]),
            Axis::Model(m) => AxisValue::Model(m[i]),
        }
    }
    /// The CSV text of value `i`.
    pub fn text(&self, i: usize) -> String {
        self.value(i).text()
    }
    /// Writes value `i` into a scenario (validated afterwards, as for files).
    pub fn apply(&self, i: usize, s: &mut Scenario) -> Result<(), StudyError> {
        match self {
            Axis::Model(m) => s.model = m[i],
            Axis::Param(p) => p
                .param
                .apply(&p.key, s, p.values[i])
                .map_err(|e| bad(&p.key, e))?,
        }
        Ok(())
    }
    /// What `study.json` records of the axis.
    pub fn to_json(&self) -> serde_json::Value {
        let mut o = serde_json::json!({ "key": self.key(), "count": self.len() });
        match self {
            Axis::Model(m) => o["values"] = m.iter().map(|m| m.name()).collect::<Vec<_>>().into(),
            Axis::Param(ParamAxis { range: Some(r), .. }) => {
                o["range"] = serde_json::to_value(r).expect("plain data")
            }
            Axis::Param(p) => o["values"] = p.values.clone().into(),
        }
        o
    }
}

/// The value of `--set vary.KEY=VALUE`: `FROM:TO:STEP` (each with the same unit, if any:
/// `30:100:0.5`, `1deg:5deg:1deg`), or a TOML list or `{ from, to, step }` table.
pub fn axis_override(key: &str, v: &str) -> Result<toml::Value, StudyError> {
    let parts: Vec<&str> = v.split(':').map(str::trim).collect();
    if parts.len() == 3 {
        let mut t = toml::Table::new();
        for (f, p) in ["from", "to", "step"].iter().zip(&parts) {
            t.insert(f.to_string(), toml::Value::String(p.to_string()));
        }
        return Ok(toml::Value::Table(t));
    }
    match crate::text::parse_value(v) {
        a @ (toml::Value::Array(_) | toml::Value::Table(_)) => Ok(a),
        toml::Value::String(_) if parts.len() > 1 => Err(bad(
            key,
            format!(
                "{v:?}: expected FROM:TO:STEP such as 30:100:0.5, a list [30, 65, 83] or {{ from = 30, to = 100, step = 0.5 }}"
            ),
        )),
        single => Ok(single),
    }
}

/// `[vary] initial.theta = {…}` parses as nested tables; flatten back to dotted keys.
pub fn flatten(prefix: &str, t: toml::Table, out: &mut Vec<(String, toml::Value)>) {
    for (k, v) in t {
        let key = if prefix.is_empty() {
            k
        } else {
            format!("{prefix}.{k}")
        };
        match v {
            toml::Value::Table(inner) if !inner.contains_key("from") && !inner.is_empty() => {
                flatten(&key, inner, out)
            }
            other => out.push((key, other)),
        }
    }
}

/// A number or a string with a unit → (decimal in that unit, unit suffix).
fn decimal_of(key: &str, v: &toml::Value, dim: Dim) -> Result<(Decimal, String), StudyError> {
    let text = match v {
        toml::Value::Integer(i) => i.to_string(),
        toml::Value::Float(f) => format!("{f}"),
        toml::Value::String(s) => s.clone(),
        other => {
            return Err(bad(
                key,
                format!("{other}: expected a number or a string with a unit"),
            ));
        }
    };
    let compact: String = text.chars().filter(|c| !c.is_whitespace()).collect();
    let split = compact
        .find(|c: char| !(c.is_ascii_digit() || "+-.eE".contains(c)))
        .unwrap_or(compact.len());
    // "5e" would swallow the unit's leading e; units never start with e here.
    let (num, unit) = compact.split_at(split);
    let dec =
        Decimal::parse(num).ok_or_else(|| bad(key, format!("{text:?} is not a decimal number")))?;
    units::parse(&format!("1{unit}"), dim).map_err(|e| bad(key, e.to_string()))?;
    Ok((dec, unit.to_string()))
}

/// A list entry: the number as written (it already is the nearest double) or a string
/// with a unit.
fn value_of(key: &str, v: &toml::Value, dim: Dim) -> Result<f64, StudyError> {
    match v {
        toml::Value::Integer(i) => Ok(*i as f64),
        toml::Value::Float(f) => Ok(*f),
        toml::Value::String(s) => units::parse(s, dim).map_err(|e| bad(key, e.to_string())),
        other => Err(bad(
            key,
            format!("{other}: expected a number or a string with a unit"),
        )),
    }
}

fn to_si(key: &str, d: Decimal, unit: &str, dim: Dim) -> Result<f64, StudyError> {
    if unit.is_empty() {
        return Ok(d.to_f64());
    }
    units::parse(&format!("{}{unit}", d.to_f64()), dim).map_err(|e| bad(key, e.to_string()))
}

fn model_axis(key: &str, v: toml::Value) -> Result<Axis, StudyError> {
    let toml::Value::Array(list) = v else {
        return Err(bad(
            key,
            "expected a list such as [\"linear\", \"nonlinear\", \"multibody\"]",
        ));
    };
    let models = list
        .iter()
        .map(|m| match m.as_str() {
            Some("linear") => Ok(ModelKind::Linear),
            Some("nonlinear") => Ok(ModelKind::Nonlinear),
            Some("multibody") => Ok(ModelKind::Multibody),
            _ => Err(bad(
                key,
                format!("{m}: expected \"linear\", \"nonlinear\" or \"multibody\""),
            )),
        })
        .collect::<Result<Vec<_>, _>>()?;
    if models.is_empty() {
        return Err(bad(key, "empty list"));
    }
    Ok(Axis::Model(models))
}

/// A `{ from, to, step }` table: the values and the range they came from.
fn range_values(
    key: &str,
    mut t: toml::Table,
    dim: Dim,
) -> Result<(Vec<f64>, RangeSpec), StudyError> {
    let mut get = |f: &str| {
        t.remove(f)
            .ok_or_else(|| bad(&format!("{key}.{f}"), "missing"))
    };
    let (from, uf) = decimal_of(&format!("{key}.from"), &get("from")?, dim)?;
    let (to, ut) = decimal_of(&format!("{key}.to"), &get("to")?, dim)?;
    let (step, us) = decimal_of(&format!("{key}.step"), &get("step")?, dim)?;
    if let Some(k) = t.keys().next() {
        return Err(bad(
            &format!("{key}.{k}"),
            "unknown key, expected from, to, step",
        ));
    }
    if uf != ut || uf != us {
        return Err(bad(key, "from, to and step must use the same unit"));
    }
    let r = DecimalRange::new(from, to, step).map_err(|e| {
        let (field, value) = match e {
            grid::RangeError::Step => ("step", step.to_f64()),
            grid::RangeError::Order => ("from", from.to_f64()),
            grid::RangeError::Digits => ("step", step.to_f64()),
        };
        bad(&format!("{key}.{field}"), format!("{value}: {e}"))
    })?;
    if r.len() > 100_000_000 {
        return Err(bad(
            key,
            format!("{} values on one axis is too many", r.len()),
        ));
    }
    let vals = (0..r.len())
        .map(|i| to_si(key, r.get(i), &uf, dim))
        .collect::<Result<Vec<_>, _>>()?;
    let spec = RangeSpec {
        from: to_si(key, from, &uf, dim)?,
        to: to_si(key, to, &uf, dim)?,
        step: to_si(key, step, &uf, dim)?,
        unit: uf,
        dec: (from, to, step),
    };
    Ok((vals, spec))
}

/// The numeric key `key` of a study axis (or an ensemble's column); bad input names the
/// keys there are.
pub fn param_of(key: &str) -> Result<Param, StudyError> {
    Param::from_key(key).ok_or_else(|| {
        bad(
            key,
            format!(
                "unknown parameter; a study can vary model, {}",
                Param::keys().collect::<Vec<_>>().join(", ")
            ),
        )
    })
}

/// One `[vary]` entry.
pub fn parse_axis(key: &str, v: toml::Value) -> Result<Axis, StudyError> {
    if key == "model" {
        return model_axis(key, v);
    }
    let param = param_of(key)?;
    let dim = param.dim();
    let (values, range) = match v {
        toml::Value::Array(list) => {
            if list.is_empty() {
                return Err(bad(key, "empty list"));
            }
            let vals = list
                .iter()
                .map(|x| value_of(key, x, dim))
                .collect::<Result<Vec<_>, _>>()?;
            (vals, None)
        }
        toml::Value::Table(t) => {
            let (vals, spec) = range_values(key, t, dim)?;
            (vals, Some(spec))
        }
        toml::Value::Integer(_) | toml::Value::Float(_) | toml::Value::String(_) => {
            (vec![value_of(key, &v, dim)?], None)
        }
        other => {
            return Err(bad(
                key,
                format!("{other}: expected {{ from, to, step }} or a list"),
            ));
        }
    };
    if values.iter().any(|v| !v.is_finite()) {
        return Err(bad(key, "values must be finite"));
    }
    Ok(Axis::Param(ParamAxis {
        key: key.into(),
        param,
        values,
        range,
    }))
}

/// The refined axis around value index `best` of a range axis.
pub fn zoom_axis(a: &Axis, best: usize, r: Refine) -> Result<Axis, StudyError> {
    let (p, spec) = match a {
        Axis::Param(p @ ParamAxis { range: Some(s), .. }) => (p, s),
        // Lists and models hold at the best value.
        Axis::Model(m) => return Ok(Axis::Model(vec![m[best]])),
        Axis::Param(p) => {
            return Ok(Axis::Param(ParamAxis {
                values: vec![p.values[best]],
                range: None,
                ..p.clone()
            }));
        }
    };
    let (from, to, step) = spec.dec;
    // Work in the range's own decimal scale: centre = from + best·step.
    let scale = from.scale.max(to.scale).max(step.scale) + digits(r.zoom);
    let up = |d: Decimal| d.mantissa * 10i128.pow(scale - d.scale);
    let (f, t, s) = (up(from), up(to), up(step));
    let c = f + s * best as i128;
    let lo = (c - s * i128::from(r.span)).max(f);
    let hi = (c + s * i128::from(r.span)).min(t);
    let new_step = s / i128::from(r.zoom);
    let dec = |m: i128| Decimal { mantissa: m, scale };
    let range = DecimalRange::new(dec(lo), dec(hi), dec(new_step))
        .map_err(|e| bad(&p.key, e.to_string()))?;
    let dim = p.param.dim();
    let values = (0..range.len())
        .map(|i| to_si(&p.key, range.get(i), &spec.unit, dim))
        .collect::<Result<Vec<_>, _>>()?;
    let spec = RangeSpec {
        from: to_si(&p.key, dec(lo), &spec.unit, dim)?,
        to: to_si(&p.key, dec(hi), &spec.unit, dim)?,
        step: to_si(&p.key, dec(new_step), &spec.unit, dim)?,
        unit: spec.unit.clone(),
        dec: (dec(lo), dec(hi), dec(new_step)),
    };
    Ok(Axis::Param(ParamAxis {
        key: p.key.clone(),
        param: p.param,
        values,
        range: Some(spec),
    }))
}

/// Decimal digits needed to divide exactly by `zoom` (10 → 1, 100 → 2, 4 → 2, 3 → 3 …).
fn digits(zoom: u32) -> u32 {
    (0..=6)
        .find(|&d| 10u64.pow(d) % u64::from(zoom) == 0)
        .unwrap_or(6)
}
