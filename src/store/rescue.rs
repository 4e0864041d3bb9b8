//! Reading a sweep out of a damaged SQLite file, for `db pull` (docs/database.md, "Damage"):
//! every table is read past its damage by row-id ranges (a range that SQLite cannot read is
//! halved until the rows it can read are read and the ones it cannot are known), and what the
//! damage took is rebuilt from the sweep's stored definition, so that the copy is a whole,
//! resumable sweep:
//! - a condition whose row is lost is made again from the grid (its tally is recounted);
//! - a job whose row is lost is pending again, from its start (the next run solves it);
//! - a solution whose job's row is lost is placed by its job's id: within a sweep, ids follow
//!   the grid's order of conditions and starts, so the readable jobs of its condition (or of
//!   the sweep) give the start of every id; its job is then done, as it was.
//!
//! Every solution keeps the checksum it was stored with, so `db check` of the copy still finds
//! a value the damage changed.

use super::pull::{AliasRecord, ConditionRecord, JobRecord, Records, SWEEP_SQL, SolutionRecord};
use super::rows::{SOLUTION_VALUE_COLUMNS, SolutionValues};
use super::{Backend, FlightCondition, Store, StoreResult};
use crate::sweep::SweepDefinition;
use sqlx::sqlite::{SqlitePool, SqliteRow};
use std::collections::{BTreeMap, BTreeSet, HashMap};

/// Row ids above any a database of this program holds, for a table whose largest id the
/// damage hides.
const BEYOND_IDS: i64 = 1 << 40;

/// A condition row with its own id and sweep.
#[derive(sqlx::FromRow)]
struct ConditionRow {
    id: i64,
    sweep_id: i64,
    #[sqlx(flatten)]
    record: ConditionRecord,
}

/// A job row with its own id and keys.
#[derive(sqlx::FromRow)]
struct JobRow {
    id: i64,
    sweep_id: i64,
    condition_id: i64,
    #[sqlx(flatten)]
    record: JobFields,
}

/// A job's columns other than its keys.
#[derive(sqlx::FromRow)]
struct JobFields {
    start_index: i64,
    start_frequency_hz: f64,
    start_elevation_amplitude_deg: f64,
    start_pronation_amplitude_deg: f64,
    start_stroke_plane_deg: f64,
    start_extension_amplitude: f64,
    state: String,
    attempts: i64,
    last_error: Option<String>,
    solver_json: Option<String>,
    started_ms: Option<i64>,
    finished_ms: Option<i64>,
    wall_time_s: Option<f64>,
    evaluations: Option<i64>,
    claim_rank: i64,
    infeasibility: Option<String>,
    start_json: Option<String>,
}

/// A solution row with its keys.
#[derive(sqlx::FromRow)]
struct SolutionRow {
    job_id: i64,
    condition_id: i64,
    checksum: Option<String>,
    #[sqlx(flatten)]
    values: SolutionValues,
}

/// Rows of one table read past its damage, and the ids that could not be read.
struct Salvage<T> {
    rows: Vec<T>,
    /// Ranges of ids (inclusive) that SQLite could not read.
    lost: Vec<(i64, i64)>,
}

impl<T> Salvage<T> {
    fn lost_text(&self) -> String {
        let shown: Vec<String> = self
            .lost
            .iter()
            .take(5)
            .map(|&(a, b)| {
                if a == b {
                    a.to_string()
                } else if b >= BEYOND_IDS {
                    format!("{a} and above")
                } else {
                    format!("{a}–{b}")
                }
            })
            .collect();
        let more = if self.lost.len() > 5 {
            format!(" and {} more ranges", self.lost.len() - 5)
        } else {
            String::new()
        };
        format!("ids {}{more}", shown.join(", "))
    }
}

fn database_damage(error: &sqlx::Error) -> bool {
    let sqlx::Error::Database(db) = error else {
        return false;
    };
    // SQLITE_CORRUPT (11) and SQLITE_NOTADB (26), in the extended code's low byte.
    let code: i64 = db.code().and_then(|c| c.parse().ok()).unwrap_or(0);
    matches!(code & 0xff, 11 | 26)
}

/// Reads `table`'s rows by id (`SELECT {columns} FROM {table} NOT INDEXED WHERE id BETWEEN
/// $1 AND $2`: the table's own tree, no index that the damage may have hit), halving every
/// range SQLite cannot read.
async fn salvage<T>(pool: &SqlitePool, table: &str, columns: &str) -> StoreResult<Salvage<T>>
where
    T: for<'r> sqlx::FromRow<'r, SqliteRow> + Send + Unpin,
{
    let highest: Result<Option<i64>, sqlx::Error> =
        sqlx::query_scalar(sqlx::AssertSqlSafe(format!("SELECT MAX(id) FROM {table}")))
            .fetch_one(pool)
            .await;
    let highest = match highest {
        Ok(highest) => highest.unwrap_or(0),
        Err(e) if database_damage(&e) => BEYOND_IDS,
        Err(e) => return Err(e.into()),
    };
    let sql = format!("SELECT {columns} FROM {table} NOT INDEXED WHERE id BETWEEN $1 AND $2");
    let mut rows = Vec::new();
    let mut lost: Vec<(i64, i64)> = Vec::new();
    let mut ranges = vec![(1i64, highest)];
    while let Some((low, high)) = ranges.pop() {
        if low > high {
            continue;
        }
        let read: Result<Vec<T>, sqlx::Error> = sqlx::query_as(sqlx::AssertSqlSafe(sql.clone()))
            .bind(low)
            .bind(high)
            .fetch_all(pool)
            .await;
        match read {
            Ok(found) => rows.extend(found),
            Err(e) if database_damage(&e) => {
                if low == high {
                    match lost.last_mut() {
                        Some(last) if last.1 + 1 == low => last.1 = high,
                        _ => lost.push((low, high)),
                    }
                } else {
                    let middle = low + (high - low) / 2;
                    // The lower half first, so that `lost` grows in order.
                    ranges.push((middle + 1, high));
                    ranges.push((low, middle));
                }
            }
            Err(e) => return Err(e.into()),
        }
    }
    Ok(Salvage { rows, lost })
}

impl Store {
    /// Sweep `name` read out of this damaged SQLite file: every row that can still be read,
    /// and the rest rebuilt from its definition (this module's comment). `unreadable` hears
    /// what was lost, a line per table.
    pub(super) async fn rescue(
        &self,
        name: &str,
        unreadable: &mut Vec<String>,
    ) -> StoreResult<Records> {
        let Backend::Sqlite(pool) = &self.backend else {
            unreachable!("only a SQLite file is rescued");
        };
        let sweep: super::pull::SweepRecord = sqlx::query_as(SWEEP_SQL)
            .bind(name)
            .fetch_optional(pool)
            .await?
            .ok_or_else(|| self.no_sweep(name))?;
        let sweep_id: i64 = sqlx::query_scalar("SELECT id FROM sweeps WHERE name = $1")
            .bind(name)
            .fetch_one(pool)
            .await?;
        let definition = SweepDefinition::from_canonical_json(&sweep.definition_json)?;
        let plan = definition.plan();
        let (conditions, aliases, index_of) =
            rescue_conditions(pool, sweep_id, &plan, name, unreadable).await?;
        let (jobs, place, lost_jobs) = read_jobs(pool, sweep_id, &index_of).await?;
        let read_jobs = jobs.len();
        let starts_per_condition = definition.problem.start_count() as i64;
        let (solutions, solutions_line) =
            read_solutions(pool, &index_of, &place, starts_per_condition, name).await?;
        let all_jobs = every_job(&plan, jobs, &solutions);
        let expected = plan.job_count();
        if read_jobs < expected {
            unreadable.push(format!(
                "`{name}`: jobs: {read_jobs} of {expected} rows read; the {} others are pending again, or done where their solution was read (lost: {lost_jobs})",
                expected - read_jobs
            ));
        }
        unreadable.extend(solutions_line);
        Ok(Records {
            sweep,
            conditions,
            aliases,
            jobs: all_jobs,
            solutions,
        })
    }
}

/// The sweep's conditions: read, else made again from the grid; with the aliases of the plan
/// and each read condition's place by its row id.
async fn rescue_conditions(
    pool: &sqlx::SqlitePool,
    sweep_id: i64,
    plan: &crate::sweep::ExpansionPlan,
    name: &str,
    unreadable: &mut Vec<String>,
) -> StoreResult<(Vec<ConditionRecord>, Vec<AliasRecord>, HashMap<i64, i64>)> {
    let read: Salvage<ConditionRow> = salvage(
        pool,
        "conditions",
        "id, sweep_id, condition_index, speed_mps, climb_deg, vertical_speed_mps, parameters_json, \
         infeasible_reason, solve_time_s, first_start_ms, last_finish_ms, continuation_level, continuation_stage",
    )
    .await?;
    let mut index_of: HashMap<i64, i64> = HashMap::new();
    let mut conditions: BTreeMap<i64, ConditionRecord> = BTreeMap::new();
    let (lost_conditions, lost_any_condition) = (read.lost_text(), !read.lost.is_empty());
    for row in read.rows.into_iter().filter(|r| r.sweep_id == sweep_id) {
        index_of.insert(row.id, row.record.condition_index);
        conditions.insert(row.record.condition_index, row.record);
    }
    let read_conditions = conditions.len();
    let total = plan.condition_count();
    let mut aliases = Vec::new();
    for index in 0..total {
        let planned = plan.condition(index);
        for &climb_deg in &planned.alias_climbs_deg {
            aliases.push(AliasRecord {
                condition_index: index as i64,
                climb_deg,
            });
        }
        conditions.entry(index as i64).or_insert_with(|| {
            let flight = FlightCondition::new(planned.speed_mps, planned.climb_deg);
            ConditionRecord {
                condition_index: index as i64,
                speed_mps: planned.speed_mps,
                climb_deg: planned.climb_deg,
                vertical_speed_mps: planned.speed_mps * flight.climb_rad.sin(),
                parameters_json: planned.parameters.to_json(),
                infeasible_reason: None,
                solve_time_s: 0.0,
                first_start_ms: None,
                last_finish_ms: None,
                continuation_level: planned.continuation_level.map(|l| l as i64),
                continuation_stage: planned
                    .continuation_level
                    .map(|l| if l == 0 { "full" } else { "awaiting" }.to_string()),
            }
        });
    }
    if lost_any_condition || read_conditions < total {
        unreadable.push(format!(
            "`{name}`: conditions: {read_conditions} of {total} rows read; the rest are made again from the grid (lost: {lost_conditions})"
        ));
    }
    Ok((conditions.into_values().collect(), aliases, index_of))
}

/// The sweep's readable jobs by their place, each job row's place by its id, and what was lost.
async fn read_jobs(
    pool: &sqlx::SqlitePool,
    sweep_id: i64,
    index_of: &HashMap<i64, i64>,
) -> StoreResult<(
    BTreeMap<(i64, i64), JobRecord>,
    HashMap<i64, (i64, i64)>,
    String,
)> {
    let columns = "id, sweep_id, condition_id, start_index, start_frequency_hz, start_elevation_amplitude_deg, \
         start_pronation_amplitude_deg, start_stroke_plane_deg, start_extension_amplitude, state, attempts, \
         last_error, solver_json, started_ms, finished_ms, wall_time_s, evaluations, claim_rank, infeasibility, start_json";
    let read: Salvage<JobRow> = salvage(pool, "jobs", columns).await?;
    let lost_jobs = read.lost_text();
    let mut place: HashMap<i64, (i64, i64)> = HashMap::new();
    let mut jobs: BTreeMap<(i64, i64), JobRecord> = BTreeMap::new();
    for row in read.rows.into_iter().filter(|r| r.sweep_id == sweep_id) {
        let Some(&condition_index) = index_of.get(&row.condition_id) else {
            continue;
        };
        let j = row.record;
        place.insert(row.id, (condition_index, j.start_index));
        jobs.insert(
            (condition_index, j.start_index),
            JobRecord {
                condition_index,
                start_index: j.start_index,
                start_frequency_hz: j.start_frequency_hz,
                start_elevation_amplitude_deg: j.start_elevation_amplitude_deg,
                start_pronation_amplitude_deg: j.start_pronation_amplitude_deg,
                start_stroke_plane_deg: j.start_stroke_plane_deg,
                start_extension_amplitude: j.start_extension_amplitude,
                state: j.state,
                attempts: j.attempts,
                last_error: j.last_error,
                solver_json: j.solver_json,
                started_ms: j.started_ms,
                finished_ms: j.finished_ms,
                wall_time_s: j.wall_time_s,
                evaluations: j.evaluations,
                claim_rank: j.claim_rank,
                infeasibility: j.infeasibility,
                start_json: j.start_json,
            },
        );
    }
    Ok((jobs, place, lost_jobs))
}

/// The sweep's readable solutions, each placed by its job's row or, where that is lost, by
/// its id; with the line that says what was lost, if anything was.
async fn read_solutions(
    pool: &sqlx::SqlitePool,
    index_of: &HashMap<i64, i64>,
    place: &HashMap<i64, (i64, i64)>,
    starts_per_condition: i64,
    name: &str,
) -> StoreResult<(Vec<SolutionRecord>, Option<String>)> {
    let columns = format!(
        "job_id, condition_id, checksum, {}",
        SOLUTION_VALUE_COLUMNS.join(", ")
    );
    let read: Salvage<SolutionRow> = salvage(pool, "solutions", &columns).await?;
    let (lost_solutions, lost_any_solution) = (read.lost_text(), !read.lost.is_empty());
    let placer = Placer::of(place, starts_per_condition);
    let mut solutions = Vec::new();
    let mut unplaced = 0;
    let mut placed_by_id = 0;
    for row in read.rows {
        let Some(&condition_index) = index_of.get(&row.condition_id) else {
            continue;
        };
        let start_index = match place.get(&row.job_id) {
            Some(&(_, start)) => start,
            None => match placer.start_of(row.job_id, condition_index) {
                Some(start) => {
                    placed_by_id += 1;
                    start
                }
                None => {
                    unplaced += 1;
                    continue;
                }
            },
        };
        solutions.push(SolutionRecord {
            condition_index,
            start_index,
            values: row.values,
            checksum: row.checksum,
        });
    }
    let mut line = None;
    if lost_any_solution || unplaced > 0 || placed_by_id > 0 {
        let mut text = format!(
            "`{name}`: solutions: {} rows read and copied",
            solutions.len()
        );
        if placed_by_id > 0 {
            text += &format!(", {placed_by_id} of them placed by their job's id");
        }
        if unplaced > 0 {
            text += &format!(", {unplaced} that could not be placed left out");
        }
        if lost_any_solution {
            text += &format!("; lost: {lost_solutions}");
        }
        line = Some(text);
    }
    Ok((solutions, line))
}

/// Every job of the grid: its row where it was read, else pending from its start, or done
/// where its solution was read.
fn every_job(
    plan: &crate::sweep::ExpansionPlan,
    mut jobs: BTreeMap<(i64, i64), JobRecord>,
    solutions: &[SolutionRecord],
) -> Vec<JobRecord> {
    let done: BTreeSet<(i64, i64)> = solutions
        .iter()
        .map(|s| (s.condition_index, s.start_index))
        .collect();
    let mut all_jobs = Vec::with_capacity(plan.job_count());
    let mut starts: Option<(usize, crate::sweep::StartSet)> = None;
    for index in 0..plan.condition_count() {
        let planned = plan.condition(index);
        if starts
            .as_ref()
            .is_none_or(|(id, _)| *id != planned.start_set)
        {
            starts = Some((planned.start_set, plan.start_set(planned.start_set)));
        }
        let set = &starts.as_ref().expect("set above").1;
        // A continuation condition's jobs beyond the plan's (its seeded, probe and escalated
        // starts) are kept as read: their starts came from results, not from the grid.
        let beyond: Vec<(i64, i64)> = jobs
            .range((index as i64, 0)..(index as i64 + 1, 0))
            .map(|(k, _)| *k)
            .filter(|&(_, start)| planned.awaits_starts() || start as usize >= set.points.len())
            .filter(|_| planned.continuation_level.is_some())
            .collect();
        for key in beyond {
            let mut job = jobs.remove(&key).expect("listed above");
            if done.contains(&key) {
                job.state = "done".to_string();
            } else if job.state == "done" {
                job.state = "pending".to_string();
            }
            all_jobs.push(job);
        }
        if planned.awaits_starts() {
            continue;
        }
        for (start, point) in set.points.iter().enumerate() {
            let key = (index as i64, start as i64);
            let mut job = jobs.remove(&key).unwrap_or_else(|| JobRecord {
                condition_index: key.0,
                start_index: key.1,
                start_frequency_hz: point[0],
                start_elevation_amplitude_deg: point[1],
                start_pronation_amplitude_deg: point[2],
                start_stroke_plane_deg: point[3],
                start_extension_amplitude: point[4],
                state: "pending".to_string(),
                attempts: 0,
                last_error: None,
                solver_json: None,
                started_ms: None,
                finished_ms: None,
                wall_time_s: None,
                evaluations: None,
                claim_rank: set.claim_ranks[start],
                infeasibility: None,
                start_json: None,
            });
            if done.contains(&key) {
                job.state = "done".to_string();
            } else if job.state == "done" {
                // Done, but its solution is lost: solved again by the next run.
                job.state = "pending".to_string();
            }
            all_jobs.push(job);
        }
    }
    all_jobs
}

/// Places a job by its id where its row is lost: within a condition a job's id is the id of
/// its start 0 plus its start index, and within a sweep expanded in one go the id of a
/// condition's start 0 is a fixed offset plus its index times its starts. Only an offset on
/// which every readable job agrees is used.
struct Placer {
    /// The id of each condition's start 0, where its readable jobs agree.
    by_condition: HashMap<i64, i64>,
    /// The sweep's offset, where every readable job agrees.
    sweep: Option<i64>,
    starts: i64,
}

impl Placer {
    fn of(place: &HashMap<i64, (i64, i64)>, starts: i64) -> Self {
        let mut by_condition: HashMap<i64, Option<i64>> = HashMap::new();
        let mut sweep: Option<Option<i64>> = None;
        for (&id, &(condition, start)) in place {
            let first = id - start;
            let entry = by_condition.entry(condition).or_insert(Some(first));
            if *entry != Some(first) {
                *entry = None;
            }
            let offset = first - condition * starts;
            sweep = Some(match sweep {
                None => Some(offset),
                Some(Some(o)) if o == offset => Some(o),
                _ => None,
            });
        }
        Self {
            by_condition: by_condition
                .into_iter()
                .filter_map(|(c, first)| Some((c, first?)))
                .collect(),
            sweep: sweep.flatten(),
            starts,
        }
    }

    fn start_of(&self, job_id: i64, condition: i64) -> Option<i64> {
        let first = match self.by_condition.get(&condition) {
            Some(&first) => first,
            None => self.sweep? + condition * self.starts,
        };
        let start = job_id - first;
        (0..self.starts).contains(&start).then_some(start)
    }
}
