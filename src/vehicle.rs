//! Physical parameters of the transporter and rider (seed Table 1, Sec. 3.4), their
//! validation, and the seed's lumped constants A, B, C (Sec. 3.4.4).

use serde::{Deserialize, Serialize};

/// The analytic model's parameters. SI units.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Vehicle {
    /// M: the base including both wheels [kg].
    #[serde(deserialize_with = "crate::units::mass")]
    pub base_mass: f64,
    /// M_u: the user [kg].
    #[serde(deserialize_with = "crate::units::mass")]
    pub user_mass: f64,
    /// R [m].
    #[serde(deserialize_with = "crate::units::length")]
    pub wheel_radius: f64,
    /// I_Gw: both wheels together, about the axle [kg·m²]. The seed's 2e-6 is not
    /// physical (a solid 15 kg wheel has ½mr² ≈ 0.121) but is what its Simulink used.
    #[serde(deserialize_with = "crate::units::inertia")]
    pub wheel_inertia: f64,
    /// I_Gu: the user about its own centre of mass [kg·m²].
    #[serde(deserialize_with = "crate::units::inertia")]
    pub user_inertia: f64,
    /// L_G: pivot O to the user's centre of mass G [m].
    #[serde(deserialize_with = "crate::units::length")]
    pub com_distance: f64,
    /// g [m/s²].
    #[serde(deserialize_with = "crate::units::acceleration")]
    pub gravity: f64,
}

impl Default for Vehicle {
    fn default() -> Self {
        Vehicle {
            base_mass: 35.0,
            user_mass: 61.0,
            wheel_radius: 0.127,
            wheel_inertia: 2.0e-6,
            user_inertia: 20.0,
            com_distance: 1.0,
            gravity: 9.81,
        }
    }
}

/// The seed's lumped constants (Sec. 3.4.4).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Constants {
    /// A = M + I_Gw/R² + M_u: effective translational mass [kg].
    #[serde(rename = "A")]
    pub a: f64,
    /// B = M_u·L_G: the pendulum's first moment [kg·m].
    #[serde(rename = "B")]
    pub b: f64,
    /// C = I_Gu + M_u·L_G²: the pendulum's inertia about the pivot [kg·m²].
    #[serde(rename = "C")]
    pub c: f64,
}

impl Constants {
    /// det of the mass matrix at φ = 0: A·C − B² [kg²·m²].
    pub fn det(&self) -> f64 {
        self.a * self.c - self.b * self.b
    }
}

#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("vehicle.{field} = {value}: must be {allowed}")]
pub struct VehicleError {
    pub field: &'static str,
    pub value: f64,
    pub allowed: &'static str,
}

impl Vehicle {
    pub fn validate(&self) -> Result<(), VehicleError> {
        const POS: &str = "positive and finite (0 < value < inf)";
        const NONNEG: &str = "non-negative and finite (0 <= value < inf)";
        let checks: [(&'static str, f64, bool); 7] = [
            ("base_mass", self.base_mass, true),
            ("user_mass", self.user_mass, true),
            ("wheel_radius", self.wheel_radius, true),
            ("wheel_inertia", self.wheel_inertia, false),
            ("user_inertia", self.user_inertia, false),
            ("com_distance", self.com_distance, false),
            ("gravity", self.gravity, false),
        ];
        for (field, value, positive) in checks {
            let ok = value.is_finite() && if positive { value > 0.0 } else { value >= 0.0 };
            if !ok {
                return Err(VehicleError {
                    field,
                    value,
                    allowed: if positive { POS } else { NONNEG },
                });
            }
        }
        Ok(())
    }

    pub fn constants(&self) -> Constants {
        let l = self.com_distance;
        Constants {
            a: self.base_mass
                + self.wheel_inertia / (self.wheel_radius * self.wheel_radius)
                + self.user_mass,
            b: self.user_mass * l,
            c: self.user_inertia + self.user_mass * l * l,
        }
    }
}
