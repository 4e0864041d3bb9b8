//! The package's inputs: `Bird` and `Polar`, and the `bird` and `polar` arguments that take a
//! path or one of them.

use crate::{raised, refused, refused_argument, to_json, to_python};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::path::{Path, PathBuf};
use std::sync::{Arc, OnceLock};
use wingbeat::input::{InputError, allometric_bird_file, bird_to_toml, load_bird, load_polar};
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

    /// A bird from its body mass (kg), span tip to tip (m) and the area of both wings (m²),
    /// by the published allometry `wingbeat bird` uses. The previous release's `mass`, `span`,
    /// `area` and `body_drag` are still taken, with a `DeprecationWarning`.
    #[staticmethod]
    #[pyo3(signature = (body_mass_kg=None, wing_span_m=None, wing_area_m2=None, name=None,
                        passerine=false, body_drag_coefficient=None, **old))]
    #[allow(clippy::too_many_arguments)]
    fn allometric(
        py: Python<'_>,
        body_mass_kg: Option<f64>,
        wing_span_m: Option<f64>,
        wing_area_m2: Option<f64>,
        name: Option<String>,
        passerine: bool,
        body_drag_coefficient: Option<f64>,
        old: Option<&Bound<'_, PyDict>>,
    ) -> PyResult<Self> {
        let given = [
            body_mass_kg,
            wing_span_m,
            wing_area_m2,
            body_drag_coefficient,
        ];
        let (measured, _) = allometric_measurements(py, given, name, passerine, old, "allometric")?;
        let bird = measured.bird().map_err(refused)?;
        Ok(Self {
            bird: Arc::new(bird),
        })
    }

    /// The bird file of a bird made by `allometric` (what `wingbeat bird` writes), with the
    /// source of every number in its comments.
    #[staticmethod]
    #[pyo3(signature = (body_mass_kg=None, wing_span_m=None, wing_area_m2=None, name=None,
                        passerine=false, body_drag_coefficient=None, source=None, **old))]
    #[allow(clippy::too_many_arguments)]
    fn allometric_file(
        py: Python<'_>,
        body_mass_kg: Option<f64>,
        wing_span_m: Option<f64>,
        wing_area_m2: Option<f64>,
        name: Option<String>,
        passerine: bool,
        body_drag_coefficient: Option<f64>,
        source: Option<String>,
        old: Option<&Bound<'_, PyDict>>,
    ) -> PyResult<String> {
        let given = [
            body_mass_kg,
            wing_span_m,
            wing_area_m2,
            body_drag_coefficient,
        ];
        let (measured, drag_given) =
            allometric_measurements(py, given, name, passerine, old, "allometric_file")?;
        let bird = measured.bird().map_err(refused)?;
        Ok(allometric_bird_file(
            &bird,
            &measured,
            source.as_deref(),
            drag_given,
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

    /// The first 12 hex digits of the SHA-256 of its numbers (as `to_dict` gives them): two
    /// birds of the same name but other numbers differ here.
    #[getter]
    fn hash(&self) -> PyResult<String> {
        let text = serde_json::to_string(&*self.bird).map_err(|e| crate::failure(e.to_string()))?;
        Ok(wingbeat::store::sha256_hex(&text)[..12].to_string())
    }

    fn __repr__(&self) -> PyResult<String> {
        Ok(format!(
            "Bird({:?}, body mass {} kg, wing length {} m, numbers {})",
            self.bird.name,
            self.bird.body_mass_kg,
            self.bird.wing_length_m,
            self.hash()?
        ))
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

/// The measurements `allometric` and `allometric_file` take, by their keys (the previous
/// release's names among `old`, with a warning); and whether a body drag was given.
fn allometric_measurements(
    py: Python<'_>,
    [mass, span, area, drag]: [Option<f64>; 4],
    name: Option<String>,
    passerine: bool,
    old: Option<&Bound<'_, PyDict>>,
    call: &str,
) -> PyResult<(Measurements, bool)> {
    let mut values = [mass, span, area, drag];
    let mut renamed = Vec::new();
    const KEYS: [(&str, &str); 4] = [
        ("mass", "body_mass_kg"),
        ("span", "wing_span_m"),
        ("area", "wing_area_m2"),
        ("body_drag", "body_drag_coefficient"),
    ];
    for (k, v) in old.into_iter().flat_map(|d| d.iter()) {
        let key: String = k.extract()?;
        let Some(i) = KEYS.iter().position(|(before, _)| *before == key) else {
            return Err(refused_argument(
                &key,
                format!(
                    "unknown keyword{}; Bird.{call} takes body_mass_kg, wing_span_m, \
                     wing_area_m2, name, passerine, body_drag_coefficient",
                    wingbeat::options::did_you_mean(&key, KEYS.iter().map(|(_, now)| *now))
                ),
            ));
        };
        let now = KEYS[i].1;
        if values[i].is_some() {
            return Err(refused_argument(
                &key,
                format!("give {now} or {key}, not both"),
            ));
        }
        values[i] = Some(v.extract()?);
        renamed.push(format!("`{key}` is now `{now}`"));
    }
    if !renamed.is_empty() {
        // One warning for the call, as the package's other calls give.
        let message = format!(
            "Bird.{call}: {}; the old names go in the next release",
            renamed.join(", ")
        );
        PyErr::warn(
            py,
            &py.get_type::<pyo3::exceptions::PyDeprecationWarning>(),
            &std::ffi::CString::new(message).map_err(|e| crate::failure(e.to_string()))?,
            1,
        )?;
    }
    let [mass, span, area, drag] = values;
    let missing: Vec<&str> = [mass, span, area]
        .iter()
        .zip(KEYS)
        .filter(|(v, _)| v.is_none())
        .map(|(_, (_, now))| now)
        .collect();
    if !missing.is_empty() {
        return Err(refused_argument(
            missing[0],
            format!("Bird.{call} needs {}", missing.join(", ")),
        ));
    }
    let Some(name) = name else {
        return Err(refused_argument(
            "name",
            format!("Bird.{call} needs the bird's name"),
        ));
    };
    let measured = Measurements {
        name,
        body_mass_kg: mass.unwrap_or_default(),
        span_m: span.unwrap_or_default(),
        wing_area_m2: area.unwrap_or_default(),
        body_drag_coefficient: drag.unwrap_or(DEFAULT_BODY_DRAG_COEFFICIENT),
        body_plan: if passerine {
            BodyPlan::Passerine
        } else {
            BodyPlan::NonPasserine
        },
    };
    Ok((measured, drag.is_some()))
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

    /// A polar from the text of a polar file (CSV).
    #[staticmethod]
    fn from_text(text: &str) -> PyResult<Self> {
        let polar = wingbeat::physics::Polar::from_csv_str(text)
            .map_err(|e| raised(InputError::from_invalid("Polar.from_text(...)", e).into()))?;
        Ok(Self {
            polar: Arc::new(polar),
        })
    }

    /// The text of the polar file it was read from.
    #[getter]
    fn text(&self) -> &str {
        self.polar.source_csv()
    }

    /// Equal when read from the same text (which holds the whole polar).
    fn __eq__(&self, other: &Self) -> bool {
        Arc::ptr_eq(&self.polar, &other.polar)
            || self.polar.source_csv() == other.polar.source_csv()
    }

    /// Pickled as its text, made again by `Polar.from_text`.
    fn __reduce__<'py>(&self, py: Python<'py>) -> PyResult<(Bound<'py, PyAny>, (String,))> {
        let from_text = py.get_type::<Self>().getattr("from_text")?;
        Ok((from_text, (self.polar.source_csv().to_string(),)))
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
