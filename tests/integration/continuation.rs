//! The continuation start design (docs/optimiser.md, "Continuation"): a seeded condition
//! reaches the full design's global optimum for a fraction of its evaluations, and a seeded
//! start is the grid's start when given the grid's point.

use wingbeat::optimise::{ProblemSpec, SolverSettings, solve_start, solve_start_at};
use wingbeat::physics::{FlightCondition, Model};
use wingbeat::report::continuation::{Kind, StudyGrid, study};
use wingbeat::sweep::continuation::ContinuationDesign;

#[test]
fn a_start_given_the_grids_point_is_the_grids_start_to_the_bit() {
    let model = Model::pigeon();
    let spec = ProblemSpec::default();
    let settings = SolverSettings::default();
    let condition = FlightCondition::new(13.6, 0.0);
    for index in [0, 121, 242] {
        let by_index = solve_start(&model, condition, &spec, &settings, index);
        let at_point = solve_start_at(
            &model,
            condition,
            &spec,
            &settings,
            index,
            spec.start_point(index),
        );
        assert_eq!(by_index, at_point, "start {index}");
    }
}

#[test]
fn a_seeded_condition_reaches_the_full_designs_optimum_for_a_tenth_of_its_evaluations() {
    // 12 and 14 m/s on the coarse lattice (stride 2); 13 m/s seeded from their optima.
    let grid = StudyGrid {
        speeds_mps: vec![12.0, 13.0, 14.0],
        climbs_deg: vec![0.0],
    };
    let design = ContinuationDesign {
        stride: 2,
        ..Default::default()
    };
    let rows = study(&grid, &design, 2, &mut |_| {});
    assert_eq!(rows.len(), 3);
    let seeded = &rows[1];
    assert_eq!(seeded.speed_mps, 13.0);
    assert_eq!(seeded.level, 1);
    assert!(matches!(seeded.kind, Kind::Seeded(_)), "{:?}", seeded.kind);
    assert!(seeded.seeds >= 1);
    assert!(seeded.same(), "{seeded:?}");
    let ratio = seeded.continuation.evaluations as f64 / seeded.full.evaluations as f64;
    assert!(ratio < 0.1, "{ratio}");
    for coarse in [&rows[0], &rows[2]] {
        assert_eq!(coarse.kind, Kind::Full);
        assert_eq!(coarse.continuation, coarse.full);
    }
}

#[test]
fn a_study_grid_steps_as_a_sweep_files_range_does() {
    // 0.1-steps land on the printed values, the last one included, as `{ from, to, step }`.
    let grid = StudyGrid::stepped((0.0, 0.3, 0.1), (-60.0, 60.0, 20.0));
    assert_eq!(grid.speeds_mps, vec![0.0, 0.1, 0.2, 0.3]);
    assert_eq!(grid.climbs_deg.len(), 7);
}
