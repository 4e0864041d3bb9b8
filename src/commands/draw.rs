//! `draw`: a stored or given wingbeat drawn as SVG.

use super::*;

/// How to draw a wingbeat (`wingbeat draw`'s and `wingbeat.draw`'s options).
#[derive(Debug, Clone, PartialEq)]
pub struct DrawRequest {
    /// Moments of the beat to draw, 1 to 64.
    pub phases: usize,
    /// Views by name (`front`, `side`, `top`); `None` for all three (front and side when
    /// animated).
    pub views: Option<Vec<String>>,
    /// One looping animation of the whole beat instead.
    pub animate: bool,
    /// With `animate`: how many times slower than the real beat, 1 to 10000.
    pub slow: f64,
}

impl Default for DrawRequest {
    fn default() -> Self {
        Self {
            phases: 8,
            views: None,
            animate: false,
            slow: 10.0,
        }
    }
}

/// Moments a picture may draw.
pub(super) const PHASES: wingbeat_physics::limits::Limit =
    wingbeat_physics::limits::Limit::whole(1.0, 64.0);
/// How much slower than the real beat an animation may play.
pub(super) const SLOW: wingbeat_physics::limits::Limit =
    wingbeat_physics::limits::Limit::new(1.0, 10_000.0, "");

/// Both wings of `wingbeat` drawn through the beat (SVG), captioned with the bird, `origin`,
/// the condition, the kinematics and the power.
pub fn draw(wingbeat: &StoredWingbeat, request: &DrawRequest) -> Result<String> {
    use crate::report::drawing::{self, Subject, View};
    PHASES
        .check("phases", request.phases as f64)
        .map_err(InputError::from)?;
    SLOW.check("slow", request.slow).map_err(InputError::from)?;
    let views: Vec<View> = match &request.views {
        None if request.animate => vec![View::Front, View::Side],
        None => View::ALL.to_vec(),
        Some(names) => names
            .iter()
            .map(|n| {
                View::parse(n).ok_or_else(|| {
                    InputError::argument("views", format!("`{n}`; allowed front, side, top"))
                })
            })
            .collect::<std::result::Result<_, _>>()?,
    };
    let (model, condition, v) = (&wingbeat.model, &wingbeat.condition, wingbeat.variables);
    let beat = wingbeat_from_user(v).map_err(InputError::from)?;
    let (evaluation, _) = evaluate(model, condition, &beat);
    // The asymmetry only where it is not the paper's.
    let asymmetry = if has_paper_asymmetry(&v) {
        String::new()
    } else {
        format!(", Φ0 {:.1}°, Θ0 {:.1}°, τ {:.2}", v[5], v[6], v[7])
    };
    let caption = format!(
        "{}{}, {} m/s, climb {}°: f {:.2} Hz, Φ {:.1}°, Θ {:.1}°, γ {:.1}°, E {:.2}{asymmetry}; {:.2} W ({} power)",
        model.bird().name,
        wingbeat.origin,
        condition.speed_mps,
        condition.climb_deg(),
        v[0],
        v[1],
        v[2],
        v[3],
        v[4],
        evaluation.power_w,
        model.settings().power.name()
    );
    let subject = Subject {
        model,
        wingbeat: beat,
        caption,
    };
    Ok(if request.animate {
        drawing::animation(&subject, &views, request.slow, 48)
    } else {
        drawing::beat(&subject, request.phases, &views)
    })
}
