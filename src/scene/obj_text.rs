//! OBJ text, one stretch of whole lines at a time: the records its lines hold, with every
//! index resolved as far as that stretch alone allows.
//!
//! A file is read in stretches so that two of them can be parsed at once (see `obj.rs`).
//! A stretch's positive indices are already global (OBJ counts from the file's start);
//! only a relative (negative) index needs to know how many vertices came before it. A
//! stretch read without that knowledge keeps its relative position and normal indices
//! aside ([`Deferred`]) until its predecessor is done, and stops at a relative texture
//! index, to be read again then: a stretch's texture indices are always global.
//!
//! What each line means is tobj's reading of OBJ, which sheen used before this reader and
//! which `tests/obj_reader.rs` compares it with: `v x y z [w | r g b]` (a `w` divides the
//! coordinates, colours are skipped), `vt u v`, `vn x y z`, `f` and `l` as polygons of
//! `v`, `v/vt`, `v//vn` or `v/vt/vn` corners, `o` and `g` ending an object, every other
//! keyword ignored. Words are split at Unicode whitespace, as `str::split_whitespace` does.

use super::validate::MAX_COORD;
use glam::{DVec2, DVec3};

/// Marks a corner without a normal (or texture coordinate) index.
pub(super) const MISSING: u32 = u32::MAX;
/// Marks a normal index that no file this size could satisfy.
pub(super) const BEYOND: u32 = u32::MAX - 1;

/// How many of each record a stretch holds, or the lines before a stretch defined.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub(super) struct Counts {
    pub lines: usize,
    pub positions: usize,
    pub texcoords: usize,
    pub normals: usize,
    pub polygons: usize,
    pub corners: usize,
}

impl Counts {
    /// `self` followed by `more`.
    pub fn plus(&self, more: &Counts) -> Counts {
        Counts {
            lines: self.lines + more.lines,
            positions: self.positions + more.positions,
            texcoords: self.texcoords + more.texcoords,
            normals: self.normals + more.normals,
            polygons: self.polygons + more.polygons,
            corners: self.corners + more.corners,
        }
    }
}

/// An `o` or `g` line: the object before it ends there if it has faces.
#[derive(Clone, Copy, Debug)]
pub(super) struct Break {
    /// What the stretch had defined before this line.
    pub at: Counts,
    /// The largest texture coordinate index of the faces since the previous break.
    pub max_texcoord: Option<TexIndex>,
}

/// The largest texture coordinate index of some faces, where it was first written: an
/// object's texture indices can only be checked once it ends (its faces may use `vt` lines
/// after them), and then the error still names the line.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) struct TexIndex {
    /// 0-based and global; a relative index before the first wraps to a huge one.
    pub index: u64,
    /// The index as the file wrote it.
    pub written: i64,
    /// 1-based line, in the stretch until the stretch is appended, then in the file.
    pub line: usize,
}

impl TexIndex {
    /// The larger of `a` and `b`, the earlier (`a`) where they are equal, so that the line
    /// named is the first that wrote it however the file was cut.
    pub fn max(a: Option<TexIndex>, b: Option<TexIndex>) -> Option<TexIndex> {
        match (a, b) {
            (Some(a), Some(b)) if b.index > a.index => Some(b),
            (Some(a), _) => Some(a),
            (None, b) => b,
        }
    }
}

/// The records of one stretch; line numbers and polygon indices count from its start.
#[derive(Debug, Default)]
pub(super) struct Piece {
    pub positions: Vec<DVec3>,
    pub normals: Vec<DVec3>,
    /// `vt` lines' (u, v); a third number is dropped, as tobj drops it.
    pub texcoords: Vec<DVec2>,
    /// Per corner: a 0-based position index (global), and a normal index (global),
    /// [`MISSING`] or [`BEYOND`].
    pub corners: Vec<[u32; 2]>,
    /// Per corner beside `corners`: a texture coordinate index (global), [`MISSING`] or
    /// [`BEYOND`]; empty until the stretch's first corner with one, so that a file without
    /// texture indices has no table to fill.
    pub corner_uvs: Vec<u32>,
    pub arities: Vec<u32>,
    pub breaks: Vec<Break>,
    /// The largest texture coordinate index of the faces after the last break.
    pub max_texcoord: Option<TexIndex>,
    /// `mtllib` lines: 1-based line, the rest of the line.
    pub libraries: Vec<(usize, String)>,
    /// `usemtl` lines: 1-based line, the material name, the polygons before it.
    pub uses: Vec<(usize, String, usize)>,
    /// The stretch's totals (`lines` counts its line breaks).
    pub counts: Counts,
    /// Relative position and normal indices read without the counts before the stretch.
    pub deferred: Vec<Deferred>,
}

/// A relative index of a stretch read without its base: [`Deferred::resolve`] finishes it
/// once the counts before the stretch are known.
#[derive(Clone, Copy, Debug)]
pub(super) struct Deferred {
    /// The corner, in the stretch.
    pub corner: usize,
    /// 0 for the position, 1 for the normal.
    pub slot: usize,
    /// The index counted from the stretch's first position or normal (negative: before it).
    pub index: i64,
    /// The index as the file wrote it.
    pub written: i64,
    /// 1-based line, in the stretch.
    pub line: usize,
}

impl Deferred {
    /// The corner's index once `before` is known, as a stretch read with it would have
    /// had it; `Err` for a position before the file's first.
    pub fn resolve(&self, before: &Counts) -> Result<u32, String> {
        let base = [before.positions, before.normals][self.slot] as i64;
        let index = base + self.index;
        match (self.slot, index) {
            (0, i) if i < 0 => Err(format!(
                "face corner index {} refers to no vertex",
                self.written
            )),
            // -1 reads as no index, as in tobj.
            (_, -1) => Ok(MISSING),
            (_, i) if i < 0 => Ok(BEYOND),
            (_, i) => Ok(i as u32),
        }
    }
}

/// Why a stretch stopped.
#[derive(Debug, PartialEq)]
pub(super) enum Stop {
    /// Line `line` (1-based, in the stretch) is not usable OBJ; `record` is the vertex or
    /// normal it defines, counted in the stretch from 0, for the message to number.
    Bad {
        line: usize,
        record: Option<Record>,
        message: String,
    },
    /// A relative texture index needs the counts of the lines before the stretch.
    NeedsBase,
}

/// A vertex, normal or texture coordinate of a stretch, by its 0-based index there.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum Record {
    Vertex(usize),
    Normal(usize),
    Texcoord(usize),
}

impl Record {
    /// "vertex N", "normal N" or "texture coordinate N", numbered from 1 in the file as
    /// faces number them.
    pub fn name(self, before: &Counts) -> String {
        match self {
            Record::Vertex(i) => format!("vertex {}", before.positions + i + 1),
            Record::Normal(i) => format!("normal {}", before.normals + i + 1),
            Record::Texcoord(i) => format!("texture coordinate {}", before.texcoords + i + 1),
        }
    }
}

fn bad(line: usize, message: impl Into<String>) -> Stop {
    Stop::Bad {
        line,
        record: None,
        message: message.into(),
    }
}

fn bad_record(line: usize, record: Record, message: String) -> Stop {
    Stop::Bad {
        line,
        record: Some(record),
        message,
    }
}

impl Piece {
    /// An empty piece whose tables already have storage: made on the thread that frees
    /// them, so that growing them on another thread still takes memory from this one's
    /// heap (glibc grows a block in the arena it came from). Grown from nothing on a
    /// worker, the tables stayed in the worker's arena, whose free top `malloc_trim`
    /// leaves resident: 2.1 MiB more peak on the 500k-triangle OBJ.
    pub fn reserved() -> Piece {
        const RECORDS: usize = 4096;
        Piece {
            positions: Vec::with_capacity(RECORDS),
            normals: Vec::with_capacity(RECORDS),
            texcoords: Vec::with_capacity(RECORDS),
            corners: Vec::with_capacity(3 * RECORDS),
            corner_uvs: Vec::with_capacity(3 * RECORDS),
            arities: Vec::with_capacity(RECORDS),
            breaks: Vec::with_capacity(16),
            libraries: Vec::with_capacity(1),
            uses: Vec::with_capacity(16),
            deferred: Vec::with_capacity(16),
            ..Piece::default()
        }
    }

    fn clear(&mut self) {
        self.positions.clear();
        self.normals.clear();
        self.texcoords.clear();
        self.corners.clear();
        self.corner_uvs.clear();
        self.arities.clear();
        self.breaks.clear();
        self.max_texcoord = None;
        self.libraries.clear();
        self.uses.clear();
        self.deferred.clear();
        self.counts = Counts::default();
    }
}

/// Parses `bytes`, whole lines, that follow the lines `before` counts (`None`: not known),
/// into `piece`.
pub(super) fn read(bytes: &[u8], before: Option<&Counts>, piece: &mut Piece) -> Result<(), Stop> {
    piece.clear();
    let text = std::str::from_utf8(bytes).map_err(|e| {
        let line = 1 + bytes[..e.valid_up_to()]
            .iter()
            .filter(|&&b| b == b'\n')
            .count();
        bad(line, "is not UTF-8 text")
    })?;
    // Every line's words are split the same way: ASCII text (nearly every file) by bytes,
    // any other by `split_whitespace`, which also knows the non-ASCII spaces.
    let ascii = text.is_ascii();
    // `split` gives one line more than there are line breaks.
    let mut breaks = 0;
    for (i, line) in text.split('\n').enumerate() {
        breaks = i;
        let number = i + 1;
        if ascii {
            piece.line(number, line, AsciiWords(line), before)?;
        } else {
            piece.line(number, line, line.split_whitespace(), before)?;
        }
    }
    piece.counts.lines = breaks;
    piece.counts.positions = piece.positions.len();
    piece.counts.normals = piece.normals.len();
    piece.counts.polygons = piece.arities.len();
    piece.counts.corners = piece.corners.len();
    Ok(())
}

/// Words of an ASCII line, split where `char::is_whitespace` splits.
struct AsciiWords<'a>(&'a str);

fn is_space(b: u8) -> bool {
    b == b' ' || (b'\t'..=b'\r').contains(&b)
}

impl<'a> Iterator for AsciiWords<'a> {
    type Item = &'a str;

    fn next(&mut self) -> Option<&'a str> {
        let bytes = self.0.as_bytes();
        let start = bytes.iter().position(|&b| !is_space(b))?;
        let end = bytes[start..]
            .iter()
            .position(|&b| is_space(b))
            .map_or(bytes.len(), |n| start + n);
        let word = &self.0[start..end];
        self.0 = &self.0[end..];
        Some(word)
    }
}

/// The rest of a line after its first word (`mtllib`, `usemtl`), trimmed.
fn rest_of(text: &str, keyword: &str) -> String {
    text.trim_start()[keyword.len()..].trim().to_string()
}

/// `N` numbers from `words`, or `None` if there are fewer or one is not a number.
fn numbers<'a, const N: usize>(words: &mut impl Iterator<Item = &'a str>) -> Option<[f64; N]> {
    let mut out = [0.0; N];
    for v in &mut out {
        *v = words.next()?.parse().ok()?;
    }
    Some(out)
}

/// The `/`-separated parts of a face corner, as `str::split('/')` gives them (whose
/// general searcher cost a tenth of the parse).
fn corner_parts(word: &str) -> impl Iterator<Item = &str> {
    let mut rest = Some(word);
    std::iter::from_fn(move || {
        let r = rest?;
        match r.bytes().position(|b| b == b'/') {
            Some(i) => {
                rest = Some(&r[i + 1..]);
                Some(&r[..i])
            }
            None => {
                rest = None;
                Some(r)
            }
        }
    })
}

/// An OBJ index as `isize` reads it (an optional sign, then digits).
fn integer(word: &str) -> Option<i64> {
    let (sign, digits) = match word.strip_prefix('-') {
        Some(rest) => (-1, rest.as_bytes()),
        None => (1, word.as_bytes()),
    };
    if !digits.is_empty() && digits.len() <= 18 && digits.iter().all(u8::is_ascii_digit) {
        return Some(
            sign * digits
                .iter()
                .fold(0i64, |n, &d| n * 10 + i64::from(d - b'0')),
        );
    }
    word.parse::<isize>().ok().map(|n| n as i64)
}

impl Piece {
    /// Counts defined before the current line: `before`'s plus this stretch's so far.
    fn so_far(&self, before: &Counts) -> [usize; 3] {
        [
            before.positions + self.positions.len(),
            before.texcoords + self.counts.texcoords,
            before.normals + self.normals.len(),
        ]
    }

    fn line<'a>(
        &mut self,
        number: usize,
        text: &'a str,
        mut words: impl Iterator<Item = &'a str>,
        before: Option<&Counts>,
    ) -> Result<(), Stop> {
        // Matched as bytes: string patterns became a `memcmp` call per arm.
        match words.next().map(str::as_bytes) {
            None | Some(b"#") => {}
            Some(b"v") => self.vertex(number, words)?,
            Some(b"vn") => {
                let [x, y, z] = numbers(&mut words)
                    .ok_or_else(|| bad(number, "a `vn` line needs three numbers"))?;
                let n = DVec3::new(x, y, z);
                if !n.is_finite() {
                    return Err(bad_record(
                        number,
                        Record::Normal(self.normals.len()),
                        format!("has a non-finite component: {:?}", [x, y, z]),
                    ));
                }
                self.normals.push(n);
            }
            Some(b"vt") => {
                let [u, v] = numbers(&mut words)
                    .ok_or_else(|| bad(number, "a `vt` line needs two numbers"))?;
                let uv = DVec2::new(u, v);
                if !uv.is_finite() {
                    return Err(bad_record(
                        number,
                        Record::Texcoord(self.texcoords.len()),
                        format!("has a non-finite component: {:?}", [u, v]),
                    ));
                }
                self.texcoords.push(uv);
                self.counts.texcoords += 1;
            }
            Some(b"f" | b"l") => self.face(number, words, before)?,
            Some(b"o" | b"g") => {
                let mut at = self.counts;
                at.positions = self.positions.len();
                at.normals = self.normals.len();
                at.polygons = self.arities.len();
                at.corners = self.corners.len();
                self.breaks.push(Break {
                    at,
                    max_texcoord: self.max_texcoord.take(),
                });
            }
            Some(b"mtllib") => self.libraries.push((number, rest_of(text, "mtllib"))),
            Some(b"usemtl") => {
                let name = rest_of(text, "usemtl");
                if name.is_empty() {
                    return Err(bad(number, "`usemtl` names no material"));
                }
                self.uses.push((number, name, self.arities.len()));
            }
            Some(_) => {}
        }
        Ok(())
    }

    fn vertex<'a>(
        &mut self,
        number: usize,
        mut words: impl Iterator<Item = &'a str>,
    ) -> Result<(), Stop> {
        let [x, y, z] =
            numbers(&mut words).ok_or_else(|| bad(number, "a `v` line needs three numbers"))?;
        let mut p = DVec3::new(x, y, z);
        match (words.next(), words.next(), words.next(), words.next()) {
            (None, ..) => {}
            (Some(w), None, ..) => {
                let w: f64 = w
                    .parse()
                    .map_err(|_| bad(number, format!("vertex weight {w:?} is not a number")))?;
                if w == 0.0 {
                    return Err(bad(number, "vertex weight is 0"));
                }
                p /= w;
            }
            // Three more are a colour, which sheen's model has no use for.
            (Some(_), Some(_), Some(_), None) => {}
            _ => {
                return Err(bad(
                    number,
                    "a `v` line holds x y z, then a weight or an r g b colour",
                ))
            }
        }
        let record = Record::Vertex(self.positions.len());
        if !p.is_finite() {
            return Err(bad_record(
                number,
                record,
                format!("has a non-finite coordinate {:?}", p.to_array()),
            ));
        }
        if p.abs().max_element() > MAX_COORD {
            return Err(bad_record(
                number,
                record,
                format!("has a coordinate beyond ±{MAX_COORD:e}: {:?}", p.to_array()),
            ));
        }
        self.positions.push(p);
        Ok(())
    }

    fn face<'a>(
        &mut self,
        number: usize,
        words: impl Iterator<Item = &'a str>,
        before: Option<&Counts>,
    ) -> Result<(), Stop> {
        let first = self.corners.len();
        for word in words {
            let mut index = [u64::MAX; 3];
            let mut written = [0i64; 3];
            let mut relative_position = None;
            for (k, part) in corner_parts(word).enumerate() {
                if part.is_empty() {
                    continue;
                }
                let x = integer(part)
                    .filter(|_| k < 3)
                    .ok_or_else(|| bad(number, format!("face corner {word:?} is not v/vt/vn")))?;
                if k == 0 && x < 0 {
                    relative_position = Some(x);
                }
                written[k] = x;
                index[k] = if x < 0 {
                    match before {
                        Some(before) => (self.so_far(before)[k] as i64).wrapping_add(x) as u64,
                        // A texture index only bounds the others: too rare to defer.
                        None if k == 1 => return Err(Stop::NeedsBase),
                        None => {
                            let count = self.so_far(&Counts::default())[k];
                            self.deferred.push(Deferred {
                                corner: self.corners.len(),
                                slot: k / 2,
                                index: count as i64 + x,
                                written: x,
                                line: number,
                            });
                            0
                        }
                    }
                } else {
                    // 0 is no index, as in tobj: an error for a position, none for the rest.
                    (x - 1) as u64
                };
            }
            let [v, vt, vn] = index;
            if v >= u64::from(BEYOND) {
                // Worded as a deferred index's error is, so that no cut changes it.
                let message = match relative_position {
                    Some(x) => format!("face corner index {x} refers to no vertex"),
                    None => format!("face corner {word:?} refers to no vertex"),
                };
                return Err(bad(number, message));
            }
            let narrow = |i: u64| match i {
                u64::MAX => MISSING,
                i if i >= u64::from(BEYOND) => BEYOND,
                i => i as u32,
            };
            if vt != u64::MAX {
                let here = TexIndex {
                    index: vt,
                    written: written[1],
                    line: number,
                };
                self.max_texcoord = TexIndex::max(self.max_texcoord, Some(here));
            }
            if vt != u64::MAX || !self.corner_uvs.is_empty() {
                // The corners before the stretch's first texture index have none.
                self.corner_uvs.resize(self.corners.len(), MISSING);
                self.corner_uvs.push(narrow(vt));
            }
            self.corners.push([v as u32, narrow(vn)]);
        }
        let n = self.corners.len() - first;
        if n < 3 {
            return Err(bad(
                number,
                format!("a face needs at least 3 corners; this one has {n}"),
            ));
        }
        self.arities.push(n as u32);
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn read_new(bytes: &[u8], before: Option<&Counts>) -> Result<Piece, Stop> {
        let mut piece = Piece::reserved();
        read(bytes, before, &mut piece).map(|()| piece)
    }

    fn piece(text: &str) -> Result<Piece, Stop> {
        read_new(text.as_bytes(), Some(&Counts::default()))
    }

    #[test]
    fn words_split_as_split_whitespace_does() {
        for line in [
            "",
            " ",
            "a",
            " a  b\t\tc\r",
            "\u{b}f 1\u{c}2 3 ",
            "x\u{1c}y z",
        ] {
            let ours: Vec<&str> = AsciiWords(line).collect();
            let std: Vec<&str> = line.split_whitespace().collect();
            assert_eq!(ours, std, "{line:?}");
        }
    }

    #[test]
    fn integers_read_as_isize_reads_them() {
        for word in [
            "0",
            "-0",
            "7",
            "-7",
            "+7",
            "-",
            "+",
            "",
            "--1",
            "1-",
            "0012",
            "-0012",
            "999999999999999999",
            "-999999999999999999",
            "9223372036854775807",
            "-9223372036854775808",
            "9223372036854775808",
            "1e3",
            " 1",
        ] {
            assert_eq!(
                integer(word),
                word.parse::<isize>().ok().map(|n| n as i64),
                "{word:?}"
            );
        }
    }

    #[test]
    fn corners_split_as_split_does() {
        for word in ["", "1", "1/2", "1//3", "/", "1/2/3/", "//4/"] {
            let ours: Vec<&str> = corner_parts(word).collect();
            let std: Vec<&str> = word.split('/').collect();
            assert_eq!(ours, std, "{word:?}");
        }
    }

    #[test]
    fn indices_resolve_as_obj_counts_them() {
        let p =
            piece("v 0 0 0\nv 1 0 0\nv 0 1 0\nvn 0 0 1\nf -3//-1 2//1 +3//1\nf 1 2 3/7\n").unwrap();
        assert_eq!(p.corners[..3], [[0, 0], [1, 0], [2, 0]]);
        assert_eq!(p.corners[3..], [[0, MISSING], [1, MISSING], [2, MISSING]]);
        assert_eq!(p.max_texcoord.map(|t| (t.index, t.line)), Some((6, 6)));
        // Texture indices beside the corners from the first that has one.
        assert_eq!(
            p.corner_uvs,
            [MISSING, MISSING, MISSING, MISSING, MISSING, 6]
        );
        let p = piece("vt 0.5 0.25 1\nvt 1 0\nf 1 2/2 3\nf 1/-2 2 3/-1\n").unwrap();
        assert_eq!(p.texcoords, [DVec2::new(0.5, 0.25), DVec2::X]);
        assert_eq!(p.corner_uvs, [MISSING, 1, MISSING, 0, MISSING, 1]);
        assert_eq!(p.counts.texcoords, 2);
        assert_eq!(p.arities, [3, 3]);
    }

    #[test]
    fn a_relative_index_waits_for_the_lines_before() {
        let text = "v 0 0 0\nvn 0 0 1\nf 1 2 -1//-2\n";
        let before = Counts {
            positions: 5,
            normals: 1,
            ..Counts::default()
        };
        let known = read_new(text.as_bytes(), Some(&before)).unwrap();
        assert_eq!(known.corners, [[0, MISSING], [1, MISSING], [5, 0]]);
        // Without the base, the relative position and normal wait, and resolve the same.
        let mut p = read_new(text.as_bytes(), None).unwrap();
        assert_eq!(p.deferred.len(), 2);
        for d in &p.deferred {
            p.corners[d.corner][d.slot] = d.resolve(&before).unwrap();
        }
        assert_eq!(p.corners, known.corners);
        // Before the file's first vertex: an error once the base says so.
        let early = read_new(b"f 1 2 -7\n", None).unwrap();
        assert!(early.deferred[0].resolve(&before).is_err());
        // A relative texture index stops the stretch instead.
        let e = read_new(b"vt 0 0\nf 1/-1 2 3\n", None).unwrap_err();
        assert_eq!(e, Stop::NeedsBase);
    }

    #[test]
    fn weights_divide_and_colours_are_skipped() {
        let p = piece("v 2 4 6 2\nv 1 2 3 0.5 0.5 0.5\n").unwrap();
        assert_eq!(
            p.positions,
            [DVec3::new(1.0, 2.0, 3.0), DVec3::new(1.0, 2.0, 3.0)]
        );
    }

    #[test]
    fn bad_lines_are_named() {
        for (text, line) in [
            ("v 0 0\n", 1),
            ("v 0 0 0\nv 0 0 0 0\n", 2),
            ("v 0 0 0 1 2\n", 1),
            ("\nvn 0 nan 0\n", 2),
            ("v 0 0 0\nf 1 2\n", 2),
            ("f 1 2 0\n", 1),
            ("f 1 2 3/4/5/6\n", 1),
            ("usemtl\n", 1),
            ("v 1e300 1 1 1e-300\n", 1),
            ("vt 0\n", 1),
        ] {
            match piece(text) {
                Err(Stop::Bad { line: l, .. }) => assert_eq!(l, line, "{text:?}"),
                other => panic!("{text:?} -> {other:?}"),
            }
        }
        assert!(matches!(
            read_new(b"v 0 0 0\n\xff\n", None),
            Err(Stop::Bad { line: 2, .. })
        ));
        assert!(matches!(
            piece("v 0 0 0\nvn 0 0 1\nv inf 0 0\n"),
            Err(Stop::Bad {
                line: 3,
                record: Some(Record::Vertex(1)),
                ..
            })
        ));
    }
}
