//! Reading an env's keyword values against its keyword table (`Given`), shared by the
//! `build_config` of `QuadTrot-v0` ([`crate::task::spec`]) and `QuadCPG-v0`
//! ([`crate::task::quadcpg::spec`]): each reader checks a value's kind and range (or takes the
//! keyword's default), and every error names the keyword, its value and what is allowed.

use crate::error::{check_range, Error};
use crate::task::spec::{Default, Keyword, Kind, Value};

/// Keyword values given to an env's `build_config`, read against that env's keyword table:
/// each reader returns a given value checked against its keyword's kind and range, or the
/// keyword's default. Errors name the keyword, its value and the allowed range.
pub(crate) struct Given<'a> {
    table: &'static [Keyword],
    values: &'a [(String, Value)],
}

impl<'a> Given<'a> {
    /// `values` read against `table`; a name the table lacks is refused, the error listing
    /// the table's names as `one of the {what} …`.
    pub(crate) fn new(
        table: &'static [Keyword],
        what: &str,
        values: &'a [(String, Value)],
    ) -> Result<Given<'a>, Error> {
        for (name, _) in values {
            if !table.iter().any(|k| k.name == name) {
                let names: Vec<&str> = table.iter().map(|k| k.name).collect();
                return Err(Error::invalid(
                    name,
                    "given",
                    &format!("one of the {what} {}", names.join(", ")),
                ));
            }
        }
        Ok(Given { table, values })
    }

    fn keyword(&self, name: &str) -> &'static Keyword {
        self.table
            .iter()
            .find(|k| k.name == name)
            .expect("known keyword")
    }

    /// The value given for `name`, if any (unchecked).
    pub(crate) fn get(&self, name: &str) -> Option<&'a Value> {
        self.values.iter().find(|(n, _)| n == name).map(|(_, v)| v)
    }

    /// A numeric keyword, within its range.
    pub(crate) fn num(&self, name: &str) -> Result<f64, Error> {
        let k = self.keyword(name);
        let x = match (self.get(name), k.default) {
            (Some(Value::Float(x)), _) => *x,
            (None, Default::Float(x)) => x,
            (Some(v), _) => return Err(Error::invalid(name, format!("{v:?}"), "a number")),
            _ => unreachable!("numeric keyword"),
        };
        check_range(name, x, k.low, k.high)
    }

    /// A range keyword: a number `x` (the range `(x, x)`) or a pair `(low, high)` with
    /// `low <= high`, both within the keyword's range (a pair's errors name `name[0]` or
    /// `name[1]`).
    pub(crate) fn range(&self, name: &str) -> Result<(f64, f64), Error> {
        let k = self.keyword(name);
        let (lo, hi, pair) = match (self.get(name), k.default) {
            (Some(Value::Float(x)), _) => (*x, *x, false),
            (Some(Value::Pair(lo, hi)), _) => (*lo, *hi, true),
            (None, Default::Pair(lo, hi)) => (lo, hi, true),
            (None, Default::Float(x)) => (x, x, false),
            (v, _) => {
                return Err(Error::invalid(
                    name,
                    format!("{v:?}"),
                    "a number or (low, high)",
                ))
            }
        };
        let (lo_name, hi_name) = if pair {
            (format!("{name}[0]"), format!("{name}[1]"))
        } else {
            (name.to_string(), name.to_string())
        };
        check_range(&lo_name, lo, k.low, k.high)?;
        check_range(&hi_name, hi, lo, k.high)?;
        Ok((lo, hi))
    }

    /// A flag keyword.
    pub(crate) fn boolean(&self, name: &str) -> Result<bool, Error> {
        match (self.get(name), self.keyword(name).default) {
            (None, Default::Bool(b)) => Ok(b),
            (Some(Value::Bool(b)), _) => Ok(*b),
            (v, _) => Err(Error::invalid(name, format!("{v:?}"), "True or False")),
        }
    }

    /// A choice keyword: one of its names.
    pub(crate) fn text(&self, name: &str) -> Result<String, Error> {
        let k = self.keyword(name);
        let Kind::Choice(choices) = k.kind else {
            unreachable!("choice keyword")
        };
        let s = match (self.get(name), k.default) {
            (Some(Value::Text(s)), _) => s.clone(),
            (None, Default::Text(s)) => s.to_string(),
            (Some(v), _) => format!("{v:?}"),
            _ => unreachable!("text keyword"),
        };
        if choices.contains(&s.as_str()) {
            Ok(s)
        } else {
            Err(Error::invalid(
                name,
                format!("{s:?}"),
                &format!("one of {}", choices.join(", ")),
            ))
        }
    }
}

/// How many `unit`s the value `x` of keyword `name` is (a whole number: within 1e-9 of it),
/// or an error naming `name`, `x` and `unit` as `unit_name` (e.g. `dt = 0.001`).
pub(crate) fn whole_multiple(
    name: &str,
    x: f64,
    unit: f64,
    unit_name: &str,
) -> Result<usize, Error> {
    let n = (x / unit).round();
    if (n * unit - x).abs() > 1e-9 {
        return Err(Error::invalid(
            name,
            x,
            &format!("a multiple of {unit_name}"),
        ));
    }
    Ok(n as usize)
}
