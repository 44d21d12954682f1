//! A line-counting reader for the text format tobj parses for sheen (MTL).
//!
//! tobj reads line by line through `BufRead::lines`, which calls `read_line`: this adapter
//! overrides it, so it knows the line tobj is on (for error messages tobj cannot give) and
//! can look at each line first — note it, mend it, hide it, or refuse it.

use std::io::{BufRead, Read};

/// One line as the adapter hands it to its inspector.
pub(super) struct Line<'a> {
    /// 1-based line number.
    pub number: usize,
    /// The line, with its line ending.
    pub text: &'a str,
    /// Set to hand tobj this text instead (with a line ending).
    pub replace: &'a mut Option<String>,
}

/// Counts lines and shows each to `inspect`; an `Err` from it ends the input there (tobj
/// sees the end of the file) and is kept for [`Counted::refused`].
pub(super) struct Counted<R, F> {
    inner: R,
    line: usize,
    read_failed: bool,
    refused: Option<(usize, String)>,
    inspect: F,
}

impl<R: BufRead, F: FnMut(&mut Line<'_>) -> Result<(), String>> Counted<R, F> {
    pub fn new(inner: R, inspect: F) -> Self {
        Counted {
            inner,
            line: 0,
            read_failed: false,
            refused: None,
            inspect,
        }
    }

    /// The line tobj was on when it stopped: the last one read, or the one that could not
    /// be read.
    pub fn line(&self) -> usize {
        self.line + usize::from(self.read_failed)
    }

    /// The line and message of a refused line, if the inspector refused one.
    pub fn refused(&mut self) -> Option<(usize, String)> {
        self.refused.take()
    }
}

impl<R: BufRead, F> Read for Counted<R, F> {
    fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
        self.inner.read(buf)
    }
}

impl<R: BufRead, F: FnMut(&mut Line<'_>) -> Result<(), String>> BufRead for Counted<R, F> {
    fn fill_buf(&mut self) -> std::io::Result<&[u8]> {
        self.inner.fill_buf()
    }

    fn consume(&mut self, amount: usize) {
        self.inner.consume(amount)
    }

    fn read_line(&mut self, buf: &mut String) -> std::io::Result<usize> {
        if self.refused.is_some() {
            return Ok(0);
        }
        let start = buf.len();
        let n = match self.inner.read_line(buf) {
            Ok(n) => n,
            Err(e) => {
                self.read_failed = true;
                return Err(e);
            }
        };
        if n == 0 {
            return Ok(0);
        }
        self.line += 1;
        let mut replace = None;
        let mut line = Line {
            number: self.line,
            text: &buf[start..],
            replace: &mut replace,
        };
        if let Err(message) = (self.inspect)(&mut line) {
            self.refused = Some((self.line, message));
            buf.truncate(start);
            return Ok(0);
        }
        match replace {
            Some(text) => {
                buf.truncate(start);
                buf.push_str(&text);
                Ok(text.len().max(1))
            }
            None => Ok(n),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lines_are_counted_mended_and_refused() {
        let mut seen = Vec::new();
        let mut c = Counted::new("a\nb\r\nc\nd\n".as_bytes(), |l: &mut Line<'_>| {
            seen.push((l.number, l.text.trim_end().to_string()));
            match l.text.trim_end() {
                "b" => *l.replace = Some("B\n".into()),
                "d" => return Err("no d".into()),
                _ => {}
            }
            Ok(())
        });
        let read: Vec<String> = (&mut c).lines().map(|l| l.unwrap()).collect();
        assert_eq!(read, ["a", "B", "c"]);
        assert_eq!(c.refused(), Some((4, "no d".to_string())));
        drop(c);
        assert_eq!(seen.len(), 4);
    }
}
