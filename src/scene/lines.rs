//! A line-counting reader for the text formats tobj parses (OBJ and MTL).
//!
//! tobj reads line by line through `BufRead::lines`, which calls `read_line`: this adapter
//! overrides it, so it knows the line tobj is on (for error messages tobj cannot give) and
//! can look at each line first — note it, mend it, hide it, or refuse it. [`read_ahead`]
//! runs that reader on a thread of its own, so that tobj's thread only parses.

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

/// Bytes of lines the reading thread hands over at a time: enough that handing them over
/// costs little beside parsing them (64 KiB was no faster), and few, since they are freed
/// into the reading thread's arena, whose free top `malloc_trim` leaves resident: 64 KiB
/// chunks raised the peak of a 500k-triangle OBJ by 0.9 MiB, 16 KiB ones by 0.4.
const CHUNK_BYTES: usize = 1 << 14;

/// Chunks in flight between the threads; what bounds the memory read ahead.
const CHUNKS_AHEAD: usize = 4;

/// Whole lines as [`Counted`] passed them on, and where each ends.
struct Chunk {
    text: String,
    /// End of each line in `text`, line ending included.
    ends: Vec<usize>,
}

/// What the reading thread sends: lines, or the read error that ends them.
enum Sent {
    Lines(Chunk),
    Failed(std::io::Error),
}

/// The receiving end of [`read_ahead`]: hands tobj the lines another thread read, split
/// and inspected, so that the parsing thread only parses. Reading, UTF-8 checking, finding
/// line ends and the inspection were a fifth of loading a 500k-triangle OBJ on one thread.
pub(super) struct Ahead {
    chunks: std::sync::mpsc::Receiver<Sent>,
    chunk: Chunk,
    /// The next line of `chunk`, and the offset in `text` reached within it.
    next: usize,
    at: usize,
    line: usize,
    read_failed: bool,
}

impl Ahead {
    /// As [`Counted::line`].
    pub fn line(&self) -> usize {
        self.line + usize::from(self.read_failed)
    }

    /// The current line's unread text, taking the next chunk if this one is done; empty
    /// at the end of the input.
    fn current(&mut self) -> std::io::Result<&str> {
        while self.next == self.chunk.ends.len() {
            match self.chunks.recv() {
                Ok(Sent::Lines(chunk)) => {
                    self.chunk = chunk;
                    self.next = 0;
                    self.at = 0;
                }
                Ok(Sent::Failed(e)) => {
                    self.read_failed = true;
                    return Err(e);
                }
                // The reading thread is done (or refused a line): the end of the input.
                Err(_) => return Ok(""),
            }
        }
        Ok(&self.chunk.text[self.at..self.chunk.ends[self.next]])
    }

    /// Moves past `n` bytes of the current line.
    fn advance(&mut self, n: usize) {
        self.at += n;
        if self.at == self.chunk.ends[self.next] {
            self.next += 1;
            self.line += 1;
        }
    }
}

impl Read for Ahead {
    fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
        let text = self.current()?.as_bytes();
        let n = text.len().min(buf.len());
        buf[..n].copy_from_slice(&text[..n]);
        if n > 0 {
            self.advance(n);
        }
        Ok(n)
    }
}

impl BufRead for Ahead {
    fn fill_buf(&mut self) -> std::io::Result<&[u8]> {
        self.current().map(str::as_bytes)
    }

    fn consume(&mut self, amount: usize) {
        if amount > 0 {
            self.advance(amount);
        }
    }

    fn read_line(&mut self, buf: &mut String) -> std::io::Result<usize> {
        self.current()?;
        let Some(&end) = self.chunk.ends.get(self.next) else {
            return Ok(0);
        };
        buf.push_str(&self.chunk.text[self.at..end]);
        let n = end - self.at;
        self.at = end;
        self.next += 1;
        self.line += 1;
        // A line mended to nothing is still a line, as with `Counted`.
        Ok(n.max(1))
    }
}

/// Where tobj's lines come from: a [`Counted`] on this thread, or [`Ahead`].
pub(super) enum Source<'a, R, F> {
    Here(&'a mut Counted<R, F>),
    Ahead(Ahead),
}

impl<R: BufRead, F: FnMut(&mut Line<'_>) -> Result<(), String>> Source<'_, R, F> {
    /// The line tobj was on when it stopped, as [`Counted::line`].
    pub fn line(&self) -> usize {
        match self {
            Source::Here(c) => c.line(),
            Source::Ahead(a) => a.line(),
        }
    }
}

impl<R: BufRead, F: FnMut(&mut Line<'_>) -> Result<(), String>> Read for Source<'_, R, F> {
    fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
        match self {
            Source::Here(c) => c.read(buf),
            Source::Ahead(a) => a.read(buf),
        }
    }
}

impl<R: BufRead, F: FnMut(&mut Line<'_>) -> Result<(), String>> BufRead for Source<'_, R, F> {
    fn fill_buf(&mut self) -> std::io::Result<&[u8]> {
        match self {
            Source::Here(c) => c.fill_buf(),
            Source::Ahead(a) => a.fill_buf(),
        }
    }

    fn consume(&mut self, amount: usize) {
        match self {
            Source::Here(c) => c.consume(amount),
            Source::Ahead(a) => a.consume(amount),
        }
    }

    fn read_line(&mut self, buf: &mut String) -> std::io::Result<usize> {
        match self {
            Source::Here(c) => c.read_line(buf),
            Source::Ahead(a) => a.read_line(buf),
        }
    }
}

/// Runs `parse` on the lines of `inner` as a [`Counted`] with `inspect` passes them on,
/// read on a thread of its own while `parse` works (on this one if no thread is to be
/// had); `parse`'s result, and the line and message of a refused line.
pub(super) fn read_ahead<R, F, T>(
    inner: R,
    inspect: F,
    parse: impl FnOnce(&mut Source<'_, R, F>) -> T,
) -> (T, Option<(usize, String)>)
where
    R: BufRead + Send,
    F: FnMut(&mut Line<'_>) -> Result<(), String> + Send,
{
    let mut counted = Counted::new(inner, inspect);
    let mut parse = Some(parse);
    let (send, chunks) = std::sync::mpsc::sync_channel(CHUNKS_AHEAD);
    let out = std::thread::scope(|s| {
        let reading = std::thread::Builder::new()
            .name("sheen-read".into())
            .spawn_scoped(s, || send_lines(&mut counted, send));
        let Ok(handle) = reading else {
            return None;
        };
        let mut ahead = Source::Ahead(Ahead {
            chunks,
            chunk: Chunk {
                text: String::new(),
                ends: Vec::new(),
            },
            next: 0,
            at: 0,
            line: 0,
            read_failed: false,
        });
        let out = parse.take().expect("invariant: parsed once")(&mut ahead);
        // Ends the reading thread's sends if the parser stopped early.
        drop(ahead);
        handle
            .join()
            .unwrap_or_else(|e| std::panic::resume_unwind(e));
        Some(out)
    });
    let out = match (out, parse) {
        (Some(out), _) => out,
        (None, Some(parse)) => parse(&mut Source::Here(&mut counted)),
        (None, None) => unreachable!("invariant: parse runs where the thread was spawned"),
    };
    (out, counted.refused())
}

/// The reading thread of [`read_ahead`]: whole lines, in chunks, until the input ends, a
/// read fails or the receiver is gone.
fn send_lines<R, F>(counted: &mut Counted<R, F>, send: std::sync::mpsc::SyncSender<Sent>)
where
    R: BufRead,
    F: FnMut(&mut Line<'_>) -> Result<(), String>,
{
    loop {
        let mut chunk = Chunk {
            text: String::with_capacity(CHUNK_BYTES + 256),
            ends: Vec::with_capacity(CHUNK_BYTES / 16),
        };
        let mut failed = None;
        while chunk.text.len() < CHUNK_BYTES {
            match counted.read_line(&mut chunk.text) {
                Ok(0) => break,
                Ok(_) => chunk.ends.push(chunk.text.len()),
                Err(e) => {
                    failed = Some(e);
                    break;
                }
            }
        }
        let last = failed.is_some() || chunk.text.len() < CHUNK_BYTES;
        if !chunk.ends.is_empty() && send.send(Sent::Lines(chunk)).is_err() {
            return;
        }
        if let Some(e) = failed {
            let _ = send.send(Sent::Failed(e));
        }
        if last {
            return;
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

    /// Lines, their numbers, a refusal and a read error come out of [`read_ahead`] as out
    /// of [`Counted`], across chunks.
    #[test]
    fn read_ahead_hands_on_what_counted_would() {
        let mut text: Vec<u8> = Vec::new();
        for i in 0..3 * CHUNK_BYTES / 8 {
            text.extend_from_slice(format!("l{i}\r\n").as_bytes());
        }
        let long = "x".repeat(CHUNK_BYTES * 2);
        text.extend_from_slice(format!("{long}\nmend\nlast").as_bytes());
        let inspect = |l: &mut Line<'_>| {
            if l.text.starts_with("mend") {
                *l.replace = Some("mended\n".into());
            }
            if l.text.starts_with("refuse") {
                return Err(format!("refused {}", l.number));
            }
            Ok(())
        };
        let here = {
            let mut c = Counted::new(&text[..], inspect);
            let lines: Vec<String> = (&mut c).lines().map(|l| l.unwrap()).collect();
            (lines, c.line())
        };
        let (ahead, refused) = read_ahead(&text[..], inspect, |s| {
            let lines: Vec<String> = s.lines().map(|l| l.unwrap()).collect();
            (lines, s.line())
        });
        assert_eq!(ahead, here);
        assert_eq!(ahead.0.len(), 3 * CHUNK_BYTES / 8 + 3);
        assert_eq!(ahead.0[ahead.0.len() - 2], "mended");
        assert_eq!(refused, None);

        let mut bad = text.clone();
        bad.extend_from_slice(b"\n\xff\xfe\nafter\n");
        let (stopped, _) = read_ahead(&bad[..], inspect, |s| {
            let failed = s.lines().position(|l| l.is_err());
            (failed, s.line())
        });
        assert_eq!(stopped, (Some(here.1), here.1 + 1));

        let mut refusing = text.clone();
        refusing.extend_from_slice(b"\nrefuse\nafter\n");
        let (n, refused) = read_ahead(&refusing[..], inspect, |s| s.lines().count());
        assert_eq!(n, here.1);
        assert_eq!(refused, Some((n + 1, format!("refused {}", n + 1))));
    }
}
