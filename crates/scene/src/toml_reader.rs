//! A typed, span-aware view of a parsed TOML document: every getter knows the dotted key path
//! and the byte span of the value, so every error it returns points at the offending text.

use crate::error::{Location, SceneError, nearest};
use illum_math::Vec3A;
use std::ops::Range;
use std::path::Path;
use toml::Spanned;
use toml::de::{DeTable, DeValue};

pub type Result<T> = std::result::Result<T, SceneError>;

/// The file being read.
pub struct Source<'t> {
    pub file: &'t Path,
    pub text: &'t str,
}

impl Source<'_> {
    pub fn error(&self, span: Range<usize>, key: &str, message: impl Into<String>) -> SceneError {
        SceneError::new(
            self.file,
            Some(Location::from_span(self.text, span)),
            key,
            message,
        )
    }
}

/// One TOML table with its key path.
#[derive(Clone)]
pub struct Table<'a, 'i> {
    pub src: &'a Source<'a>,
    pub map: &'a DeTable<'i>,
    pub span: Range<usize>,
    pub path: String,
}

/// A value with its span and key path.
pub struct Value<'a, 'i> {
    pub src: &'a Source<'a>,
    pub value: &'a Spanned<DeValue<'i>>,
    pub path: String,
}

fn type_name(v: &DeValue<'_>) -> &'static str {
    match v {
        DeValue::String(_) => "a string",
        DeValue::Integer(_) => "an integer",
        DeValue::Float(_) => "a float",
        DeValue::Boolean(_) => "a boolean",
        DeValue::Datetime(_) => "a date-time",
        DeValue::Array(_) => "an array",
        DeValue::Table(_) => "a table",
    }
}

impl<'a, 'i> Value<'a, 'i> {
    pub fn error(&self, message: impl Into<String>) -> SceneError {
        self.src.error(self.value.span(), &self.path, message)
    }

    fn wrong_type(&self, expected: &str) -> SceneError {
        self.error(format!(
            "expected {expected}, found {}",
            type_name(self.value.get_ref())
        ))
    }

    /// A finite number (integers accepted), representable as f32.
    pub fn f32(&self) -> Result<f32> {
        let (x, written) = match self.value.get_ref() {
            DeValue::Integer(i) => (
                i64::from_str_radix(i.as_str(), i.radix())
                    .map(|v| v as f64)
                    .map_err(|_| self.integer_range(i.as_str()))?,
                i.as_str(),
            ),
            DeValue::Float(f) => (
                f.as_str()
                    .parse::<f64>()
                    .map_err(|_| self.error("not a valid number"))?,
                f.as_str(),
            ),
            _ => return Err(self.wrong_type("a number")),
        };
        if !x.is_finite() {
            let spelled = written.trim_start_matches(['+', '-']);
            return Err(if spelled == "nan" || spelled == "inf" {
                self.error("must be a finite number (nan and inf are not allowed)")
            } else {
                self.error(format!(
                    "{written} is too large for a number (beyond ±1.8e308)"
                ))
            });
        }
        let y = x as f32;
        if !y.is_finite() {
            return Err(self.error(format!("{x} is too large for a 32-bit float")));
        }
        Ok(y)
    }

    fn integer_range(&self, written: &str) -> SceneError {
        self.error(format!(
            "the integer {written} is out of range (beyond 64 bits)"
        ))
    }

    pub fn u32(&self) -> Result<u32> {
        match self.value.get_ref() {
            DeValue::Integer(i) => {
                let v = i64::from_str_radix(i.as_str(), i.radix())
                    .map_err(|_| self.integer_range(i.as_str()))?;
                u32::try_from(v).map_err(|_| {
                    self.error(format!(
                        "must be a non-negative integer below 2^32, found {v}"
                    ))
                })
            }
            _ => Err(self.wrong_type("an integer")),
        }
    }

    pub fn u64(&self) -> Result<u64> {
        match self.value.get_ref() {
            DeValue::Integer(i) => {
                let v = i64::from_str_radix(i.as_str(), i.radix())
                    .map_err(|_| self.integer_range(i.as_str()))?;
                u64::try_from(v)
                    .map_err(|_| self.error(format!("must be a non-negative integer, found {v}")))
            }
            _ => Err(self.wrong_type("an integer")),
        }
    }

    pub fn bool(&self) -> Result<bool> {
        self.value
            .get_ref()
            .as_bool()
            .ok_or_else(|| self.wrong_type("true or false"))
    }

    pub fn str(&self) -> Result<&'a str> {
        match self.value.get_ref() {
            DeValue::String(s) => Ok(s.as_ref()),
            _ => Err(self.wrong_type("a string")),
        }
    }

    /// An array; its items carry paths `key[i]`.
    pub fn array(&self) -> Result<Vec<Value<'a, 'i>>> {
        match self.value.get_ref() {
            DeValue::Array(items) => Ok(items
                .iter()
                .enumerate()
                .map(|(i, v)| Value {
                    src: self.src,
                    value: v,
                    path: format!("{}[{i}]", self.path),
                })
                .collect()),
            _ => Err(self.wrong_type("an array")),
        }
    }

    pub fn floats<const N: usize>(&self) -> Result<[f32; N]> {
        let items = self.array()?;
        if items.len() != N {
            return Err(self.error(format!(
                "expected an array of {N} numbers, found {} item{}",
                items.len(),
                if items.len() == 1 { "" } else { "s" }
            )));
        }
        let mut out = [0.0; N];
        for (o, item) in out.iter_mut().zip(&items) {
            *o = item.f32()?;
        }
        Ok(out)
    }

    pub fn vec3(&self) -> Result<Vec3A> {
        Ok(Vec3A::from(self.floats::<3>()?))
    }

    /// A vector that must have non-zero length (a direction or a normal).
    pub fn direction(&self) -> Result<Vec3A> {
        let v = self.vec3()?;
        if v.abs().max_element() == 0.0 {
            return Err(self.error("must be a non-zero vector"));
        }
        Ok(v)
    }

    /// A number > 0.
    pub fn positive(&self) -> Result<f32> {
        let x = self.f32()?;
        if x > 0.0 {
            Ok(x)
        } else {
            Err(self.error(format!("must be > 0, found {x}")))
        }
    }

    /// A number ≥ 0.
    pub fn non_negative(&self) -> Result<f32> {
        let x = self.f32()?;
        if x >= 0.0 {
            Ok(x)
        } else {
            Err(self.error(format!("must be ≥ 0, found {x}")))
        }
    }

    /// One of a fixed set of words, with a suggestion when misspelt.
    pub fn choice<'w>(&self, options: &[&'w str]) -> Result<&'w str> {
        let s = self.str()?;
        match options.iter().find(|o| **o == s) {
            Some(o) => Ok(o),
            None => {
                let e = self.error(format!(
                    "unknown value \"{s}\"; expected one of: {}",
                    options.join(", ")
                ));
                Err(match nearest(s, options) {
                    Some(n) => e.with_help(format!("did you mean \"{n}\"?")),
                    None => e,
                })
            }
        }
    }

    /// One of a fixed set of words, each standing for a value (a table of `(word, value)`).
    pub fn one_of<T: Copy>(&self, options: &[(&str, T)]) -> Result<T> {
        let words: Vec<&str> = options.iter().map(|o| o.0).collect();
        let word = self.choice(&words)?;
        let i = words.iter().position(|w| *w == word).unwrap_or(0);
        Ok(options[i].1)
    }

    /// An RGB triple with no negative channel.
    pub fn rgb(&self) -> Result<Vec3A> {
        let v = self.vec3()?;
        if v.min_element() < 0.0 {
            return Err(self.error("colour channels must not be negative"));
        }
        Ok(v)
    }

    pub fn table(&self) -> Result<Table<'a, 'i>> {
        match self.value.get_ref() {
            DeValue::Table(map) => Ok(Table {
                src: self.src,
                map,
                span: self.value.span(),
                path: self.path.clone(),
            }),
            _ => Err(self.wrong_type("a table")),
        }
    }
}

impl<'a, 'i> Table<'a, 'i> {
    pub fn key_path(&self, key: &str) -> String {
        if self.path.is_empty() {
            key.to_string()
        } else {
            format!("{}.{key}", self.path)
        }
    }

    /// Error located at the table itself (e.g. a missing key).
    pub fn error(&self, message: impl Into<String>) -> SceneError {
        self.src.error(self.span.clone(), &self.path, message)
    }

    /// Rejects keys not in `allowed`, suggesting the nearest allowed one.
    pub fn check_keys(&self, allowed: &[&str]) -> Result<()> {
        for (k, _) in self.map.iter() {
            let name: &str = k.get_ref();
            if !allowed.contains(&name) {
                let mut e = self
                    .src
                    .error(k.span(), &self.key_path(name), "unknown key");
                e = match nearest(name, allowed) {
                    Some(s) => e.with_help(format!("did you mean `{s}`?")),
                    None => e.with_help(format!("valid keys here: {}", allowed.join(", "))),
                };
                return Err(e);
            }
        }
        Ok(())
    }

    pub fn has(&self, key: &str) -> bool {
        self.map.get(key).is_some()
    }

    pub fn get(&self, key: &str) -> Option<Value<'a, 'i>> {
        self.map.get(key).map(|v| Value {
            src: self.src,
            value: v,
            path: self.key_path(key),
        })
    }

    pub fn require(&self, key: &str) -> Result<Value<'a, 'i>> {
        self.get(key).ok_or_else(|| {
            let what = if self.path.is_empty() {
                "the scene".to_string()
            } else {
                format!("`{}`", self.path)
            };
            self.src.error(
                self.span.clone(),
                &self.key_path(key),
                format!("missing required key `{key}` in {what}"),
            )
        })
    }

    pub fn opt<T>(
        &self,
        key: &str,
        f: impl FnOnce(&Value<'a, 'i>) -> Result<T>,
    ) -> Result<Option<T>> {
        self.get(key).map(|v| f(&v)).transpose()
    }

    pub fn or<T>(
        &self,
        key: &str,
        default: T,
        f: impl FnOnce(&Value<'a, 'i>) -> Result<T>,
    ) -> Result<T> {
        Ok(self.opt(key, f)?.unwrap_or(default))
    }

    /// An array of tables (`[[light]]`); a single table is not accepted. Absent: empty.
    pub fn tables(&self, key: &str) -> Result<Vec<Table<'a, 'i>>> {
        let Some(v) = self.get(key) else {
            return Ok(Vec::new());
        };
        let items = v.array().map_err(|_| {
            v.error(format!(
                "expected an array of tables: write each entry as [[{key}]]"
            ))
        })?;
        items.iter().map(|item| item.table()).collect()
    }

    /// The value of `key` if present, else the table: where an error about `key` points.
    pub fn error_at(&self, key: &str, message: impl Into<String>) -> SceneError {
        match self.get(key) {
            Some(v) => v.error(message),
            None => self.error(message),
        }
    }

    pub fn req<T>(&self, key: &str, f: impl FnOnce(&Value<'a, 'i>) -> Result<T>) -> Result<T> {
        f(&self.require(key)?)
    }
}
