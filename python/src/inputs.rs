//! The package's inputs: `Bird` and `Polar`, and the `bird` and `polar` arguments that take a
//! path or one of them.

use crate::{raised, refused, refused_argument, to_json, to_python};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::path::{Path, PathBuf};
use std::sync::{Arc, OnceLock};
use wingbeat::input::{allometric_bird_file, bird_to_toml, load_bird, load_polar};
use wingbeat::physics::allometry::{BodyPlan, DEFAULT_BODY_DRAG_COEFFICIENT, Measurements};

/// A bird: the built-in pigeon, a bird file, or one made from measurements by allometry.
#[pyclass(frozen, module = "wingbeat")]
pub(crate) struct Bird {
    bird: Arc<wingbeat::physics::Bird>,
}

#[pymethods]
impl Bird {
    /// A bird from its numbers, with a bird file's keys (docs/bird-file.md): `body_mass_kg`,
    /// `wing_length_m`, ..., `planform = {"span_fraction": [...], "chord_m": [...]}`; checked by
    /// the bird file's rules.
    #[new]
    #[pyo3(signature = (**fields))]
    fn new(fields: Option<&Bound<'_, PyDict>>) -> PyResult<Self> {
        let value = match fields {
            Some(fields) => to_json(fields.as_any(), "Bird")?,
            None => serde_json::json!({}),
        };
        Self::from_value(&value, "Bird(...)")
    }

    /// A bird from a dict with a bird file's keys (what `to_dict` gives).
    #[staticmethod]
    fn from_dict(fields: &Bound<'_, PyDict>) -> PyResult<Self> {
        Self::from_value(
            &to_json(fields.as_any(), "from_dict")?,
            "Bird.from_dict(...)",
        )
    }

    /// A copy with some numbers changed: `pigeon.replace(body_mass_kg=0.45)`.
    #[pyo3(signature = (**changes))]
    fn replace(&self, changes: Option<&Bound<'_, PyDict>>) -> PyResult<Self> {
        let mut value =
            serde_json::to_value(&*self.bird).map_err(|e| crate::failure(e.to_string()))?;
        if let (Some(changes), Some(map)) = (changes, value.as_object_mut()) {
            for (k, v) in changes.iter() {
                let key: String = k.extract()?;
                map.insert(key.clone(), to_json(&v, &key)?);
            }
        }
        Self::from_value(&value, "Bird.replace(...)")
    }

    /// The pigeon of the paper (Table 1) with the stand-in planform.
    #[staticmethod]
    fn pigeon() -> Self {
        Self {
            bird: Arc::clone(pigeon()),
        }
    }

    /// A bird file (TOML, docs/bird-file.md).
    #[staticmethod]
    fn from_file(path: PathBuf) -> PyResult<Self> {
        let bird = load_bird(&path).map_err(|e| raised(e.into()))?;
        Ok(Self {
            bird: Arc::new(bird),
        })
    }

    /// A bird from body mass (kg), span tip to tip (m) and the area of both wings (m²), by the
    /// published allometry `wingbeat bird` uses.
    #[staticmethod]
    #[pyo3(signature = (mass, span, area, name, passerine=false, body_drag=None))]
    fn allometric(
        mass: f64,
        span: f64,
        area: f64,
        name: String,
        passerine: bool,
        body_drag: Option<f64>,
    ) -> PyResult<Self> {
        let bird = measurements(mass, span, area, name, passerine, body_drag)
            .bird()
            .map_err(refused)?;
        Ok(Self {
            bird: Arc::new(bird),
        })
    }

    /// The bird file of a bird made by `allometric` (what `wingbeat bird` writes), with the
    /// source of every number in its comments.
    #[staticmethod]
    #[pyo3(signature = (mass, span, area, name, passerine=false, body_drag=None, source=None))]
    fn allometric_file(
        mass: f64,
        span: f64,
        area: f64,
        name: String,
        passerine: bool,
        body_drag: Option<f64>,
        source: Option<String>,
    ) -> PyResult<String> {
        let measured = measurements(mass, span, area, name, passerine, body_drag);
        let bird = measured.bird().map_err(refused)?;
        Ok(allometric_bird_file(
            &bird,
            &measured,
            source.as_deref(),
            body_drag.is_some(),
        ))
    }

    /// The bird as a bird file (TOML).
    fn to_toml(&self) -> String {
        bird_to_toml(&self.bird)
    }

    /// The bird's numbers as a dict (the keys of a bird file).
    fn to_dict(&self, py: Python<'_>) -> PyResult<Py<PyAny>> {
        let value = serde_json::to_value(&*self.bird).map_err(|e| crate::failure(e.to_string()))?;
        to_python(py, &value)
    }

    fn __eq__(&self, other: &Self) -> bool {
        self.bird == other.bird
    }

    /// A field by its bird-file key: `bird.body_mass_kg`.
    fn __getattr__(&self, py: Python<'_>, key: &str) -> PyResult<Py<PyAny>> {
        let value = serde_json::to_value(&*self.bird).map_err(|e| crate::failure(e.to_string()))?;
        match value.get(key) {
            Some(field) => to_python(py, field),
            None => Err(pyo3::exceptions::PyAttributeError::new_err(format!(
                "a Bird has no field `{key}`{}",
                wingbeat::options::did_you_mean(
                    key,
                    value
                        .as_object()
                        .into_iter()
                        .flat_map(|m| m.keys().map(String::as_str))
                )
            ))),
        }
    }

    // Frozen: a copy may be the object itself (pandas deep-copies a frame's `attrs`).
    fn __copy__(slf: Py<Self>) -> Py<Self> {
        slf
    }

    fn __deepcopy__(slf: Py<Self>, _memo: &Bound<'_, PyAny>) -> Py<Self> {
        slf
    }

    /// Pickled as its numbers, made again by `Bird.from_dict`.
    fn __reduce__<'py>(&self, py: Python<'py>) -> PyResult<(Bound<'py, PyAny>, (Py<PyAny>,))> {
        let from_dict = py.get_type::<Self>().getattr("from_dict")?;
        Ok((from_dict, (self.to_dict(py)?,)))
    }

    /// Its name.
    #[getter]
    fn name(&self) -> String {
        self.bird.name.clone()
    }

    fn __repr__(&self) -> String {
        format!(
            "Bird({:?}, body mass {} kg, wing length {} m)",
            self.bird.name, self.bird.body_mass_kg, self.bird.wing_length_m
        )
    }
}

impl Bird {
    /// The object for a bird the library holds.
    pub(crate) fn wrap(bird: Arc<wingbeat::physics::Bird>) -> Self {
        Self { bird }
    }

    fn from_value(value: &serde_json::Value, source: &str) -> PyResult<Self> {
        let bird = wingbeat::input::bird_from_value(value, source).map_err(|e| raised(e.into()))?;
        Ok(Self {
            bird: Arc::new(bird),
        })
    }
}

fn measurements(
    mass: f64,
    span: f64,
    area: f64,
    name: String,
    passerine: bool,
    body_drag: Option<f64>,
) -> Measurements {
    Measurements {
        name,
        body_mass_kg: mass,
        span_m: span,
        wing_area_m2: area,
        body_drag_coefficient: body_drag.unwrap_or(DEFAULT_BODY_DRAG_COEFFICIENT),
        body_plan: if passerine {
            BodyPlan::Passerine
        } else {
            BodyPlan::NonPasserine
        },
    }
}

/// A section polar: the built-in NACA 6409 table or a CSV file (`reynolds,alpha_deg,cl,cd`).
#[pyclass(frozen, module = "wingbeat")]
pub(crate) struct Polar {
    polar: Arc<wingbeat::physics::Polar>,
}

impl Polar {
    /// The object for a polar the library holds.
    pub(crate) fn wrap(polar: Arc<wingbeat::physics::Polar>) -> Self {
        Self { polar }
    }
}

#[pymethods]
impl Polar {
    /// The built-in polar.
    #[staticmethod]
    fn default() -> Self {
        Self {
            polar: Arc::clone(naca6409()),
        }
    }

    /// A polar file.
    #[staticmethod]
    fn from_csv(path: PathBuf) -> PyResult<Self> {
        let polar = load_polar(&path).map_err(|e| raised(e.into()))?;
        Ok(Self {
            polar: Arc::new(polar),
        })
    }

    /// `(cl, cd)` at angle of attack `alpha_deg` (degrees, any value) and Reynolds number.
    fn coefficients(&self, alpha_deg: f64, reynolds: f64) -> (f64, f64) {
        self.polar.coefficients(alpha_deg.to_radians(), reynolds)
    }

    /// The high-angle model's parameters by their polar-file keys (docs/model.md section 4).
    #[getter]
    fn high_angle(&self) -> std::collections::BTreeMap<&'static str, f64> {
        let values = self.polar.high_angle().values();
        wingbeat::physics::polar::HIGH_ANGLE_PARAMETERS
            .iter()
            .map(|(key, _)| *key)
            .zip(values)
            .collect()
    }

    /// The same table: a polar is compared as the object it was read into.
    fn __eq__(&self, other: &Self) -> bool {
        Arc::ptr_eq(&self.polar, &other.polar)
    }

    fn __copy__(slf: Py<Self>) -> Py<Self> {
        slf
    }

    fn __deepcopy__(slf: Py<Self>, _memo: &Bound<'_, PyAny>) -> Py<Self> {
        slf
    }

    fn __repr__(&self) -> String {
        format!(
            "Polar(Reynolds numbers {:?})",
            self.polar.reynolds_numbers()
        )
    }
}

pub(crate) fn pigeon() -> &'static Arc<wingbeat::physics::Bird> {
    static PIGEON: OnceLock<Arc<wingbeat::physics::Bird>> = OnceLock::new();
    PIGEON.get_or_init(|| Arc::new(wingbeat::physics::Bird::pigeon()))
}

pub(crate) fn naca6409() -> &'static Arc<wingbeat::physics::Polar> {
    static POLAR: OnceLock<Arc<wingbeat::physics::Polar>> = OnceLock::new();
    POLAR.get_or_init(|| Arc::new(wingbeat::physics::Polar::default_naca6409()))
}

/// A `bird` argument: a path or a `Bird`.
pub(crate) fn bird_argument(value: &Bound<'_, PyAny>) -> PyResult<Arc<wingbeat::physics::Bird>> {
    path_or_object(Some(value), "bird", pigeon(), |b: &Bird| &b.bird, load_bird)
}

/// A `polar` argument: a path or a `Polar`.
pub(crate) fn polar_argument(value: &Bound<'_, PyAny>) -> PyResult<Arc<wingbeat::physics::Polar>> {
    path_or_object(
        Some(value),
        "polar",
        naca6409(),
        |p: &Polar| &p.polar,
        load_polar,
    )
}

/// The one rule for both: `None` is the built-in, an object of class `C` is used as is, and
/// anything else must be a path to a file that `load` reads.
fn path_or_object<C, T, E>(
    value: Option<&Bound<'_, PyAny>>,
    argument: &str,
    built_in: &Arc<T>,
    inner: impl Fn(&C) -> &Arc<T>,
    load: impl Fn(&Path) -> Result<T, E>,
) -> PyResult<Arc<T>>
where
    C: pyo3::PyClass<Frozen = pyo3::pyclass::boolean_struct::True> + Sync,
    E: Into<wingbeat::Error>,
{
    let Some(value) = value.filter(|v| !v.is_none()) else {
        return Ok(Arc::clone(built_in));
    };
    if let Ok(object) = value.cast::<C>() {
        return Ok(Arc::clone(inner(object.get())));
    }
    let path: PathBuf = value.extract().map_err(|_| {
        refused_argument(
            argument,
            format!(
                "expected a path or a wingbeat.{}",
                <C as pyo3::PyClass>::NAME
            ),
        )
    })?;
    load(&path).map(Arc::new).map_err(|e| raised(e.into()))
}
