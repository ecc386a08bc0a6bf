//! Gymnasium's `reset(options=...)`: what an episode's start takes as given instead of
//! drawing it ([`EpisodeOptions`]), the table of the options an env takes ([`ResetOption`],
//! by name, with bounds and unit) and their checked reading ([`read_options`]). Unknown names
//! and values out of bounds are refused before anything changes.

use crate::error::Error;

/// What an episode's start takes as given instead of drawing it: the commands of
/// Gymnasium's `reset(options=...)`, and the curriculum level of `QuadCPG-v0` (set by the
/// curriculum's rule or by the option). `None` draws (or applies the rule) as usual. Part of
/// the [`crate::task::common::EpisodeRecord`], so that a replay starts the episode alike.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct EpisodeOptions {
    /// Commanded forward velocity, m/s (`QuadCPG-v0`'s `command_velocity`, `QuadTrot-v0`'s
    /// `target_velocity`).
    pub velocity: Option<f64>,
    /// Commanded yaw rate, rad/s (`QuadCPG-v0`'s `command_yaw_rate`).
    pub yaw_rate: Option<f64>,
    /// Curriculum level, 0 (easiest) to levels − 1 (`QuadCPG-v0`'s `terrain_level`).
    pub level: Option<usize>,
}

/// Which [`EpisodeOptions`] field an option sets.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum OptionField {
    /// [`EpisodeOptions::velocity`].
    Velocity,
    /// [`EpisodeOptions::yaw_rate`].
    YawRate,
    /// [`EpisodeOptions::level`] (an integer).
    Level,
}

/// One option an env's reset takes.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ResetOption {
    /// Its key in the options dict.
    pub name: &'static str,
    /// The field it sets.
    pub field: OptionField,
    /// Smallest and largest value allowed (inclusive), in `unit`.
    pub low: f64,
    /// See `low`.
    pub high: f64,
    /// Unit of the value.
    pub unit: &'static str,
    /// `Some(why)`: this configuration refuses the option, for the reason `why`.
    pub refused: Option<&'static str>,
}

/// Reads the `(name, value)` pairs `given` against the options `table`.
///
/// # Errors
/// [`Error::InvalidParameter`] naming `options` for a name not in `table` (listing those
/// allowed), or naming the option for a refused one, a value outside its bounds or, for a
/// level, one that is not an integer.
pub fn read_options(
    table: &[ResetOption],
    given: &[(String, f64)],
) -> Result<EpisodeOptions, Error> {
    let mut out = EpisodeOptions::default();
    for (name, value) in given {
        let Some(o) = table.iter().find(|o| o.name == name) else {
            let names: Vec<&str> = table.iter().map(|o| o.name).collect();
            return Err(Error::invalid(
                "options",
                format!("a key {name:?}"),
                &format!("keys among {}", names.join(", ")),
            ));
        };
        let key = format!("options[{name:?}]");
        if let Some(why) = o.refused {
            return Err(Error::invalid(&key, value, why));
        }
        let bounds = format!("a value in [{}, {}] {}", o.low, o.high, o.unit);
        if !(o.low..=o.high).contains(value) {
            return Err(Error::invalid(&key, value, &bounds));
        }
        match o.field {
            OptionField::Velocity => out.velocity = Some(*value),
            OptionField::YawRate => out.yaw_rate = Some(*value),
            OptionField::Level => {
                if value.fract() != 0.0 {
                    return Err(Error::invalid(
                        &key,
                        value,
                        &format!("an integer in [{}, {}]", o.low, o.high),
                    ));
                }
                out.level = Some(*value as usize);
            }
        }
    }
    Ok(out)
}

/// The options of `options` that `table` names, as `(name, value)` pairs in table order.
pub fn option_values(table: &[ResetOption], options: &EpisodeOptions) -> Vec<(&'static str, f64)> {
    table
        .iter()
        .filter_map(|o| {
            let v = match o.field {
                OptionField::Velocity => options.velocity,
                OptionField::YawRate => options.yaw_rate,
                OptionField::Level => options.level.map(|l| l as f64),
            };
            v.map(|v| (o.name, v))
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    const TABLE: [ResetOption; 2] = [
        ResetOption {
            name: "v",
            field: OptionField::Velocity,
            low: 0.0,
            high: 1.0,
            unit: "m/s",
            refused: None,
        },
        ResetOption {
            name: "level",
            field: OptionField::Level,
            low: 0.0,
            high: 3.0,
            unit: "-",
            refused: Some("no curriculum"),
        },
    ];

    fn read(pairs: &[(&str, f64)]) -> Result<EpisodeOptions, String> {
        let given: Vec<(String, f64)> = pairs.iter().map(|(k, v)| (k.to_string(), *v)).collect();
        read_options(&TABLE, &given).map_err(|e| e.to_string())
    }

    #[test]
    fn options_are_read_by_name_and_bounded() {
        let o = read(&[("v", 0.3)]).unwrap();
        assert_eq!(o.velocity, Some(0.3));
        assert_eq!(option_values(&TABLE, &o), vec![("v", 0.3)]);
        let err = read(&[("w", 0.3)]).unwrap_err();
        assert!(err.contains("\"w\"") && err.contains("v, level"), "{err}");
        let err = read(&[("v", 1.5)]).unwrap_err();
        assert!(err.contains("[0, 1] m/s"), "{err}");
        let err = read(&[("v", f64::NAN)]).unwrap_err();
        assert!(err.contains("options[\"v\"]"), "{err}");
        let err = read(&[("level", 1.0)]).unwrap_err();
        assert!(err.contains("no curriculum"), "{err}");
    }
}
