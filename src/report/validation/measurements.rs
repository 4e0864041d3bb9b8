//! What pigeons are measured to do: `data/pigeon-measurements.csv`, each value with its source.

/// The measured values, as shipped in `data/pigeon-measurements.csv` (read at build time, so
/// the binary needs no file beside it).
pub const MEASUREMENTS_CSV: &str = include_str!("../../../data/pigeon-measurements.csv");

/// A measured quantity the validation compares (the CSV's `quantity` column).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Quantity {
    /// Wingbeat frequency, Hz, over a range of speeds.
    WingbeatFrequency,
    /// The wings' aerodynamic power per kilogram of body mass, W/kg, at one speed.
    AerodynamicPowerPerBodyMass,
    /// The speed of least power, m/s.
    MinimumPowerSpeed,
    /// The most power the bird can keep up, W, over the speeds it flies level continuously.
    MaximumContinuousPower,
    /// The share of work stored elastically (an input of the `elastic` column, not a prediction).
    ElasticStorageShare,
}

impl Quantity {
    /// Every quantity, in the CSV's order.
    pub const ALL: [Quantity; 5] = [
        Self::WingbeatFrequency,
        Self::AerodynamicPowerPerBodyMass,
        Self::MinimumPowerSpeed,
        Self::MaximumContinuousPower,
        Self::ElasticStorageShare,
    ];

    /// The CSV's name of it.
    pub fn name(self) -> &'static str {
        match self {
            Self::WingbeatFrequency => "wingbeat_frequency",
            Self::AerodynamicPowerPerBodyMass => "aerodynamic_power_per_body_mass",
            Self::MinimumPowerSpeed => "minimum_power_speed",
            Self::MaximumContinuousPower => "maximum_continuous_power",
            Self::ElasticStorageShare => "elastic_storage_share",
        }
    }

    fn parse(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|q| q.name() == name)
    }
}

/// One measured value (a row of the CSV).
#[derive(Debug, Clone, PartialEq)]
pub struct Measurement {
    /// What was measured.
    pub quantity: Quantity,
    /// The flight speeds it holds for, m/s (`None` where it is not tied to a speed).
    pub speeds_mps: Option<(f64, f64)>,
    /// Lower value (equal to `high` for a single value).
    pub low: f64,
    /// Upper value.
    pub high: f64,
    /// Unit of `low` and `high`.
    pub unit: String,
    /// Body mass of the birds measured, kg, where the comparison needs it.
    pub body_mass_kg: Option<f64>,
    /// Short citation; the CSV's comments give the full one.
    pub source: String,
}

impl Measurement {
    /// The value or range as text, with its unit.
    pub fn value_text(&self) -> String {
        let unit = if self.unit.is_empty() {
            String::new()
        } else {
            format!(" {}", self.unit)
        };
        if self.low == self.high {
            format!("{}{unit}", self.low)
        } else {
            format!("{} to {}{unit}", self.low, self.high)
        }
    }

    pub(super) fn speeds_text(&self) -> String {
        match self.speeds_mps {
            Some((a, b)) if a == b => format!("{a} m/s"),
            Some((a, b)) => format!("{a} to {b} m/s"),
            None => "-".into(),
        }
    }
}

/// The shipped measurements; an unknown quantity, a missing or non-numeric value, or a
/// repeated quantity is an error naming the line.
pub fn measurements() -> Result<Vec<Measurement>, String> {
    parse_measurements(MEASUREMENTS_CSV)
}

pub(super) fn parse_measurements(text: &str) -> Result<Vec<Measurement>, String> {
    let mut reader = csv::ReaderBuilder::new()
        .comment(Some(b'#'))
        .from_reader(text.as_bytes());
    let mut out: Vec<Measurement> = Vec::new();
    for record in reader.records() {
        let record = record.map_err(|e| format!("data/pigeon-measurements.csv: {e}"))?;
        let line = record.position().map_or(0, |p| p.line());
        let field = |i: usize| record.get(i).unwrap_or("").trim();
        let at = |what: &str| format!("data/pigeon-measurements.csv line {line}: {what}");
        let number = |i: usize, key: &str| -> Result<Option<f64>, String> {
            let text = field(i);
            if text.is_empty() {
                return Ok(None);
            }
            text.parse::<f64>()
                .ok()
                .filter(|v| v.is_finite())
                .map(Some)
                .ok_or_else(|| at(&format!("`{key}` = `{text}` is not a number")))
        };
        let quantity = Quantity::parse(field(0)).ok_or_else(|| {
            let names: Vec<&str> = Quantity::ALL.iter().map(|q| q.name()).collect();
            at(&format!(
                "unknown quantity `{}`; allowed {}",
                field(0),
                names.join(", ")
            ))
        })?;
        if out.iter().any(|m| m.quantity == quantity) {
            return Err(at(&format!("`{}` is listed twice", quantity.name())));
        }
        let speeds_mps = match (number(1, "speed_low_mps")?, number(2, "speed_high_mps")?) {
            (Some(a), Some(b)) => Some((a, b)),
            (None, None) => None,
            _ => return Err(at("give both speeds or neither")),
        };
        let (Some(low), Some(high)) = (number(3, "low")?, number(4, "high")?) else {
            return Err(at("`low` and `high` are required"));
        };
        if low > high {
            return Err(at(&format!("`low` {low} is above `high` {high}")));
        }
        out.push(Measurement {
            quantity,
            speeds_mps,
            low,
            high,
            unit: field(5).to_string(),
            body_mass_kg: number(6, "body_mass_kg")?,
            source: field(7).to_string(),
        });
    }
    Ok(out)
}
