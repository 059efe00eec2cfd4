//! A small line-and-token reader that reports the file, line and field of every error.

use std::path::Path;

use glam::{DQuat, DVec3};

use crate::IoError;

/// The tokens of one line.
pub(crate) struct Tokens<'a> {
    path: &'a Path,
    line: usize,
    text: &'a str,
    toks: Vec<&'a str>,
    pos: usize,
}

impl<'a> Tokens<'a> {
    pub(crate) fn new(path: &'a Path, line: usize, text: &'a str) -> Self {
        Self { path, line, text, toks: text.split_whitespace().collect(), pos: 0 }
    }

    /// The whole line, without surrounding white space.
    pub(crate) fn text(&self) -> &'a str {
        self.text.trim()
    }

    /// The rest of the line from the next token on, as written (`None` at the end).
    pub(crate) fn rest_raw(&self) -> Option<&'a str> {
        let t = self.toks.get(self.pos)?;
        // Every token is a subslice of `text`: its offset is the pointer difference.
        let offset = t.as_ptr() as usize - self.text.as_ptr() as usize;
        Some(self.text[offset..].trim_end())
    }

    /// Consumes the rest of the line.
    pub(crate) fn skip_rest(&mut self) {
        self.pos = self.toks.len();
    }

    /// The tokens not read yet.
    pub(crate) fn remaining(&self) -> &[&'a str] {
        &self.toks[self.pos.min(self.toks.len())..]
    }

    pub(crate) fn line(&self) -> usize {
        self.line
    }

    pub(crate) fn err(&self, field: &str, message: impl Into<String>) -> IoError {
        IoError::Format {
            path: self.path.to_path_buf(),
            line: self.line,
            field: field.to_string(),
            message: message.into(),
        }
    }

    pub(crate) fn len(&self) -> usize {
        self.toks.len()
    }

    pub(crate) fn peek(&self) -> Option<&'a str> {
        self.toks.get(self.pos).copied()
    }

    pub(crate) fn word(&mut self, field: &str) -> Result<&'a str, IoError> {
        let t = self.toks.get(self.pos).copied().ok_or_else(|| self.err(field, "missing value at end of line"))?;
        self.pos += 1;
        Ok(t)
    }

    /// Expects the literal keyword `key`.
    pub(crate) fn key(&mut self, key: &str) -> Result<(), IoError> {
        match self.toks.get(self.pos) {
            Some(&t) if t == key => {
                self.pos += 1;
                Ok(())
            }
            Some(&t) => Err(self.err(key, format!("expected keyword '{key}', found '{t}'"))),
            None => Err(self.err(key, format!("expected keyword '{key}', found end of line"))),
        }
    }

    /// A finite floating-point number.
    pub(crate) fn f64(&mut self, field: &str) -> Result<f64, IoError> {
        let t = self.word(field)?;
        match t.parse::<f64>() {
            Ok(x) if x.is_finite() => Ok(x),
            Ok(_) => Err(self.err(field, format!("expected a finite number, found '{t}'"))),
            Err(_) => Err(self.err(field, format!("expected a number, found '{t}'"))),
        }
    }

    /// A non-negative integer.
    pub(crate) fn u64(&mut self, field: &str) -> Result<u64, IoError> {
        let t = self.word(field)?;
        t.parse::<u64>().map_err(|_| self.err(field, format!("expected a non-negative integer, found '{t}'")))
    }

    /// `key word`.
    pub(crate) fn kv_word(&mut self, key: &str) -> Result<&'a str, IoError> {
        self.key(key)?;
        self.word(key)
    }

    /// An unsigned step count that may be written as a floating-point number (MercuryDPM reads
    /// interaction time stamps as `double`).
    pub(crate) fn step_count(&mut self, field: &str) -> Result<u64, IoError> {
        let t = self.word(field)?;
        if let Ok(n) = t.parse::<u64>() {
            return Ok(n);
        }
        match t.parse::<f64>() {
            Ok(x) if x.is_finite() && x >= 0.0 && x.fract() == 0.0 && x < 1.8e19 => Ok(x as u64),
            _ => Err(self.err(field, format!("expected a non-negative integer, found '{t}'"))),
        }
    }

    /// `key value`.
    pub(crate) fn kv_f64(&mut self, key: &str) -> Result<f64, IoError> {
        self.key(key)?;
        self.f64(key)
    }

    /// `key value` (integer).
    pub(crate) fn kv_u64(&mut self, key: &str) -> Result<u64, IoError> {
        self.key(key)?;
        self.u64(key)
    }

    /// `key x y z`.
    pub(crate) fn kv_vec3(&mut self, key: &str) -> Result<DVec3, IoError> {
        self.key(key)?;
        self.vec3(key)
    }

    pub(crate) fn vec3(&mut self, field: &str) -> Result<DVec3, IoError> {
        Ok(DVec3::new(self.f64(field)?, self.f64(field)?, self.f64(field)?))
    }

    /// `key q0 q1 q2 q3` (scalar part first).
    pub(crate) fn kv_quat(&mut self, key: &str) -> Result<DQuat, IoError> {
        self.key(key)?;
        let w = self.f64(key)?;
        let v = self.vec3(key)?;
        Ok(DQuat::from_xyzw(v.x, v.y, v.z, w))
    }

    pub(crate) fn expect_end(&self) -> Result<(), IoError> {
        match self.peek() {
            None => Ok(()),
            Some(t) => Err(self.err("end of line", format!("unexpected extra token '{t}'"))),
        }
    }
}

/// Non-empty lines of a text with their 1-based numbers.
pub(crate) struct Lines<'a> {
    path: &'a Path,
    lines: Vec<(usize, &'a str)>,
    pos: usize,
}

impl<'a> Lines<'a> {
    pub(crate) fn new(path: &'a Path, text: &'a str) -> Self {
        let lines = text.lines().enumerate().filter(|(_, l)| !l.trim().is_empty()).map(|(i, l)| (i + 1, l)).collect();
        Self { path, lines, pos: 0 }
    }

    pub(crate) fn next_tokens(&mut self, what: &str) -> Result<Tokens<'a>, IoError> {
        match self.lines.get(self.pos) {
            Some(&(n, l)) => {
                self.pos += 1;
                Ok(Tokens::new(self.path, n, l))
            }
            None => Err(IoError::Format {
                path: self.path.to_path_buf(),
                line: self.lines.last().map_or(0, |l| l.0) + 1,
                field: what.to_string(),
                message: "unexpected end of file".into(),
            }),
        }
    }

    pub(crate) fn is_done(&self) -> bool {
        self.pos >= self.lines.len()
    }

    /// The next non-empty line with its number, not consumed.
    pub(crate) fn peek_line(&self) -> Option<(usize, &'a str)> {
        self.lines.get(self.pos).copied()
    }

    /// Consumes the next non-empty line (after [`Self::peek_line`]).
    pub(crate) fn skip_line(&mut self) {
        self.pos += 1;
    }
}
