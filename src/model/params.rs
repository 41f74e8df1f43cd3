//! Model parameters with the Table I symbols as field and key names.
//!
//! The preset `paper` is Table I with the Eq. 47 torque as printed
//! (A = 300 N·m, Ω = 14 rad/s, B = −10 N·m) and gravity on (docs/model.md §3).
//! A `[model]` TOML table or `--set KEY=VALUE` overrides any field; an
//! unknown key or an impossible value is an error that says what was
//! expected (the values are checked in `validate.rs`, which needs the
//! geometry built from them).

use serde::{Deserialize, Serialize};

use super::ModelError;

/// Standard gravity used throughout (docs/model.md §3).
pub const GRAVITY: f64 = 9.81;

/// The drum, its suspension and its excitation (Table I, Eqs. 47–48).
#[allow(non_snake_case)]
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Params {
    /// Mass of drum and motor, kg (Table I).
    pub M: f64,
    /// Moment of inertia of drum and motor about the drum axis `x`, kg·m²
    /// (Table I).
    pub I: f64,
    /// Drum radius, m (Table I; used by the paper's trigonometric form,
    /// docs/model.md §4).
    pub a: f64,
    /// Radius of the unbalance mass `ā`, m (Table I).
    pub abar: f64,
    /// Final tub speed `N`, rpm (Table I, Eq. 48).
    pub N_rpm: f64,
    /// Unbalance mass, kg (Table I).
    pub m_u: f64,
    /// Spring stiffness, N/m (Table I).
    pub k: f64,
    /// Damper coefficient, N·s/m (Table I).
    pub c: f64,
    /// Spring vertical extent, m (Table I; docs/model.md §2).
    pub V1: f64,
    /// Spring horizontal extent, m (Table I; docs/model.md §2).
    pub H1: f64,
    /// Damper vertical extent, m (Table I; docs/model.md §2).
    pub V2: f64,
    /// Damper horizontal extent, m (Table I; docs/model.md §2).
    pub H2: f64,
    /// Horizontal distance of the upper suspension points from C, m
    /// (Table I; docs/model.md §2).
    pub d1: f64,
    /// Vertical distance of the upper suspension points from C, m (Table I).
    pub d2: f64,
    /// Vertical distance of the lower suspension points from C, m (Table I).
    pub d3: f64,
    /// Horizontal distance of the lower suspension points from C, m
    /// (Table I).
    pub d4: f64,
    /// Run-up time constant of Eq. 48, s (docs/model.md §5).
    pub tau: f64,
    /// Time the tub starts, s.
    pub t0: f64,
    /// The tub angle at the start, rad: where the unbalance mass sits when
    /// the tub starts (`p(t0) = p0`; docs/model.md §5).
    pub p0: f64,
    /// Time the drive lets the tub run down, s (infinite: never).
    pub t_down: f64,
    /// Run-down time constant, s: after `t_down` the speed decays as
    /// `e^{−(t−t_down)/tau_down}`.
    pub tau_down: f64,
    /// Eq. 47 torque amplitude A, N·m (docs/model.md §5).
    pub T_amp: f64,
    /// Eq. 47 torque frequency Ω, rad/s (docs/model.md §5).
    pub T_omega: f64,
    /// Eq. 47 bias torque B for counterclockwise rotation, N·m (the run's is
    /// s·B; docs/model.md §5).
    pub T_bias: f64,
    /// Gravity and the springs' static preload on (docs/model.md §3), or the
    /// paper's literal model without them.
    pub gravity: bool,
}

impl Default for Params {
    fn default() -> Self {
        Self::paper()
    }
}

/// The keys, in Table I order, for messages and `config --print-default`.
pub const KEYS: &[&str] = &[
    "M", "I", "a", "abar", "N_rpm", "m_u", "k", "c", "V1", "H1", "V2", "H2", "d1", "d2", "d3",
    "d4", "tau", "t0", "p0", "t_down", "tau_down", "T_amp", "T_omega", "T_bias", "gravity",
];

impl Params {
    /// Table I with the paper's Eq. 47 torque and gravity on.
    pub fn paper() -> Self {
        Self {
            M: 23.4,
            I: 0.1416,
            a: 0.27,
            abar: 0.23,
            N_rpm: 1053.0,
            m_u: 0.5,
            k: 3297.3,
            c: 55.32,
            V1: 0.2,
            H1: 0.06,
            V2: 0.24,
            H2: 0.05,
            d1: 0.3018,
            d2: 0.3202,
            d3: 0.4348,
            d4: 0.2468,
            tau: 1.8,
            t0: 0.0,
            p0: 0.0,
            t_down: f64::INFINITY,
            tau_down: 5.0,
            T_amp: 300.0,
            T_omega: 14.0,
            T_bias: -10.0,
            gravity: true,
        }
    }

    /// A named preset: `paper` (or `table1` or `table-i`, the same).
    pub fn preset(name: &str) -> Result<Self, ModelError> {
        match name {
            "paper" | "table1" | "table-i" => Ok(Self::paper()),
            _ => Err(ModelError::Param(format!(
                "unknown preset '{name}': expected paper"
            ))),
        }
    }

    fn field_mut(&mut self, key: &str) -> Option<&mut f64> {
        Some(match key {
            "M" => &mut self.M,
            "I" => &mut self.I,
            "a" => &mut self.a,
            "abar" => &mut self.abar,
            "N_rpm" => &mut self.N_rpm,
            "m_u" => &mut self.m_u,
            "k" => &mut self.k,
            "c" => &mut self.c,
            "V1" => &mut self.V1,
            "H1" => &mut self.H1,
            "V2" => &mut self.V2,
            "H2" => &mut self.H2,
            "d1" => &mut self.d1,
            "d2" => &mut self.d2,
            "d3" => &mut self.d3,
            "d4" => &mut self.d4,
            "tau" => &mut self.tau,
            "t0" => &mut self.t0,
            "p0" => &mut self.p0,
            "t_down" => &mut self.t_down,
            "tau_down" => &mut self.tau_down,
            "T_amp" => &mut self.T_amp,
            "T_omega" => &mut self.T_omega,
            "T_bias" => &mut self.T_bias,
            _ => return None,
        })
    }

    /// A numeric parameter by its Table I key (`gravity` is not numeric).
    pub fn get(&self, key: &str) -> Option<f64> {
        let mut q = *self;
        q.field_mut(key).map(|f| *f)
    }

    /// Set one numeric parameter by its Table I key; `false` for a key that
    /// is not one.
    pub fn set_value(&mut self, key: &str, value: f64) -> bool {
        self.field_mut(key).map(|f| *f = value).is_some()
    }

    /// Set one parameter from text, as `--set KEY=VALUE`.
    pub fn set(&mut self, key: &str, value: &str) -> Result<(), ModelError> {
        let key = key.trim();
        let value = value.trim();
        if key == "gravity" {
            self.gravity = match value {
                "true" | "on" | "1" | "yes" => true,
                "false" | "off" | "0" | "no" => false,
                _ => {
                    return Err(ModelError::Param(format!(
                        "gravity = '{value}': expected true or false"
                    )))
                }
            };
            return Ok(());
        }
        let v: f64 = value
            .parse()
            .map_err(|_| ModelError::Param(format!("{key} = '{value}': expected a number")))?;
        let f = self.field_mut(key).ok_or_else(|| {
            ModelError::Param(format!(
                "unknown parameter '{key}'; expected one of: {}",
                KEYS.join(", ")
            ))
        })?;
        *f = v;
        Ok(())
    }

    /// Apply `KEY=VALUE` overrides in order.
    pub fn apply_overrides<S: AsRef<str>>(&mut self, sets: &[S]) -> Result<(), ModelError> {
        for s in sets {
            let s = s.as_ref();
            let (k, v) = s
                .split_once('=')
                .ok_or_else(|| ModelError::Param(format!("override '{s}': expected KEY=VALUE")))?;
            self.set(k, v)?;
        }
        Ok(())
    }

    /// Tub speed at full speed, rad/s: `W = 2πN/60`.
    pub fn omega_w(&self) -> f64 {
        2.0 * std::f64::consts::PI * self.N_rpm / 60.0
    }
}
