//! `wingbeat-bench`: measures evaluations per second (f64 and dual-number gradients).
use std::time::Instant;
use wingbeat::physics::scalar::seed;
use wingbeat::physics::{FlightCondition, Gradient5, Model, Wingbeat};

fn main() {
    let model = Model::pigeon();
    let condition = FlightCondition::new(13.6, 0.0);
    let wb = Wingbeat::from_degrees(5.1, 36.0, 20.0, -10.0, 1.0);
    let x = wb.to_array();
    let wd = Wingbeat::<Gradient5> {
        frequency_hz: seed(x[0], 0),
        elevation_amplitude: seed(x[1], 1),
        pronation_amplitude: seed(x[2], 2),
        stroke_plane: seed(x[3], 3),
        extension_amplitude: seed(x[4], 4),
    };
    for (name, reps) in [("f64", 4000), ("dual", 1000)] {
        let start = Instant::now();
        let mut acc = 0.0;
        for _ in 0..reps {
            acc += if name == "f64" {
                model.evaluate(&condition, std::hint::black_box(&wb)).power_w
            } else {
                model.evaluate(&condition, std::hint::black_box(&wd)).power_w.re
            };
        }
        let dt = start.elapsed().as_secs_f64() / reps as f64;
        println!("{name}: {:.1} us per evaluation ({:.0}/s) {acc}", dt * 1e6, 1.0 / dt);
    }
}
