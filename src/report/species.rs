//! Birds beyond the pigeon: each level-flight sweep of a bird (the pigeon's too), its least power
//! and the speed of it, beside the classic power curve of the same bird. The pigeon's own pair
//! of ratios is the yardstick: the flapping model's minimum sits at a higher speed and a lower
//! power than the classic curve's for the pigeon, and a bird that departs far from that pattern
//! is suspect.

use crate::report::pennycuick;
use crate::store::SolutionRow;
use std::fmt::Write;
use wingbeat_physics::Bird;

/// One bird's level-flight sweep.
#[derive(Debug, Clone)]
pub struct Species {
    /// The sweep's name.
    pub sweep: String,
    /// Its bird.
    pub bird: Bird,
    /// The global solution of each speed, in speed order.
    pub globals: Vec<SolutionRow>,
    /// Jobs done.
    pub done: i64,
    /// Jobs that failed.
    pub failed: i64,
}

impl Species {
    /// The least global power over the sweep's speeds, `(speed m/s, W)`.
    pub fn minimum(&self) -> Option<(f64, f64)> {
        crate::report::curve::PowerCurve::new(&self.globals)
            .cheapest()
            .map(|g| (g.speed_mps, g.values.power_w))
    }
}

/// The section: one row per bird, with the ratios to its classic curve.
pub fn markdown(species: &[Species]) -> String {
    let mut md = String::new();
    let _ = writeln!(md, "## Birds beyond the pigeon\n");
    let _ = writeln!(
        md,
        "Each level-flight sweep in the database with the default model (the pigeon's `cruise` is the yardstick): the least power over its speeds and the speed of it, beside the classic power curve of the same bird (k = {}, X1 = 8.4/AR, the same body drag). The bird files are in `birds/`, with the source of every number in their comments.\n",
        pennycuick::INDUCED_FACTOR
    );
    let _ = writeln!(
        md,
        "| sweep | bird | mass (kg) | span (m) | least power (W) at (m/s) | classic minimum (W) at (m/s) | speed ratio | power ratio | jobs converged |\n|---|---|---|---|---|---|---|---|---|"
    );
    for s in species {
        let (vmp, pmin) = pennycuick::minimum_power(&s.bird);
        let ours = s.minimum();
        let (cell, speed_ratio, power_ratio) = match ours {
            Some((v, p)) => (
                format!("{p:.2} at {v}"),
                format!("{:.2}", v / vmp),
                format!("{:.2}", p / pmin),
            ),
            None => ("none converged".into(), "-".into(), "-".into()),
        };
        let total = s.done + s.failed;
        let _ = writeln!(
            md,
            "| {} | {} | {} | {:.3} | {cell} | {pmin:.2} at {vmp:.1} | {speed_ratio} | {power_ratio} | {} of {total} |",
            s.sweep,
            s.bird.name,
            s.bird.body_mass_kg,
            pennycuick::span_m(&s.bird),
            s.done
        );
    }
    md
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_row_gives_the_ratios_to_the_classic_minimum() {
        let bird = Bird::pigeon();
        let (vmp, pmin) = pennycuick::minimum_power(&bird);
        let row = |speed_mps: f64, power_w: f64| SolutionRow {
            speed_mps,
            climb_deg: 0.0,
            class: crate::optimise::OptimumClass::Global,
            values: crate::store::SolutionValues {
                frequency_hz: 3.0,
                elevation_amplitude_deg: 50.0,
                pronation_amplitude_deg: 10.0,
                power_w,
                downstroke_share: 0.5,
                ..Default::default()
            },
            ..Default::default()
        };
        let species = Species {
            sweep: "s".into(),
            bird,
            globals: vec![row(10.0, 5.0), row(2.0 * vmp, 0.5 * pmin), row(20.0, 9.0)],
            done: 7,
            failed: 1,
        };
        let md = markdown(&[species]);
        assert!(md.contains("| 2.00 | 0.50 | 7 of 8 |"), "{md}");
    }
}
