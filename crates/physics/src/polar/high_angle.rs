//! The polar's high-angle (post-stall) model, docs/model.md section 4: lift and drag as short
//! Fourier series in the doubled angle, set by five named parameters (the lift peak and its
//! angle, the drag at 0°, 45° and 90°). The paper's trigonometric model of Parslew & Crowther
//! (2010) is one set of them, and its coefficients are kept exactly.
//!
//! `cl = a₁·sin 2α + a₂·sin 4α`, `cd = d₀ − d₁·cos 2α − d₂·cos 4α`: both have period 180°, so
//! reversed flow (α near ±180°) sees the same section as forward flow, as in the paper. The
//! kernel has `sin 2α` and `cos 2α` from the velocity without trigonometry; the 4α terms are
//! their products, so a set costs four multiply-adds per strip and step more than the paper's.

use crate::limits::{Invalid, Limit};
use crate::number::Number;

/// The five named parameters of the high-angle model, in user units (degrees at the edge).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct HighAngleParameters {
    /// The greatest lift coefficient, `cl_max`.
    pub lift_peak: f64,
    /// The angle of attack where lift peaks, degrees.
    pub lift_peak_deg: f64,
    /// The drag coefficient the model reaches at 0° (and 180°): where it meets reversed flow.
    pub drag_0: f64,
    /// The drag coefficient at 45°.
    pub drag_45: f64,
    /// The drag coefficient at 90°, the wing broadside to the flow.
    pub drag_90: f64,
}

/// Each parameter given by a sweep, the command line or Python over the polar's own set (`None`
/// keeps the polar's).
#[derive(Debug, Clone, Copy, Default, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HighAngleOverride {
    /// See [`HighAngleParameters::lift_peak`].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub lift_peak: Option<f64>,
    /// See [`HighAngleParameters::lift_peak_deg`].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub lift_peak_deg: Option<f64>,
    /// See [`HighAngleParameters::drag_0`].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub drag_0: Option<f64>,
    /// See [`HighAngleParameters::drag_45`].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub drag_45: Option<f64>,
    /// See [`HighAngleParameters::drag_90`].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub drag_90: Option<f64>,
}

/// The parameters' keys (the polar file's `# high_angle:` keys; the model options add the prefix
/// `high_angle_`) and limits, in order.
pub const PARAMETERS: [(&str, Limit); 5] = [
    ("lift_peak", Limit::new(0.5, 3.0, "")),
    // Inside 30° to 60° the peak of the two-term series is its only maximum below 90°.
    ("lift_peak_deg", Limit::new(30.0, 60.0, "deg")),
    ("drag_0", Limit::new(0.0, 4.0, "")),
    ("drag_45", Limit::new(0.0, 4.0, "")),
    ("drag_90", Limit::new(0.0, 4.0, "")),
];

impl HighAngleParameters {
    /// The paper's set: `cl = 1.64·sin 2α`, `cd = 1.135 − 1.05·cos 2α`.
    pub const PAPER: Self = Self {
        lift_peak: 1.64,
        lift_peak_deg: 45.0,
        drag_0: 0.085,
        drag_45: 1.135,
        drag_90: 2.185,
    };

    /// The values in the order of [`PARAMETERS`].
    pub fn values(&self) -> [f64; 5] {
        [
            self.lift_peak,
            self.lift_peak_deg,
            self.drag_0,
            self.drag_45,
            self.drag_90,
        ]
    }

    fn slot(&mut self, index: usize) -> &mut f64 {
        match index {
            0 => &mut self.lift_peak,
            1 => &mut self.lift_peak_deg,
            2 => &mut self.drag_0,
            3 => &mut self.drag_45,
            _ => &mut self.drag_90,
        }
    }

    /// Sets the parameter of key `key` (of [`PARAMETERS`]); says whether it is one.
    pub fn set(&mut self, key: &str, value: f64) -> bool {
        match PARAMETERS.iter().position(|(k, _)| *k == key) {
            Some(i) => {
                *self.slot(i) = value;
                true
            }
            None => false,
        }
    }

    /// These parameters with every value `overrides` gives.
    pub fn with(mut self, overrides: &HighAngleOverride) -> Self {
        for (i, value) in overrides.values().into_iter().enumerate() {
            if let Some(value) = value {
                *self.slot(i) = value;
            }
        }
        self
    }

    /// The drag coefficient's least value over every angle: the series is a quadratic in
    /// `cos 2α` through the three given drags, so its minimum is at an end or at its vertex.
    pub fn least_drag(&self) -> f64 {
        let (d0, d45, d90) = (self.drag_0, self.drag_45, self.drag_90);
        // cd = d45 + b·c + a·c², c = cos 2α in [-1, 1].
        let b = 0.5 * (d0 - d90);
        let a = 0.5 * (d0 + d90) - d45;
        let ends = d0.min(d90);
        let vertex = -b / (2.0 * a);
        if a > 0.0 && vertex.abs() < 1.0 {
            ends.min(d45 - b * b / (4.0 * a))
        } else {
            ends
        }
    }

    /// Checks each parameter against its limit (keys prefixed by `prefix`) and that the drag is
    /// nowhere negative.
    pub fn validate(&self, prefix: &str) -> Result<(), Invalid> {
        for ((key, limit), value) in PARAMETERS.iter().zip(self.values()) {
            limit.check(&format!("{prefix}{key}"), value)?;
        }
        let least = self.least_drag();
        if least < 0.0 {
            return Err(Invalid::new(
                &format!("{prefix}drag_45"),
                format!(
                    "with drag {} at 0 deg, {} at 45 deg and {} at 90 deg the high-angle drag \
                     falls to {least:.4} between them; it must stay at least 0 (raise the drag \
                     at 45 deg)",
                    self.drag_0, self.drag_45, self.drag_90
                ),
            ));
        }
        Ok(())
    }
}

impl HighAngleOverride {
    /// The values given, in the order of [`PARAMETERS`].
    pub fn values(&self) -> [Option<f64>; 5] {
        [
            self.lift_peak,
            self.lift_peak_deg,
            self.drag_0,
            self.drag_45,
            self.drag_90,
        ]
    }

    /// Whether no value is given.
    pub fn is_empty(&self) -> bool {
        self.values().iter().all(Option::is_none)
    }

    /// Checks each value given against its limit, keys prefixed by `prefix`.
    pub fn validate(&self, prefix: &str) -> Result<(), Invalid> {
        for ((key, limit), value) in PARAMETERS.iter().zip(self.values()) {
            if let Some(value) = value {
                limit.check(&format!("{prefix}{key}"), value)?;
            }
        }
        Ok(())
    }
}

/// The high-angle model ready to evaluate: its parameters and the series' coefficients.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HighAngle {
    parameters: HighAngleParameters,
    /// `[a₁, a₂]`.
    lift: [f64; 2],
    /// `[d₀, d₁, d₂]`.
    drag: [f64; 3],
}

impl HighAngle {
    /// The paper's model, its coefficients as the paper gives them (so that its results keep
    /// their bits).
    pub const PAPER: Self = Self {
        parameters: HighAngleParameters::PAPER,
        lift: [1.64, 0.0],
        drag: [1.135, 1.05, 0.0],
    };

    /// The model of `parameters`, checked (keys as in a polar file).
    pub fn new(parameters: HighAngleParameters) -> Result<Self, Invalid> {
        parameters.validate("high_angle.")?;
        if parameters == HighAngleParameters::PAPER {
            return Ok(Self::PAPER);
        }
        Ok(Self::series(parameters))
    }

    /// The series of `parameters`, unchecked.
    fn series(parameters: HighAngleParameters) -> Self {
        // Lift: the peak value at the peak angle, where the slope is zero:
        // a₁·sin 2p + a₂·sin 4p = cl_max and 2a₁·cos 2p + 4a₂·cos 4p = 0.
        let p = parameters.lift_peak_deg.to_radians();
        let (s2, c2) = (2.0 * p).sin_cos();
        let (s4, c4) = (4.0 * p).sin_cos();
        let determinant = s2 * 2.0 * c4 - s4 * c2;
        let a1 = parameters.lift_peak * 2.0 * c4 / determinant;
        let a2 = -parameters.lift_peak * c2 / determinant;
        // Drag through its values at 0°, 45° and 90° (cos 2α = 1, 0, -1; cos 4α = 1, -1, 1).
        let (d0, d45, d90) = (parameters.drag_0, parameters.drag_45, parameters.drag_90);
        let drag = [
            0.25 * (d0 + 2.0 * d45 + d90),
            0.5 * (d90 - d0),
            0.25 * (2.0 * d45 - d0 - d90),
        ];
        Self {
            parameters,
            lift: [a1, a2],
            drag,
        }
    }

    /// The parameters the model was made from.
    pub fn parameters(&self) -> HighAngleParameters {
        self.parameters
    }

    /// `(cl, cd)` from `(sin 2α, cos 2α)`, in any number type.
    #[inline(always)]
    pub fn coefficients<T: Number>(&self, sin_2a: T, cos_2a: T) -> (T, T) {
        let [a1, a2] = self.lift;
        let [d0, d1, d2] = self.drag;
        let sin_4a = sin_2a * cos_2a * 2.0;
        let cos_4a = cos_2a * cos_2a - sin_2a * sin_2a;
        (
            sin_2a * a1 + sin_4a * a2,
            T::constant(d0) - cos_2a * d1 - cos_4a * d2,
        )
    }

    /// `[cl, cd]` as the strip kernel forms them (products fused), and their slopes in alpha.
    #[inline(always)]
    pub(crate) fn fused_with_slopes(&self, sin_2a: f64, cos_2a: f64) -> ([f64; 2], [f64; 2]) {
        let [a1, a2] = self.lift;
        let [d0, d1, d2] = self.drag;
        let sin_cos = sin_2a * cos_2a;
        let cos_4a = cos_2a.mul_add(cos_2a, -(sin_2a * sin_2a));
        // With a₂ = d₂ = 0 (the paper's) each fused term adds an exact zero.
        (
            [
                (2.0 * a2).mul_add(sin_cos, a1 * sin_2a),
                (-d2).mul_add(cos_4a, (-d1).mul_add(cos_2a, d0)),
            ],
            [
                (4.0 * a2).mul_add(cos_4a, 2.0 * a1 * cos_2a),
                (8.0 * d2).mul_add(sin_cos, 2.0 * d1 * sin_2a),
            ],
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn at(model: &HighAngle, deg: f64) -> (f64, f64) {
        let (s, c) = (2.0 * deg.to_radians()).sin_cos();
        model.coefficients(s, c)
    }

    #[test]
    fn a_set_meets_its_parameters() {
        let parameters = HighAngleParameters {
            lift_peak: 1.7,
            lift_peak_deg: 40.0,
            drag_0: 0.3,
            drag_45: 0.8,
            drag_90: 1.9,
        };
        let model = HighAngle::new(parameters).unwrap();
        assert!((at(&model, 40.0).0 - 1.7).abs() < 1e-12);
        for deg in [39.0, 41.0, 10.0, 60.0, 89.0] {
            assert!(at(&model, deg).0 < 1.7, "{deg}");
        }
        for (deg, drag) in [(0.0, 0.3), (45.0, 0.8), (90.0, 1.9), (180.0, 0.3)] {
            assert!((at(&model, deg).1 - drag).abs() < 1e-12, "{deg}");
        }
        // The fused form is the same model, with the slopes of its central differences.
        for deg in [-170.0, -100.0, -30.0, 20.0, 47.0, 120.0] {
            let (s, c) = (2.0 * f64::to_radians(deg)).sin_cos();
            let (value, slope) = model.fused_with_slopes(s, c);
            let (cl, cd) = model.coefficients(s, c);
            assert!((value[0] - cl).abs() < 1e-14 && (value[1] - cd).abs() < 1e-14);
            let h: f64 = 1e-6;
            let (up, down) = (
                at(&model, deg + h.to_degrees()),
                at(&model, deg - h.to_degrees()),
            );
            assert!((slope[0] - (up.0 - down.0) / (2.0 * h)).abs() < 1e-7);
            assert!((slope[1] - (up.1 - down.1) / (2.0 * h)).abs() < 1e-7);
        }
    }

    #[test]
    fn the_least_drag_is_the_series_own_minimum() {
        let parameters = HighAngleParameters {
            drag_45: 0.2,
            ..HighAngleParameters::PAPER
        };
        // Evaluated on a fine grid, the series itself falls to the least drag and no lower.
        let series = HighAngle::series(parameters);
        let least = (0..=3600)
            .map(|k| at(&series, k as f64 * 0.05).1)
            .fold(f64::INFINITY, f64::min);
        assert!(least < 0.0);
        assert!((parameters.least_drag() - least).abs() < 1e-6);
        let refused = HighAngle::new(parameters).unwrap_err();
        assert_eq!(refused.key, "high_angle.drag_45");
        assert!(
            refused.message.contains("at least 0"),
            "{}",
            refused.message
        );
        let refused = HighAngle::new(HighAngleParameters {
            lift_peak_deg: 70.0,
            ..HighAngleParameters::PAPER
        })
        .unwrap_err();
        assert_eq!(refused.key, "high_angle.lift_peak_deg");
        assert!(refused.message.contains("30"), "{}", refused.message);
    }
}
