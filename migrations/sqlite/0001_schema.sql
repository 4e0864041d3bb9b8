-- The sweep store. Portable SQL where it can be (no AUTOINCREMENT, no SQLite date functions,
-- ON CONFLICT DO NOTHING, window functions in the views): times are written by the program as
-- Unix milliseconds. Only the integer primary keys are SQLite's own (PostgreSQL: identity).

CREATE TABLE sweeps (
    id INTEGER PRIMARY KEY,
    name TEXT NOT NULL UNIQUE,
    definition_json TEXT NOT NULL,      -- canonical JSON of the whole definition
    definition_hash TEXT NOT NULL,      -- SHA-256 of definition_json
    program_version TEXT NOT NULL,
    created_ms BIGINT NOT NULL
);

CREATE TABLE conditions (
    id INTEGER PRIMARY KEY,
    sweep_id BIGINT NOT NULL REFERENCES sweeps(id) ON DELETE CASCADE,
    condition_index BIGINT NOT NULL,
    speed_mps DOUBLE PRECISION NOT NULL,
    climb_deg DOUBLE PRECISION NOT NULL,
    vertical_speed_mps DOUBLE PRECISION NOT NULL,   -- V·sin(climb), for costs of climbing
    UNIQUE (sweep_id, condition_index)
);

CREATE TABLE jobs (
    id INTEGER PRIMARY KEY,
    sweep_id BIGINT NOT NULL REFERENCES sweeps(id) ON DELETE CASCADE,
    condition_id BIGINT NOT NULL REFERENCES conditions(id) ON DELETE CASCADE,
    start_index BIGINT NOT NULL,
    start_frequency_hz DOUBLE PRECISION NOT NULL,
    start_elevation_amplitude_deg DOUBLE PRECISION NOT NULL,
    start_pronation_amplitude_deg DOUBLE PRECISION NOT NULL,
    start_stroke_plane_deg DOUBLE PRECISION NOT NULL,
    start_extension_amplitude DOUBLE PRECISION NOT NULL,
    state TEXT NOT NULL DEFAULT 'pending'
        CHECK (state IN ('pending', 'running', 'done', 'failed')),
    attempts BIGINT NOT NULL DEFAULT 0,
    last_error TEXT,                    -- why the last attempt did not converge
    solver_json TEXT,                   -- solver settings of a retry, NULL for the sweep's own
    runner_id TEXT,                     -- the runner that holds a running job
    started_ms BIGINT,
    finished_ms BIGINT,
    wall_time_s DOUBLE PRECISION,
    evaluations BIGINT,
    UNIQUE (condition_id, start_index)
);

CREATE INDEX jobs_by_state ON jobs (sweep_id, state);

CREATE TABLE solutions (
    id INTEGER PRIMARY KEY,
    job_id BIGINT NOT NULL UNIQUE REFERENCES jobs(id) ON DELETE CASCADE,
    condition_id BIGINT NOT NULL REFERENCES conditions(id) ON DELETE CASCADE,
    frequency_hz DOUBLE PRECISION NOT NULL,
    elevation_amplitude_deg DOUBLE PRECISION NOT NULL,
    pronation_amplitude_deg DOUBLE PRECISION NOT NULL,
    stroke_plane_deg DOUBLE PRECISION NOT NULL,
    extension_amplitude DOUBLE PRECISION NOT NULL,
    power_w DOUBLE PRECISION NOT NULL,
    residual_x_n DOUBLE PRECISION NOT NULL,
    residual_z_n DOUBLE PRECISION NOT NULL,
    min_hand_clearance_m DOUBLE PRECISION NOT NULL,
    iterations BIGINT NOT NULL,
    evaluations BIGINT NOT NULL
);

CREATE INDEX solutions_by_condition ON solutions (condition_id, power_w);

-- Runners alive on this database, so that jobs left running by a dead process can be reclaimed
-- without stealing those of a live one.
CREATE TABLE runners (
    id TEXT PRIMARY KEY,
    host TEXT NOT NULL,
    pid BIGINT NOT NULL,
    started_ms BIGINT NOT NULL,
    heartbeat_ms BIGINT NOT NULL
);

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
    END AS class
FROM solutions s
JOIN jobs j ON j.id = s.job_id
JOIN conditions c ON c.id = s.condition_id
JOIN sweeps sw ON sw.id = c.sweep_id;

CREATE VIEW global_solutions AS
SELECT * FROM solutions_view WHERE class = 'global';

-- The paper's black dots: the global run and every run within 5% of it.
CREATE VIEW near_global_solutions AS
SELECT * FROM solutions_view WHERE class IN ('global', 'near_global');
