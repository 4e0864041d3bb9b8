-- The energy budget of every stored solution (docs/model.md section 11), both wings, means over
-- the beat, W: flight (V·Fx), induced (-F·v_i), profile (Σ F_j·U_j), the aerodynamic work of the
-- sweep's power formula, and the deficit flight + induced + profile - work (zero to rounding for
-- distributed power). NULL in a solution stored before the budget existed until
-- `wingbeat db upgrade` computes it. The views append the columns after `parameters`, so that
-- the columns before them keep their places.
ALTER TABLE solutions ADD COLUMN flight_power_w DOUBLE PRECISION;
ALTER TABLE solutions ADD COLUMN induced_power_w DOUBLE PRECISION;
ALTER TABLE solutions ADD COLUMN profile_power_w DOUBLE PRECISION;
ALTER TABLE solutions ADD COLUMN aerodynamic_work_w DOUBLE PRECISION;
ALTER TABLE solutions ADD COLUMN energy_deficit_w DOUBLE PRECISION;

DROP VIEW near_global_solutions;
DROP VIEW global_solutions;
DROP VIEW solutions_view;

-- One row per converged run, classed within its condition: the lowest power is global (ties
-- broken by start index), runs within 5% of it near_global, the rest local.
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
        WHEN ROW_NUMBER() OVER (PARTITION BY s.condition_id ORDER BY s.power_w, j.start_index) = 1
            THEN 'global'
        WHEN s.power_w <= 1.05 * MIN(s.power_w) OVER (PARTITION BY s.condition_id)
            THEN 'near_global'
        ELSE 'local'
    END AS class,
    c.parameters_json AS parameters,
    s.flight_power_w,
    s.induced_power_w,
    s.profile_power_w,
    s.aerodynamic_work_w,
    s.energy_deficit_w
FROM solutions s
JOIN jobs j ON j.id = s.job_id
JOIN conditions c ON c.id = s.condition_id
JOIN sweeps sw ON sw.id = c.sweep_id;

CREATE VIEW global_solutions AS
SELECT * FROM solutions_view WHERE class = 'global';

-- The paper's black dots: the global run and every run within 5% of it.
CREATE VIEW near_global_solutions AS
SELECT * FROM solutions_view WHERE class IN ('global', 'near_global');
