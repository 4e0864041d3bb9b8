-- The views, redefined with their windows partitioned by the sweep's name as well as the
-- condition (the same partitions: a condition belongs to one sweep), so that a query's
-- `WHERE sweep = …` is taken into the views before their windows are computed: both SQLite and
-- PostgreSQL push a filter on a window's partition columns down into it. Before, every query
-- of one sweep classed every solution of the database (176 ms for a 96-job sweep beside the
-- cruise sweep; now 3 ms). The columns and their meaning are unchanged.
DROP VIEW near_global_solutions;
DROP VIEW global_solutions;
DROP VIEW solutions_view;

CREATE VIEW solutions_view AS
SELECT
    s.id AS solution_id,
    sw.name AS sweep,
    c.condition_index,
    c.speed_mps,
    c.climb_deg,
    c.vertical_speed_mps,
    j.start_index,
    s.frequency_hz,
    s.elevation_amplitude_deg,
    s.pronation_amplitude_deg,
    s.stroke_plane_deg,
    s.extension_amplitude,
    s.power_w,
    s.residual_x_n,
    s.residual_z_n,
    s.iterations,
    s.evaluations,
    CASE
        WHEN ROW_NUMBER() OVER (PARTITION BY sw.name, s.condition_id ORDER BY s.power_w, j.start_index) = 1
            THEN 'global'
        WHEN s.power_w <= 1.05 * MIN(s.power_w) OVER (PARTITION BY sw.name, s.condition_id)
            THEN 'near_global'
        ELSE 'local'
    END AS class,
    c.parameters_json AS parameters,
    s.flight_power_w,
    s.induced_power_w,
    s.profile_power_w,
    s.aerodynamic_work_w,
    s.energy_deficit_w,
    s.elevation_offset_deg,
    s.pronation_offset_deg,
    s.downstroke_share
FROM solutions s
JOIN jobs j ON j.id = s.job_id
JOIN conditions c ON c.id = s.condition_id
JOIN sweeps sw ON sw.id = c.sweep_id;

CREATE VIEW global_solutions AS
SELECT * FROM solutions_view WHERE class = 'global'
UNION ALL
SELECT v.solution_id, v.sweep, v.condition_index, v.speed_mps, a.climb_deg, v.vertical_speed_mps,
    v.start_index, v.frequency_hz, v.elevation_amplitude_deg, v.pronation_amplitude_deg,
    v.stroke_plane_deg, v.extension_amplitude, v.power_w, v.residual_x_n, v.residual_z_n,
    v.iterations, v.evaluations, v.class, v.parameters, v.flight_power_w, v.induced_power_w,
    v.profile_power_w, v.aerodynamic_work_w, v.energy_deficit_w, v.elevation_offset_deg,
    v.pronation_offset_deg, v.downstroke_share
FROM condition_aliases a
JOIN conditions c ON c.id = a.condition_id
JOIN sweeps sw ON sw.id = c.sweep_id
JOIN solutions_view v ON v.sweep = sw.name AND v.condition_index = c.condition_index
WHERE v.class = 'global';

-- The paper's black dots: the global run and every run within 5% of it.
CREATE VIEW near_global_solutions AS
SELECT * FROM solutions_view WHERE class IN ('global', 'near_global')
UNION ALL
SELECT v.solution_id, v.sweep, v.condition_index, v.speed_mps, a.climb_deg, v.vertical_speed_mps,
    v.start_index, v.frequency_hz, v.elevation_amplitude_deg, v.pronation_amplitude_deg,
    v.stroke_plane_deg, v.extension_amplitude, v.power_w, v.residual_x_n, v.residual_z_n,
    v.iterations, v.evaluations, v.class, v.parameters, v.flight_power_w, v.induced_power_w,
    v.profile_power_w, v.aerodynamic_work_w, v.energy_deficit_w, v.elevation_offset_deg,
    v.pronation_offset_deg, v.downstroke_share
FROM condition_aliases a
JOIN conditions c ON c.id = a.condition_id
JOIN sweeps sw ON sw.id = c.sweep_id
JOIN solutions_view v ON v.sweep = sw.name AND v.condition_index = c.condition_index
WHERE v.class IN ('global', 'near_global');
