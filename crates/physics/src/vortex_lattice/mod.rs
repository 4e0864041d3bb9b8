//! A prescribed-wake unsteady vortex-lattice method: the reference the wake models are held
//! against (`wingbeat study wake`, docs/model.md section 5). It runs outside the optimiser and
//! has no derivatives; a beat takes seconds.
//!
//! The method is Katz & Plotkin's (*Low-Speed Aerodynamics*, 2nd ed. 2001, sections 12.3 and
//! 13.12) in the project's own words:
//! - the surface is a lattice of `chordwise × spanwise` panels whose vortex rings are set back a
//!   quarter panel (the leading segment on the panel's quarter chord), with the control point at
//!   the panel's three-quarter chord, where the flow may not cross the surface;
//! - at each step the trailing edge sheds one row of wake rings, of the trailing-edge panels'
//!   strength at the step before (the Kutta condition), and the wake's nodes then stay where the
//!   air carries them: the free stream alone (a prescribed, flat wake, not rolled up);
//! - the force on the surface is Kutta-Joukowski's on each of its vortex segments,
//!   `rho·Gamma·(V × dl)` with `V` the air's velocity at the segment relative to it (free
//!   stream, every ring's induced velocity and the surface's own motion), plus the pressure of
//!   the rings' changing strength, `-rho·(dGamma/dt)·A·n` (the unsteady Bernoulli term, which
//!   carries the added mass); this is the force form Simpson, Palacios & Murua (2013, AIAA J.
//!   51:1775) recommend for induced drag;
//! - the power the surface gives the air is `-Σ F·(v - V_inf)` over the same forces at the
//!   velocities of their points relative to the undisturbed air. The method is inviscid, so
//!   over a periodic beat it is the induced power (the kinetic energy left in the wake).

use crate::model::{Model, Wingbeat};
use nalgebra::{DMatrix, DVector};
use std::f64::consts::PI;

type Vec3 = [f64; 3];

fn sub(a: Vec3, b: Vec3) -> Vec3 {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}
fn add(a: Vec3, b: Vec3) -> Vec3 {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}
fn scale(a: Vec3, s: f64) -> Vec3 {
    [a[0] * s, a[1] * s, a[2] * s]
}
fn dot(a: Vec3, b: Vec3) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}
fn cross(a: Vec3, b: Vec3) -> Vec3 {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}
fn lerp(a: Vec3, b: Vec3, s: f64) -> Vec3 {
    add(a, scale(sub(b, a), s))
}

/// A lifting surface at one instant: `(chordwise + 1) × (spanwise + 1)` panel corners, row by
/// row from the leading edge (row 0) to the trailing edge, each row along the span. A panel's
/// normal is the right-hand one of its corners `(i, j) → (i, j+1) → (i+1, j+1) → (i+1, j)`; for
/// a wing along `+y` with its leading edge towards `+x` it points up (`+z`).
#[derive(Debug, Clone, PartialEq)]
pub struct Surface {
    /// Panels along the chord.
    pub chordwise: usize,
    /// Panels along the span.
    pub spanwise: usize,
    /// The corners, m, `nodes_m[i * (spanwise + 1) + j]`.
    pub nodes_m: Vec<Vec3>,
}

impl Surface {
    /// A surface from its leading and trailing edges at each spanwise station, each chord cut
    /// into `chordwise` equal panels.
    pub fn from_chords(leading_m: &[Vec3], trailing_m: &[Vec3], chordwise: usize) -> Self {
        assert_eq!(leading_m.len(), trailing_m.len());
        assert!(leading_m.len() >= 2 && chordwise >= 1);
        let mut nodes_m = Vec::with_capacity((chordwise + 1) * leading_m.len());
        for i in 0..=chordwise {
            let s = i as f64 / chordwise as f64;
            nodes_m.extend(
                leading_m
                    .iter()
                    .zip(trailing_m)
                    .map(|(&l, &t)| lerp(l, t, s)),
            );
        }
        Self {
            chordwise,
            spanwise: leading_m.len() - 1,
            nodes_m,
        }
    }

    fn node(&self, i: usize, j: usize) -> Vec3 {
        self.nodes_m[i * (self.spanwise + 1) + j]
    }
}

/// The air and the time stepping of a lattice run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LatticeSettings {
    /// Air density, kg/m³.
    pub density_kgpm3: f64,
    /// The undisturbed air's velocity in the surface's frame, m/s (`(-V, 0, 0)` for a bird
    /// flying at `V` along `+x`). The wake's nodes move with it.
    pub air_velocity_mps: Vec3,
    /// The time step, s.
    pub time_step_s: f64,
    /// Steps to run, from an impulsive start at `t = 0`.
    pub steps: usize,
    /// The wake's vortex core, m: a wake segment is smoothed within this distance of its line
    /// (`|r1 × r2|²` becomes `|r1 × r2|² + (core·|r0|)²`), so that a wing passing near its
    /// wake sees a finite velocity. The wing's own rings are not smoothed (a segment induces
    /// nothing on its own line), so that their influence on the wing stays exact.
    pub core_m: f64,
    /// The sections' zero-lift angle `alpha_0`, rad: the flow may not cross a panel turned
    /// nose-up by `-alpha_0`, so that a flat lattice lifts as a cambered section does in thin
    /// aerofoil theory (its lift at `alpha` is the flat plate's at `alpha - alpha_0`). 0 for a
    /// flat plate.
    pub zero_lift_angle_rad: f64,
}

/// The lattice's answer at one step.
#[derive(Debug, Clone, PartialEq)]
pub struct LatticeStep {
    /// The time, s.
    pub time_s: f64,
    /// The whole aerodynamic force on the surface, N.
    pub force_n: Vec3,
    /// The force on each spanwise column of panels, N (Kutta-Joukowski on its spanwise
    /// segments, half of each streamwise segment beside it, and its panels' unsteady term).
    pub column_force_n: Vec<Vec3>,
    /// The power the surface gives the air, W: `-Σ F·(v - V_inf)`.
    pub power_w: f64,
}

/// The velocity a straight vortex segment from `a` to `b` of strength `gamma` induces at `p`
/// (Biot-Savart; Katz & Plotkin section 10.4.5), smoothed within `core` (relative to the
/// segment's length) of its line.
#[inline(always)]
fn segment_velocity(p: Vec3, a: Vec3, b: Vec3, gamma: f64, core2: f64) -> Vec3 {
    let r0 = sub(b, a);
    let r1 = sub(p, a);
    let r2 = sub(p, b);
    let c = cross(r1, r2);
    let r0_2 = dot(r0, r0);
    let c2 = dot(c, c);
    let n1 = dot(r1, r1).sqrt();
    let n2 = dot(r2, r2).sqrt();
    // On the line itself (an end, or the segment's own midpoint): nothing.
    if c2 <= 1e-24 * r0_2 * r0_2 || n1 == 0.0 || n2 == 0.0 || r0_2 == 0.0 {
        return [0.0; 3];
    }
    let k = gamma / (4.0 * PI * (c2 + core2 * r0_2)) * (dot(r0, r1) / n1 - dot(r0, r2) / n2);
    scale(c, k)
}

/// A lattice of rings on `rows × cols` nodes, as its segments (by their end nodes' indices)
/// with their net strengths: a segment shared by two rings carries the difference of their
/// strengths. `strength` has one
/// value per ring, `(rows - 1) × (cols - 1)`. Spanwise segments run `(q, j) → (q, j+1)`,
/// streamwise ones `(q, j) → (q+1, j)`.
fn for_each_segment(
    rows: usize,
    cols: usize,
    strength: &dyn Fn(usize, usize) -> f64,
    f: &mut dyn FnMut((usize, usize), (usize, usize), f64),
) {
    let ring = |q: isize, j: isize| -> f64 {
        if q < 0 || j < 0 || q as usize >= rows - 1 || j as usize >= cols - 1 {
            0.0
        } else {
            strength(q as usize, j as usize)
        }
    };
    for q in 0..rows {
        for j in 0..cols - 1 {
            let (qi, ji) = (q as isize, j as isize);
            let gamma = ring(qi, ji) - ring(qi - 1, ji);
            if gamma != 0.0 {
                f((q, j), (q, j + 1), gamma);
            }
        }
    }
    for q in 0..rows - 1 {
        for j in 0..cols {
            let (qi, ji) = (q as isize, j as isize);
            let gamma = ring(qi, ji - 1) - ring(qi, ji);
            if gamma != 0.0 {
                f((q, j), (q + 1, j), gamma);
            }
        }
    }
}

/// The vortex-ring nodes of a surface: each chordwise node moved a quarter panel aft, the
/// trailing edge's a quarter of the last panel past it.
fn ring_nodes(surface: &Surface) -> Vec<Vec3> {
    let (m, s) = (surface.chordwise, surface.spanwise);
    let mut out = Vec::with_capacity((m + 1) * (s + 1));
    for i in 0..=m {
        for j in 0..=s {
            let p = surface.node(i, j);
            out.push(if i < m {
                lerp(p, surface.node(i + 1, j), 0.25)
            } else {
                add(p, scale(sub(p, surface.node(i - 1, j)), 0.25))
            });
        }
    }
    out
}

/// One panel's control point, unit normal, area and centre, and the unit normal of the
/// boundary condition: turned nose-up by `camber_rad` about the span.
fn panel(surface: &Surface, i: usize, j: usize, camber_rad: f64) -> (Vec3, Vec3, f64, Vec3, Vec3) {
    let (a, b) = (surface.node(i, j), surface.node(i, j + 1));
    let (c, d) = (surface.node(i + 1, j + 1), surface.node(i + 1, j));
    let normal = cross(sub(c, a), sub(d, b));
    let length = dot(normal, normal).sqrt();
    let control = scale(add(lerp(a, d, 0.75), lerp(b, c, 0.75)), 0.5);
    let centre = scale(add(add(a, b), add(c, d)), 0.25);
    let normal = scale(normal, 1.0 / length);
    // The chord's direction, leading edge to trailing edge, square to the normal.
    let chord = sub(add(c, d), add(a, b));
    let chord = sub(chord, scale(normal, dot(chord, normal)));
    let chord_length = dot(chord, chord).sqrt();
    let condition = if camber_rad == 0.0 || chord_length == 0.0 {
        normal
    } else {
        let (sin_c, cos_c) = camber_rad.sin_cos();
        add(scale(normal, cos_c), scale(chord, sin_c / chord_length))
    };
    (control, normal, 0.5 * length, centre, condition)
}

/// The lattice at one instant: the surface, its nodes' velocities, its rings and panels.
struct Instant {
    chordwise: usize,
    spanwise: usize,
    /// Panel corners' velocities, m/s, as [`Surface::nodes_m`].
    node_velocity: Surface,
    /// Ring nodes, and their velocities.
    rings: Vec<Vec3>,
    ring_velocity: Vec<Vec3>,
    /// Each panel's control point, normal, area, centre and the boundary condition's normal.
    panels: Vec<(Vec3, Vec3, f64, Vec3, Vec3)>,
}

impl Instant {
    /// The surface at `t`, its velocities by central differences `h` apart.
    fn at(surface_at: &dyn Fn(f64) -> Surface, t: f64, h: f64, camber_rad: f64) -> Self {
        let surface = surface_at(t);
        let (ahead, behind) = (surface_at(t + h), surface_at(t - h));
        let (m, s) = (surface.chordwise, surface.spanwise);
        let node_velocity = Surface {
            chordwise: m,
            spanwise: s,
            nodes_m: ahead
                .nodes_m
                .iter()
                .zip(&behind.nodes_m)
                .map(|(&p, &q)| scale(sub(p, q), 0.5 / h))
                .collect(),
        };
        Self {
            chordwise: m,
            spanwise: s,
            rings: ring_nodes(&surface),
            ring_velocity: ring_nodes(&node_velocity),
            panels: (0..m)
                .flat_map(|i| (0..s).map(move |j| (i, j)))
                .map(|(i, j)| panel(&surface, i, j, camber_rad))
                .collect(),
            node_velocity,
        }
    }

    fn ring_node(&self, i: usize, j: usize) -> Vec3 {
        self.rings[i * (self.spanwise + 1) + j]
    }

    /// A panel's velocity at a point placed between its corners as the control point is
    /// (`chord_share` 0.75) or the centre (0.5).
    fn panel_velocity(&self, i: usize, j: usize, chord_share: f64) -> Vec3 {
        let v = |a: usize, b: usize| self.node_velocity.node(a, b);
        scale(
            add(
                lerp(v(i, j), v(i + 1, j), chord_share),
                lerp(v(i, j + 1), v(i + 1, j + 1), chord_share),
            ),
            0.5,
        )
    }

    /// The velocity the surface's rings of strengths `gamma` induce at `p`.
    fn induced(&self, gamma: &[f64], p: Vec3, core2: f64) -> Vec3 {
        let mut v = [0.0; 3];
        let s = self.spanwise;
        for_each_segment(
            self.chordwise + 1,
            s + 1,
            &|i, j| gamma[i * s + j],
            &mut |(i, j), (k, l), g| {
                let (a, b) = (self.ring_node(i, j), self.ring_node(k, l));
                v = add(v, segment_velocity(p, a, b, g, core2));
            },
        );
        v
    }
}

/// The wake: its node rows (row 0 on the trailing edge now) and its rings' strengths (ring `k`
/// between rows `k` and `k + 1`, `strength[k][j]`).
#[derive(Default)]
struct Wake {
    rows: Vec<Vec<Vec3>>,
    strength: Vec<Vec<f64>>,
}

impl Wake {
    /// One step: the old rows drift with the air, the trailing edge's row is new, and the new
    /// first ring has the trailing-edge panels' strength of the step before.
    fn shed(&mut self, trailing_edge: &[Vec3], drift: Vec3, trailing_strength: Option<&[f64]>) {
        for p in self.rows.iter_mut().flatten() {
            *p = add(*p, drift);
        }
        self.rows.insert(0, trailing_edge.to_vec());
        if let Some(strength) = trailing_strength {
            self.strength.insert(0, strength.to_vec());
        }
    }

    fn velocity(&self, p: Vec3, core2: f64) -> Vec3 {
        let mut v = [0.0; 3];
        if self.strength.is_empty() {
            return v;
        }
        for_each_segment(
            self.rows.len(),
            self.rows[0].len(),
            &|k, j| self.strength[k][j],
            &mut |(q, j), (r, l), g| {
                let (a, b) = (self.rows[q][j], self.rows[r][l]);
                v = add(v, segment_velocity(p, a, b, g, core2));
            },
        );
        v
    }
}

/// The rings' strengths that keep the flow from crossing the surface at its control points.
fn strengths(instant: &Instant, wake: &Wake, air: Vec3, core2: f64) -> Vec<f64> {
    let (m, s) = (instant.chordwise, instant.spanwise);
    let panels = m * s;
    let mut matrix = DMatrix::<f64>::zeros(panels, panels);
    let mut rhs = DVector::<f64>::zeros(panels);
    for (k, &(control, _, _, _, normal)) in instant.panels.iter().enumerate() {
        let relative = add(
            sub(air, instant.panel_velocity(k / s, k % s, 0.75)),
            wake.velocity(control, core2),
        );
        rhs[k] = -dot(relative, normal);
        for (r, entry) in matrix.row_mut(k).iter_mut().enumerate() {
            let (ri, rj) = (r / s, r % s);
            let corners = [
                instant.ring_node(ri, rj),
                instant.ring_node(ri, rj + 1),
                instant.ring_node(ri + 1, rj + 1),
                instant.ring_node(ri + 1, rj),
            ];
            let v = (0..4).fold([0.0; 3], |v, e| {
                add(
                    v,
                    segment_velocity(control, corners[e], corners[(e + 1) % 4], 1.0, 0.0),
                )
            });
            *entry = dot(v, normal);
        }
    }
    // A panel of no area (a wing folded to no span, at the instant it is) carries nothing.
    let largest = instant.panels.iter().map(|g| g.2).fold(0.0, f64::max);
    for (k, g) in instant.panels.iter().enumerate() {
        if g.2 <= 1e-9 * largest || g.2.is_nan() || !matrix[(k, k)].is_normal() {
            matrix.row_mut(k).fill(0.0);
            matrix[(k, k)] = 1.0;
            rhs[k] = 0.0;
        }
    }
    let gamma = matrix
        .lu()
        .solve(&rhs)
        .expect("the lattice's influence matrix is regular");
    gamma.iter().copied().collect()
}

/// The forces and the power at one step: Kutta-Joukowski on every segment of the surface, and
/// on the first wake row's leading segments, which lie on the trailing edge's (so that the edge
/// carries the net of the two: nothing in steady flow); then each panel's unsteady term at the
/// rate `rate[k]` of its strength.
fn loads(
    instant: &Instant,
    wake: &Wake,
    gamma: &[f64],
    rate: Option<&[f64]>,
    settings: &LatticeSettings,
) -> (Vec3, Vec<Vec3>, f64) {
    let (m, s) = (instant.chordwise, instant.spanwise);
    let (rho, air) = (settings.density_kgpm3, settings.air_velocity_mps);
    let core2 = settings.core_m * settings.core_m;
    let mut force = [0.0; 3];
    let mut column_force = vec![[0.0; 3]; s];
    let mut power = 0.0;
    let mut apply = |(i, j): (usize, usize), (k, l): (usize, usize), g: f64, columns: &[usize]| {
        let (a, b) = (instant.ring_node(i, j), instant.ring_node(k, l));
        let mid = scale(add(a, b), 0.5);
        let motion = scale(
            add(
                instant.ring_velocity[i * (s + 1) + j],
                instant.ring_velocity[k * (s + 1) + l],
            ),
            0.5,
        );
        let induced = add(instant.induced(gamma, mid, 0.0), wake.velocity(mid, core2));
        let f = scale(cross(add(sub(air, motion), induced), sub(b, a)), rho * g);
        force = add(force, f);
        for &c in columns {
            column_force[c] = add(column_force[c], scale(f, 1.0 / columns.len() as f64));
        }
        power -= dot(f, sub(motion, air));
    };
    // The first wake row's leading segments, which the trailing edge's carry with them.
    let mut trailing = wake.strength.first().cloned().unwrap_or_default();
    for_each_segment(
        m + 1,
        s + 1,
        &|i, j| gamma[i * s + j],
        &mut |start, end, g| {
            // A spanwise segment belongs to its column, a streamwise one half to each beside it.
            if start.0 != end.0 {
                let columns: Vec<usize> =
                    [start.1.checked_sub(1), (start.1 < s).then_some(start.1)]
                        .into_iter()
                        .flatten()
                        .collect();
                apply(start, end, g, &columns);
            } else if start.0 == m && !trailing.is_empty() {
                apply(
                    start,
                    end,
                    g + std::mem::take(&mut trailing[start.1]),
                    &[start.1],
                );
            } else {
                apply(start, end, g, &[start.1]);
            }
        },
    );
    // Those whose trailing-edge segment carried nothing of its own.
    for (j, g) in trailing.into_iter().enumerate().filter(|&(_, g)| g != 0.0) {
        apply((m, j), (m, j + 1), g, &[j]);
    }
    if let Some(rate) = rate {
        for (k, &(_, normal, area, _, _)) in instant.panels.iter().enumerate() {
            let f = scale(normal, -rho * rate[k] * area);
            force = add(force, f);
            column_force[k % s] = add(column_force[k % s], f);
            power -= dot(f, sub(instant.panel_velocity(k / s, k % s, 0.5), air));
        }
    }
    (force, column_force, power)
}

/// Runs the lattice over `settings.steps` steps of the surface `surface_at(t)`. The surface
/// may move and deform but keeps its panel counts; its points' velocities come from central
/// differences of `surface_at` a thousandth of a step apart.
pub fn simulate(
    surface_at: &dyn Fn(f64) -> Surface,
    settings: &LatticeSettings,
) -> Vec<LatticeStep> {
    let dt = settings.time_step_s;
    let core2 = settings.core_m * settings.core_m;
    let camber = -settings.zero_lift_angle_rad;
    let mut wake = Wake::default();
    let mut previous: Vec<Vec<f64>> = Vec::new();
    let mut out = Vec::with_capacity(settings.steps);
    for step in 0..settings.steps {
        let t = step as f64 * dt;
        let instant = Instant::at(surface_at, t, 1e-3 * dt, camber);
        let (m, s) = (instant.chordwise, instant.spanwise);
        let trailing = &instant.rings[m * (s + 1)..];
        let shed = previous.last().map(|g| &g[(m - 1) * s..]);
        wake.shed(trailing, scale(settings.air_velocity_mps, dt), shed);
        let gamma = strengths(&instant, &wake, settings.air_velocity_mps, core2);
        // The rate of each ring's strength: second order from the two steps before, first
        // order at the first step after the start, none at the start.
        let rate: Option<Vec<f64>> = match previous.as_slice() {
            [] => None,
            [one] => Some(gamma.iter().zip(one).map(|(g, p)| (g - p) / dt).collect()),
            [.., two, one] => Some(
                gamma
                    .iter()
                    .zip(one)
                    .zip(two)
                    .map(|((g, p), q)| (3.0 * g - 4.0 * p + q) / (2.0 * dt))
                    .collect(),
            ),
        };
        let (force, column_force, power) =
            loads(&instant, &wake, &gamma, rate.as_deref(), settings);
        out.push(LatticeStep {
            time_s: t,
            force_n: force,
            column_force_n: column_force,
            power_w: power,
        });
        if previous.len() == 2 {
            previous.remove(0);
        }
        previous.push(gamma);
    }
    out
}

/// Both wings of `model` at `phase` of `wingbeat` as one surface: the right wing (the left's
/// mirror image) from its tip to the root, then the left from the root to its tip, at the
/// model's own spanwise stations (the root, every strip's middle, the tip), each chord cut into
/// `chordwise` panels. The two roots meet on the plane of symmetry, so the lattice carries its
/// lift across the body as a lifting line through the wings' span does.
pub fn both_wings(
    model: &Model,
    wingbeat: &Wingbeat<f64>,
    phase: f64,
    chordwise: usize,
) -> Surface {
    let pose = model.pose(wingbeat, phase);
    let stations = pose.outline_m.len() / 2;
    let leading = &pose.outline_m[..stations];
    let trailing: Vec<Vec3> = pose.outline_m[stations..].iter().rev().copied().collect();
    let mirror = |p: Vec3| [p[0], -p[1], p[2]];
    // A pronated, raised chord swings its ends across the plane of symmetry near the root, so
    // that panels there would turn inside out (and the lattice's equations would be singular
    // at the instant they pass through no width): each station keeps at least a thousandth of
    // the wing's length outboard of the one before.
    let least_step = 1e-3 * model.bird().wing_length_m;
    let join = |edge: &[Vec3]| -> Vec<Vec3> {
        let mut left: Vec<Vec3> = edge.to_vec();
        left[0][1] = 0.0;
        for j in 1..left.len() {
            left[j][1] = left[j][1].max(left[j - 1][1] + least_step);
        }
        let mut out: Vec<Vec3> = left[1..].iter().rev().map(|&p| mirror(p)).collect();
        out.extend_from_slice(&left);
        out
    };
    Surface::from_chords(&join(leading), &join(&trailing), chordwise)
}

/// The lattice's answer for one wingbeat: the means over its last beat.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LatticeBeat {
    /// The induced power, W: the mean power both wings give the air.
    pub induced_power_w: f64,
    /// Both wings' mean force `[x, z]`, N (wind axes).
    pub mean_force_n: [f64; 2],
    /// The time steps per beat it took.
    pub steps_per_beat: usize,
}

/// The least extension the lattice folds a wing to: a lattice of no span is singular. It is
/// the floor of the lifting-line wake's span (`b_min = 0.1·2R`, docs/model.md section 5).
pub const LEAST_EXTENSION: f64 = 0.1;

/// The angle at which `model`'s polar gives no lift at the Reynolds number of the mean chord
/// at `speed_mps`, rad (bisection between -30° and 20°).
pub fn zero_lift_angle_rad(model: &Model, speed_mps: f64) -> f64 {
    let bird = model.bird();
    let mean_chord = bird.mean_chord_m();
    let reynolds = speed_mps.max(1.0) * mean_chord / bird.kinematic_viscosity_m2ps;
    let lift = |alpha: f64| model.polar().coefficients(alpha, reynolds).0;
    let (mut lo, mut hi) = ((-30f64).to_radians(), 20f64.to_radians());
    for _ in 0..60 {
        let mid = 0.5 * (lo + hi);
        if lift(mid) > 0.0 {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    0.5 * (lo + hi)
}

/// Runs the lattice for `beats` beats of `wingbeat` at `speed_mps` (wind axes, so the climb
/// does not enter), from an impulsive start, and averages the last. A step is at most a
/// fortieth of the beat and moves the bird at most `chord_fraction` of the wing's mean chord,
/// so that the wake's rings are no longer than a fraction of a chord. The sections are
/// cambered by the polar's zero-lift angle, and the upstroke's extension is at least
/// [`LEAST_EXTENSION`].
pub fn beat(
    model: &Model,
    speed_mps: f64,
    wingbeat: &Wingbeat<f64>,
    chordwise: usize,
    beats: usize,
    chord_fraction: f64,
) -> LatticeBeat {
    let bird = model.bird();
    let mean_chord = bird.mean_chord_m();
    let period = 1.0 / wingbeat.frequency_hz;
    let steps_per_beat =
        ((speed_mps * period / (chord_fraction * mean_chord)).ceil() as usize).max(40);
    let settings = LatticeSettings {
        density_kgpm3: bird.air_density_kgpm3,
        air_velocity_mps: [-speed_mps, 0.0, 0.0],
        time_step_s: period / steps_per_beat as f64,
        steps: beats * steps_per_beat + 1,
        core_m: 1e-3 * mean_chord,
        zero_lift_angle_rad: zero_lift_angle_rad(model, speed_mps),
    };
    let wingbeat = Wingbeat {
        extension_amplitude: wingbeat.extension_amplitude.max(LEAST_EXTENSION),
        ..*wingbeat
    };
    let surface_at = |t: f64| both_wings(model, &wingbeat, t / period, chordwise);
    let steps = simulate(&surface_at, &settings);
    let last = &steps[steps.len() - steps_per_beat..];
    let n = last.len() as f64;
    LatticeBeat {
        induced_power_w: last.iter().map(|s| s.power_w).sum::<f64>() / n,
        mean_force_n: [
            last.iter().map(|s| s.force_n[0]).sum::<f64>() / n,
            last.iter().map(|s| s.force_n[2]).sum::<f64>() / n,
        ],
        steps_per_beat,
    }
}

#[cfg(test)]
mod tests;
