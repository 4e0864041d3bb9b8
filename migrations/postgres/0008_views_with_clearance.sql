-- The views with the hand's least clearance (`min_hand_clearance_m`), which `solutions` has
-- stored since the first migration but the views did not show: every stored quantity is now a
-- column of every view (src/store/rows.rs's table of them, checked by a test). It is the last
-- column, so that the others keep their places; the views are otherwise 0007's.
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
    s.downstroke_share,
    s.min_hand_clearance_m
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
    v.pronation_offset_deg, v.downstroke_share, v.min_hand_clearance_m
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
    v.pronation_offset_deg, v.downstroke_share, v.min_hand_clearance_m
FROM condition_aliases a
JOIN conditions c ON c.id = a.condition_id
JOIN sweeps sw ON sw.id = c.sweep_id
JOIN solutions_view v ON v.sweep = sw.name AND v.condition_index = c.condition_index
WHERE v.class IN ('global', 'near_global');
