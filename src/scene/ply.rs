//! PLY meshes (the Stanford polygon format of scanned models): ASCII and binary, little
//! and big endian, read straight into a [`Mesh`].
//!
//! Vertices are the `vertex` element's `x y z` (and `nx ny nz`, as file normals, when all
//! three are there; and `u v`, `s t`, `texture_u texture_v` or `texture_s texture_t` as
//! texture coordinates, the first pair there, one of a pair without the other an error);
//! polygons are the `face` element's `vertex_indices` (or `vertex_index`) list, kept whole
//! like OBJ quads. A face's own `texcoord` list (u v for each corner, as MeshLab writes
//! it) gives its corners texture coordinates of their own, in place of the vertices'.
//! Properties of any type are read and converted; every other property and element is
//! skipped. Values declared `float` are the `f32` the file holds in binary and the nearest
//! `f32` to the text in ASCII, so the same mesh in either encoding is the same mesh.
//!
//! The reader is its own (no PLY crate: see docs/robustness.md for the measurement): a
//! binary file is decoded in place from a 1 MiB buffer, record by record, with no
//! per-property allocation, at close to the speed of copying it; the counts in the header
//! are checked against the bytes that follow before anything is reserved, so a header that
//! lies is an error, not an allocation.

use super::mesh::{Mesh, NO_NORMAL};
use super::validate::MAX_COORD;
use crate::{Error, Result};
use glam::{DVec2, DVec3};
use std::io::Read;
use std::path::Path;

/// Corners one face may have.
pub const MAX_FACE_CORNERS: u64 = 1 << 16;
/// Bytes the header may take.
const MAX_HEADER_BYTES: usize = 1 << 20;
/// Bytes one ASCII line may take.
const MAX_LINE_BYTES: usize = 1 << 20;
/// Elements reserved up front when the length of the input is unknown.
const UNKNOWN_LENGTH_RESERVE: u64 = 1 << 16;
/// The vertex properties that hold texture coordinates, in the order they are looked for:
/// the names the common writers use (Blender's `s t`, MeshLab's `texture_u texture_v`).
const UV_NAMES: [[&str; 2]; 4] = [
    ["u", "v"],
    ["s", "t"],
    ["texture_u", "texture_v"],
    ["texture_s", "texture_t"],
];
/// The face property that holds each corner's own texture coordinates.
const FACE_UV_NAME: &str = "texcoord";

/// A scalar type of the format.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Ty {
    I8,
    U8,
    I16,
    U16,
    I32,
    U32,
    F32,
    F64,
}

impl Ty {
    fn parse(s: &str) -> Option<Ty> {
        Some(match s {
            "char" | "int8" => Ty::I8,
            "uchar" | "uint8" => Ty::U8,
            "short" | "int16" => Ty::I16,
            "ushort" | "uint16" => Ty::U16,
            "int" | "int32" => Ty::I32,
            "uint" | "uint32" => Ty::U32,
            "float" | "float32" => Ty::F32,
            "double" | "float64" => Ty::F64,
            _ => return None,
        })
    }

    fn size(self) -> usize {
        match self {
            Ty::I8 | Ty::U8 => 1,
            Ty::I16 | Ty::U16 => 2,
            Ty::I32 | Ty::U32 | Ty::F32 => 4,
            Ty::F64 => 8,
        }
    }

    fn integral(self) -> bool {
        !matches!(self, Ty::F32 | Ty::F64)
    }

    /// The value at the start of `b` (at least `size` bytes).
    #[inline]
    fn read(self, b: &[u8], big: bool) -> f64 {
        macro_rules! get {
            ($t:ty, $n:expr) => {{
                let a: [u8; $n] = b[..$n].try_into().expect("invariant: size checked");
                if big {
                    <$t>::from_be_bytes(a)
                } else {
                    <$t>::from_le_bytes(a)
                }
            }};
        }
        match self {
            Ty::I8 => f64::from(b[0] as i8),
            Ty::U8 => f64::from(b[0]),
            Ty::I16 => f64::from(get!(i16, 2)),
            Ty::U16 => f64::from(get!(u16, 2)),
            Ty::I32 => f64::from(get!(i32, 4)),
            Ty::U32 => f64::from(get!(u32, 4)),
            Ty::F32 => f64::from(get!(f32, 4)),
            Ty::F64 => get!(f64, 8),
        }
    }

    /// An integral value (count or index) at the start of `b`.
    #[inline]
    fn read_int(self, b: &[u8], big: bool) -> i64 {
        self.read(b, big) as i64
    }

    /// The value of an ASCII token, as the type holds it.
    fn parse_token(self, t: &str) -> std::result::Result<f64, String> {
        let bad = || format!("{t:?} is not a {}", self.name());
        if self.integral() {
            let v: i64 = t.parse().map_err(|_| bad())?;
            let (lo, hi) = match self {
                Ty::I8 => (i8::MIN as i64, i8::MAX as i64),
                Ty::U8 => (0, u8::MAX as i64),
                Ty::I16 => (i16::MIN as i64, i16::MAX as i64),
                Ty::U16 => (0, u16::MAX as i64),
                Ty::I32 => (i32::MIN as i64, i32::MAX as i64),
                _ => (0, u32::MAX as i64),
            };
            if !(lo..=hi).contains(&v) {
                return Err(format!("{v} is out of range for {}", self.name()));
            }
            Ok(v as f64)
        } else if self == Ty::F32 {
            t.parse::<f32>().map(f64::from).map_err(|_| bad())
        } else {
            t.parse::<f64>().map_err(|_| bad())
        }
    }

    fn name(self) -> &'static str {
        match self {
            Ty::I8 => "char",
            Ty::U8 => "uchar",
            Ty::I16 => "short",
            Ty::U16 => "ushort",
            Ty::I32 => "int",
            Ty::U32 => "uint",
            Ty::F32 => "float",
            Ty::F64 => "double",
        }
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Kind {
    Scalar(Ty),
    /// Count type, item type.
    List(Ty, Ty),
}

#[derive(Clone, Debug)]
struct Property {
    name: String,
    kind: Kind,
}

#[derive(Clone, Debug)]
struct Element {
    name: String,
    count: u64,
    properties: Vec<Property>,
    /// Header line that declared it.
    line: usize,
}

impl Element {
    /// The fewest bytes one binary record takes (lists empty).
    fn min_record_bytes(&self) -> u64 {
        self.properties
            .iter()
            .map(|p| match p.kind {
                Kind::Scalar(t) | Kind::List(t, _) => t.size() as u64,
            })
            .sum()
    }

    fn scalar(&self, name: &str) -> Option<usize> {
        self.properties
            .iter()
            .position(|p| p.name == name && matches!(p.kind, Kind::Scalar(_)))
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Encoding {
    Ascii,
    Binary { big: bool },
}

struct Header {
    encoding: Encoding,
    elements: Vec<Element>,
    /// Index of the vertex element, and of x, y, z (and nx, ny, nz, and u, v) in it.
    vertex: usize,
    xyz: [usize; 3],
    normals: Option<[usize; 3]>,
    /// None where the faces have texture coordinates of their own.
    uv: Option<[usize; 2]>,
    /// Index of the face element and of its index list, if there is one.
    face: Option<(usize, usize)>,
    /// Index of the face element's `texcoord` list, if it has one.
    face_uv: Option<usize>,
    lines: usize,
}

/// The input, buffered by hand so a binary record can be decoded where it lies.
struct Input<R> {
    r: R,
    buf: Vec<u8>,
    pos: usize,
    end: usize,
    /// Bytes consumed so far.
    offset: u64,
}

impl<R: Read> Input<R> {
    fn new(r: R) -> Self {
        Input {
            r,
            buf: vec![0; 1 << 20],
            pos: 0,
            end: 0,
            offset: 0,
        }
    }

    fn available(&self) -> &[u8] {
        &self.buf[self.pos..self.end]
    }

    /// Makes `n` bytes available, reading more as needed; false if the input ends first.
    fn ensure(&mut self, n: usize) -> std::io::Result<bool> {
        if self.end - self.pos >= n {
            return Ok(true);
        }
        self.buf.copy_within(self.pos..self.end, 0);
        self.end -= self.pos;
        self.pos = 0;
        if n > self.buf.len() {
            self.buf.resize(n.next_power_of_two(), 0);
        }
        while self.end < n {
            let k = match self.r.read(&mut self.buf[self.end..]) {
                Ok(k) => k,
                Err(e) if e.kind() == std::io::ErrorKind::Interrupted => continue,
                Err(e) => return Err(e),
            };
            if k == 0 {
                return Ok(false);
            }
            self.end += k;
        }
        Ok(true)
    }

    fn advance(&mut self, n: usize) {
        self.pos += n;
        self.offset += n as u64;
    }

    /// The next line without its line ending, or `None` at the end of the input; refuses a
    /// line longer than `limit`.
    fn line(&mut self, limit: usize) -> std::result::Result<Option<String>, String> {
        loop {
            if let Some(i) = self.available().iter().position(|&b| b == b'\n') {
                let raw = &self.buf[self.pos..self.pos + i];
                let text = std::str::from_utf8(raw)
                    .map_err(|_| "is not text".to_string())?
                    .trim_end_matches('\r')
                    .to_string();
                self.advance(i + 1);
                return Ok(Some(text));
            }
            let have = self.end - self.pos;
            if have > limit {
                return Err(format!("is longer than {limit} bytes"));
            }
            let more = self.ensure(have + 1).map_err(|e| e.to_string())?;
            if !more {
                if have == 0 {
                    return Ok(None);
                }
                let raw = &self.buf[self.pos..self.end];
                let text = std::str::from_utf8(raw)
                    .map_err(|_| "is not text".to_string())?
                    .trim_end_matches('\r')
                    .to_string();
                self.advance(have);
                return Ok(Some(text));
            }
        }
    }
}

/// Loads the PLY file at `path` (bounded as OBJ files are).
pub fn load(path: &Path) -> Result<Mesh> {
    let file = super::obj::open_bounded(path)?;
    let len = file.metadata().map_err(|e| Error::io(path, e))?.len();
    read(file, path, Some(len))
}

/// Parses PLY data from `reader`; `path` names it in errors.
pub fn parse(reader: &mut impl Read, path: &Path) -> Result<Mesh> {
    read(reader, path, None)
}

fn read(reader: impl Read, path: &Path, len: Option<u64>) -> Result<Mesh> {
    let mut input = Input::new(reader);
    let header = header(&mut input, path)?;
    let remaining = len.map(|l| l.saturating_sub(input.offset));
    let at_line = |line: usize, message: String| Error::mesh(path, Some(line), message);
    // Nothing is reserved before the header's counts are known to fit what follows it.
    for e in &header.elements {
        let Some(rem) = remaining else { break };
        let (need, what) = match header.encoding {
            Encoding::Binary { .. } => (e.count.saturating_mul(e.min_record_bytes()), "bytes"),
            // An ASCII record is at least one character and a separator per property.
            Encoding::Ascii => (
                e.count.saturating_mul(2 * e.properties.len() as u64),
                "bytes of text",
            ),
        };
        if need > rem {
            return Err(at_line(
                e.line,
                format!(
                    "the header declares {} {} elements, at least {need} {what}, but only {rem} bytes follow it",
                    e.count, e.name
                ),
            ));
        }
    }
    let vertices = &header.elements[header.vertex];
    let reserve =
        |count: u64| count.min(UNKNOWN_LENGTH_RESERVE.max(remaining.unwrap_or(0) / 4)) as usize;
    let mut mesh = Mesh::default();
    mesh.positions.reserve(reserve(vertices.count));
    if header.normals.is_some() {
        mesh.normals.reserve(reserve(vertices.count));
    }
    if header.uv.is_some() {
        mesh.uvs.reserve(reserve(vertices.count));
    }
    if let Some((f, _)) = header.face {
        mesh.arities.reserve(reserve(header.elements[f].count));
        mesh.corners
            .reserve(reserve(header.elements[f].count.saturating_mul(3)));
    }
    let mut reader = Reader {
        input,
        path,
        header: &header,
        line: header.lines,
        len,
        mesh,
        texcoord: Vec::new(),
    };
    for (i, e) in header.elements.iter().enumerate() {
        reader.element(i, e)?;
    }
    reader.trailing()?;
    let mut mesh = reader.mesh;
    if mesh.arities.is_empty() {
        return Err(Error::mesh(path, None, "has no faces"));
    }
    if header.uv.is_some() {
        // Each corner takes its vertex's, whose index is the vertex's own.
        mesh.corner_uvs = mesh.corners.iter().map(|c| c[0]).collect();
    }
    Ok(mesh)
}

fn header<R: Read>(input: &mut Input<R>, path: &Path) -> Result<Header> {
    let mut line_no = 0usize;
    let mut encoding = None;
    let mut elements: Vec<Element> = Vec::new();
    let fail = |line: usize, m: String| Error::mesh(path, Some(line), m);
    loop {
        if input.offset as usize > MAX_HEADER_BYTES {
            return Err(fail(
                line_no,
                format!("the header is longer than {MAX_HEADER_BYTES} bytes"),
            ));
        }
        let text = match input.line(MAX_HEADER_BYTES) {
            Ok(Some(t)) => t,
            Ok(None) => {
                return Err(fail(
                    line_no.max(1),
                    if line_no == 0 {
                        "is empty, not a PLY file".into()
                    } else {
                        "the file ends before end_header".into()
                    },
                ))
            }
            Err(m) => return Err(fail(line_no + 1, format!("header line {m}"))),
        };
        line_no += 1;
        let words: Vec<&str> = text.split_whitespace().collect();
        if line_no == 1 {
            if words != ["ply"] {
                return Err(fail(
                    1,
                    "not a PLY file: the first line is not \"ply\"".into(),
                ));
            }
            continue;
        }
        match words.first().copied() {
            Some("format") => {
                encoding = Some(match words.get(1..) {
                    Some(["ascii", v]) if is_one(v) => Encoding::Ascii,
                    Some(["binary_little_endian", v]) if is_one(v) => {
                        Encoding::Binary { big: false }
                    }
                    Some(["binary_big_endian", v]) if is_one(v) => Encoding::Binary { big: true },
                    _ => {
                        return Err(fail(
                            line_no,
                            format!(
                                "{text:?}: expected format ascii, binary_little_endian or binary_big_endian, version 1.0"
                            ),
                        ))
                    }
                });
            }
            Some("comment" | "obj_info") | None => {}
            Some("element") => {
                let [_, name, count] = words[..] else {
                    return Err(fail(
                        line_no,
                        format!("{text:?}: expected element NAME COUNT"),
                    ));
                };
                let count: u64 = count.parse().map_err(|_| {
                    fail(
                        line_no,
                        format!("element {name}: count {count:?} is not a whole number"),
                    )
                })?;
                if count > u64::from(u32::MAX) {
                    return Err(fail(
                        line_no,
                        format!(
                            "element {name}: {count} is more than sheen indexes ({})",
                            u32::MAX
                        ),
                    ));
                }
                elements.push(Element {
                    name: name.to_string(),
                    count,
                    properties: Vec::new(),
                    line: line_no,
                });
            }
            Some("property") => {
                let Some(element) = elements.last_mut() else {
                    return Err(fail(line_no, "a property before any element".into()));
                };
                let ty = |s: &str| {
                    Ty::parse(s).ok_or_else(|| fail(line_no, format!("{s:?} is not a PLY type")))
                };
                let (name, kind) = match words[1..] {
                    ["list", count, item, name] => {
                        let (count, item) = (ty(count)?, ty(item)?);
                        if !count.integral() {
                            return Err(fail(
                                line_no,
                                format!("list {name}: its count type {} is not an integer type", count.name()),
                            ));
                        }
                        (name, Kind::List(count, item))
                    }
                    [t, name] if t != "list" => (name, Kind::Scalar(ty(t)?)),
                    _ => {
                        return Err(fail(
                            line_no,
                            format!("{text:?}: expected property TYPE NAME or property list COUNT_TYPE ITEM_TYPE NAME"),
                        ))
                    }
                };
                element.properties.push(Property {
                    name: name.to_string(),
                    kind,
                });
            }
            Some("end_header") => break,
            Some(other) => {
                return Err(fail(
                    line_no,
                    format!("{other:?} is not a PLY header keyword"),
                ));
            }
        }
    }
    let encoding = encoding.ok_or_else(|| fail(2, "the header has no format line".into()))?;
    let vertex = elements
        .iter()
        .position(|e| e.name == "vertex")
        .ok_or_else(|| fail(line_no, "the header declares no vertex element".into()))?;
    let v = &elements[vertex];
    let find = |names: [&str; 3]| -> Option<[usize; 3]> {
        Some([
            v.scalar(names[0])?,
            v.scalar(names[1])?,
            v.scalar(names[2])?,
        ])
    };
    let xyz = find(["x", "y", "z"]).ok_or_else(|| {
        fail(
            v.line,
            "the vertex element has no x, y and z properties".into(),
        )
    })?;
    let normals = find(["nx", "ny", "nz"]);
    let mut uv = None;
    for [a, b] in UV_NAMES {
        match (v.scalar(a), v.scalar(b)) {
            (Some(i), Some(j)) => uv = uv.or(Some([i, j])),
            (None, None) => {}
            (has, _) => {
                let (one, other) = if has.is_some() { (a, b) } else { (b, a) };
                return Err(fail(
                    v.line,
                    format!("the vertex element has a `{one}` property but no `{other}`: texture coordinates need both"),
                ));
            }
        }
    }
    let face = match elements.iter().position(|e| e.name == "face") {
        None => None,
        Some(f) => {
            let e = &elements[f];
            let list = e
                .properties
                .iter()
                .position(|p| {
                    (p.name == "vertex_indices" || p.name == "vertex_index")
                        && matches!(p.kind, Kind::List(..))
                })
                .ok_or_else(|| {
                    fail(
                        e.line,
                        "the face element has no vertex_indices (or vertex_index) list".into(),
                    )
                })?;
            if let Kind::List(_, item) = e.properties[list].kind {
                if !item.integral() {
                    return Err(fail(
                        e.line,
                        format!(
                            "face {}: indices of type {} are not integers",
                            e.properties[list].name,
                            item.name()
                        ),
                    ));
                }
            }
            Some((f, list))
        }
    };
    let face_uv = face.and_then(|(f, _)| {
        elements[f]
            .properties
            .iter()
            .position(|p| p.name == FACE_UV_NAME && matches!(p.kind, Kind::List(..)))
    });
    Ok(Header {
        encoding,
        elements,
        vertex,
        xyz,
        normals,
        uv: if face_uv.is_some() { None } else { uv },
        face,
        face_uv,
        lines: line_no,
    })
}

fn is_one(v: &str) -> bool {
    v.parse::<f64>() == Ok(1.0)
}

/// What the element loops share.
struct Reader<'a, R> {
    input: Input<R>,
    path: &'a Path,
    header: &'a Header,
    /// The last line read (ASCII).
    line: usize,
    /// The input's length, where known (a file).
    len: Option<u64>,
    mesh: Mesh,
    /// The `texcoord` list of the face being read.
    texcoord: Vec<f64>,
}

impl<R: Read> Reader<'_, R> {
    fn fail(&self, message: String) -> Error {
        match self.header.encoding {
            Encoding::Ascii => Error::mesh(self.path, Some(self.line), message),
            Encoding::Binary { .. } => Error::mesh(
                self.path,
                None,
                format!("at byte {}: {message}", self.input.offset),
            ),
        }
    }

    fn io(&self, e: std::io::Error) -> Error {
        Error::io(self.path, e)
    }

    fn ends(&self, e: &Element, i: u64) -> Error {
        self.fail(format!(
            "the file ends after {i} of the {} {} elements the header declares",
            e.count, e.name
        ))
    }

    fn element(&mut self, index: usize, e: &Element) -> Result<()> {
        let role = if index == self.header.vertex {
            Role::Vertex
        } else if self.header.face.map(|f| f.0) == Some(index) {
            Role::Face
        } else {
            Role::Other
        };
        match self.header.encoding {
            Encoding::Ascii => self.ascii(e, role),
            Encoding::Binary { big } => {
                let fixed = e
                    .properties
                    .iter()
                    .all(|p| matches!(p.kind, Kind::Scalar(_)));
                if fixed {
                    self.binary_fixed(e, role, big)
                } else {
                    self.binary_lists(e, role, big)
                }
            }
        }
    }

    /// Checks and keeps one vertex.
    fn vertex(&mut self, p: [f64; 3], n: Option<[f64; 3]>, uv: Option<[f64; 2]>) -> Result<()> {
        let v = DVec3::from(p);
        let i = self.mesh.positions.len() + 1;
        if !v.is_finite() {
            return Err(self.fail(format!("vertex {i} has a non-finite coordinate {p:?}")));
        }
        if v.abs().max_element() > MAX_COORD {
            return Err(self.fail(format!(
                "vertex {i} has a coordinate beyond ±{MAX_COORD:e}: {p:?}"
            )));
        }
        self.mesh.positions.push(v);
        if let Some(n) = n {
            let n = DVec3::from(n);
            if !n.is_finite() {
                return Err(self.fail(format!("normal of vertex {i} has a non-finite component")));
            }
            self.mesh.normals.push(n);
        }
        if let Some(uv) = uv {
            let uv = DVec2::from(uv);
            if !uv.is_finite() {
                return Err(self.fail(format!(
                    "texture coordinates of vertex {i} have a non-finite component"
                )));
            }
            self.mesh.uvs.push(uv);
        }
        Ok(())
    }

    /// Gives the corners of the face just read the texture coordinates of its `texcoord`
    /// list, and empties it.
    fn face_texcoords(&mut self) -> Result<()> {
        let f = self.mesh.arities.len();
        let n = self.mesh.arities.last().map_or(0, |&n| 2 * n as usize);
        if self.texcoord.len() != n {
            return Err(self.fail(format!(
                "face {f}: its {FACE_UV_NAME} list has {} values, not 2 for each of its {} corners",
                self.texcoord.len(),
                n / 2
            )));
        }
        for uv in self.texcoord.chunks_exact(2) {
            let uv = DVec2::new(uv[0], uv[1]);
            if !uv.is_finite() {
                return Err(self.fail(format!(
                    "face {f}: its {FACE_UV_NAME} list has a non-finite value"
                )));
            }
            self.mesh.corner_uvs.push(self.mesh.uvs.len() as u32);
            self.mesh.uvs.push(uv);
        }
        self.texcoord.clear();
        Ok(())
    }

    /// Checks one face's corner count before its indices are read.
    fn corners(&self, n: i64) -> Result<usize> {
        let f = self.mesh.arities.len() + 1;
        if n < 3 {
            return Err(self.fail(format!(
                "face {f} has {n} vertices; a polygon needs at least 3"
            )));
        }
        if n as u64 > MAX_FACE_CORNERS {
            return Err(self.fail(format!(
                "face {f} has {n} vertices; sheen takes at most {MAX_FACE_CORNERS}"
            )));
        }
        Ok(n as usize)
    }

    /// Checks and keeps one corner of the face being read.
    #[inline]
    fn corner(&mut self, index: i64) -> Result<()> {
        let count = self.header.elements[self.header.vertex].count;
        if index < 0 || index as u64 >= count {
            return Err(self.fail(format!(
                "face {} refers to vertex {index}, beyond the {count} vertices (0 ..= {})",
                self.mesh.arities.len() + 1,
                count as i64 - 1
            )));
        }
        let i = index as u32;
        let normal = if self.header.normals.is_some() {
            i
        } else {
            NO_NORMAL
        };
        self.mesh.corners.push([i, normal]);
        Ok(())
    }

    /// Binary records of scalars only: decoded where they lie in the buffer.
    fn binary_fixed(&mut self, e: &Element, role: Role, big: bool) -> Result<()> {
        let mut offsets = Vec::with_capacity(e.properties.len());
        let mut stride = 0usize;
        for p in &e.properties {
            offsets.push(stride);
            if let Kind::Scalar(t) = p.kind {
                stride += t.size();
            }
        }
        let ty = |i: usize| match e.properties[i].kind {
            Kind::Scalar(t) => t,
            Kind::List(..) => unreachable!("invariant: fixed records have no lists"),
        };
        let h = self.header;
        let xyz = h.xyz.map(|i| (offsets[i], ty(i)));
        let nrm = h.normals.map(|n| n.map(|i| (offsets[i], ty(i))));
        let uvo = h.uv.map(|u| u.map(|i| (offsets[i], ty(i))));
        let mut done = 0u64;
        while done < e.count {
            if stride == 0 {
                break;
            }
            if !self.input.ensure(stride).map_err(|err| self.io(err))? {
                return Err(self.ends(e, done));
            }
            let fit = (self.input.available().len() / stride) as u64;
            let k = fit.min(e.count - done) as usize;
            if role == Role::Vertex {
                // float x y z (and nx ny nz), as nearly every writer has them, without the
                // per-value dispatch on the type.
                let all_f32 = xyz
                    .iter()
                    .chain(nrm.iter().flatten())
                    .chain(uvo.iter().flatten())
                    .all(|&(_, t)| t == Ty::F32);
                let f32_at = |rec: &[u8], o: usize| {
                    let b: [u8; 4] = rec[o..o + 4].try_into().expect("invariant: 4 bytes");
                    f64::from(if big {
                        f32::from_be_bytes(b)
                    } else {
                        f32::from_le_bytes(b)
                    })
                };
                let at3 = |rec: &[u8], [a, b, c]: [(usize, Ty); 3]| {
                    [f32_at(rec, a.0), f32_at(rec, b.0), f32_at(rec, c.0)]
                };
                let records = &self.input.buf[self.input.pos..self.input.pos + k * stride];
                for rec in records.chunks_exact(stride) {
                    let (p, n, uv) = if all_f32 {
                        (
                            at3(rec, xyz),
                            nrm.map(|n| at3(rec, n)),
                            uvo.map(|[a, b]| [f32_at(rec, a.0), f32_at(rec, b.0)]),
                        )
                    } else {
                        (
                            xyz.map(|(o, t)| t.read(&rec[o..], big)),
                            nrm.map(|n| n.map(|(o, t)| t.read(&rec[o..], big))),
                            uvo.map(|u| u.map(|(o, t)| t.read(&rec[o..], big))),
                        )
                    };
                    let v = DVec3::from(p);
                    let n = n.map(DVec3::from);
                    let uv = uv.map(DVec2::from);
                    if v.is_finite()
                        && v.abs().max_element() <= MAX_COORD
                        && n.is_none_or(|n| n.is_finite())
                        && uv.is_none_or(|uv| uv.is_finite())
                    {
                        self.mesh.positions.push(v);
                        if let Some(n) = n {
                            self.mesh.normals.push(n);
                        }
                        if let Some(uv) = uv {
                            self.mesh.uvs.push(uv);
                        }
                        continue;
                    }
                    // Refused there, with the vertex's number.
                    return Err(self
                        .vertex(p, n.map(|n| n.to_array()), uv.map(|uv| uv.to_array()))
                        .expect_err("invariant: a bad vertex"));
                }
            }
            self.input.advance(k * stride);
            done += k as u64;
        }
        Ok(())
    }

    /// Binary faces that are nothing but their index list, decoded in place: as many
    /// whole faces as the buffer holds at a time, then one that straddles it.
    fn binary_faces(&mut self, e: &Element, ct: Ty, it: Ty, big: bool) -> Result<()> {
        let vertices = self.header.elements[self.header.vertex].count;
        let normals = self.header.normals.is_some();
        let (cs, is) = (ct.size(), it.size());
        // u8 counts and 32-bit indices, the layout nearly every writer uses, without the
        // per-value dispatch on the type.
        let common = ct == Ty::U8 && matches!(it, Ty::I32 | Ty::U32);
        if let (true, Some(len)) = (common, self.len) {
            // As many corners as the bytes left can hold, so that a mesh of quads does not
            // outgrow (and copy) the three corners a face reserved up front; memory that
            // is reserved and never written is never resident.
            let left = len.saturating_sub(self.input.offset);
            let most = left.saturating_sub(e.count) / 4;
            if self.mesh.corners.is_empty() {
                // A new block, not the reserved one grown: growing it in place of a heap
                // copies all of it, and faults in every page, though none was written.
                self.mesh.corners = Vec::with_capacity(most as usize);
            } else {
                let more = (most as usize).saturating_sub(self.mesh.corners.len());
                self.mesh.corners.reserve(more);
            }
        }
        let limit = if it == Ty::I32 {
            vertices.min(1 << 31)
        } else {
            vertices
        };
        let mut done = 0u64;
        while done < e.count {
            if !self.input.ensure(cs).map_err(|err| self.io(err))? {
                return Err(self.ends(e, done));
            }
            let n = ct.read_int(self.input.available(), big);
            let n = self.corners(n)?;
            if !self.input.ensure(cs + n * is).map_err(|err| self.io(err))? {
                return Err(self.ends(e, done));
            }
            let buf = &self.input.buf[self.input.pos..self.input.end];
            let mut at = 0usize;
            let mut bad = None;
            while done < e.count && at + cs <= buf.len() {
                let n = if common {
                    usize::from(buf[at])
                } else {
                    let n = ct.read_int(&buf[at..], big);
                    if !(3..=MAX_FACE_CORNERS as i64).contains(&n) {
                        break;
                    }
                    n as usize
                };
                if n < 3 || at + cs + n * is > buf.len() {
                    break;
                }
                let list = &buf[at + cs..at + cs + n * is];
                if common {
                    // The whole list at once, checked as it goes in (a negative int is a
                    // uint of 2^31 or more, which `limit` refuses too).
                    let mut in_range = true;
                    self.mesh.corners.extend(list.chunks_exact(4).map(|b| {
                        let b: [u8; 4] = b.try_into().expect("invariant: 4 bytes");
                        let v = if big {
                            u32::from_be_bytes(b)
                        } else {
                            u32::from_le_bytes(b)
                        };
                        in_range &= u64::from(v) < limit;
                        [v, if normals { v } else { NO_NORMAL }]
                    }));
                    if !in_range {
                        bad = list.chunks_exact(4).find_map(|b| {
                            let b: [u8; 4] = b.try_into().expect("invariant: 4 bytes");
                            let v = if big {
                                u32::from_be_bytes(b)
                            } else {
                                u32::from_le_bytes(b)
                            };
                            let index = if it == Ty::I32 {
                                i64::from(v as i32)
                            } else {
                                i64::from(v)
                            };
                            (index < 0 || index as u64 >= vertices).then_some(index)
                        });
                    }
                } else {
                    for c in 0..n {
                        let index = it.read_int(&list[c * is..], big);
                        if index < 0 || index as u64 >= vertices {
                            bad = Some(index);
                            break;
                        }
                        let i = index as u32;
                        self.mesh
                            .corners
                            .push([i, if normals { i } else { NO_NORMAL }]);
                    }
                }
                if bad.is_some() {
                    // Reported below; the mesh is dropped with the error.
                    break;
                }
                self.mesh.arities.push(n as u32);
                at += cs + n * is;
                done += 1;
            }
            self.input.advance(at);
            if let Some(index) = bad {
                self.input.advance(cs);
                return Err(self.corner(index).expect_err("invariant: out of range"));
            }
            if done < e.count && at == 0 {
                // The next face straddles the buffer or has a bad count: the checked path.
                let n = ct.read_int(self.input.available(), big);
                let n = self.corners(n)?;
                self.input.advance(cs);
                for c in 0..n {
                    let index = it.read_int(&self.input.available()[c * is..], big);
                    self.corner(index)?;
                }
                self.mesh.arities.push(n as u32);
                self.input.advance(n * is);
                done += 1;
            }
        }
        Ok(())
    }

    /// Binary records with lists: property by property.
    fn binary_lists(&mut self, e: &Element, role: Role, big: bool) -> Result<()> {
        if role == Role::Face && e.properties.len() == 1 {
            if let Kind::List(ct, it) = e.properties[0].kind {
                return self.binary_faces(e, ct, it, big);
            }
        }
        let list = self.header.face.map(|f| f.1);
        let h = self.header;
        let face_uv = h.face_uv.filter(|_| role == Role::Face);
        for done in 0..e.count {
            let mut p = [0.0; 3];
            let mut n = [0.0; 3];
            let mut uv = [0.0; 2];
            for (pi, prop) in e.properties.iter().enumerate() {
                match prop.kind {
                    Kind::Scalar(t) => {
                        if !self.input.ensure(t.size()).map_err(|err| self.io(err))? {
                            return Err(self.ends(e, done));
                        }
                        if role == Role::Vertex {
                            let v = t.read(self.input.available(), big);
                            if let Some(k) = h.xyz.iter().position(|&x| x == pi) {
                                p[k] = v;
                            }
                            if let Some(k) =
                                h.normals.and_then(|ns| ns.iter().position(|&x| x == pi))
                            {
                                n[k] = v;
                            }
                            if let Some(k) = h.uv.and_then(|us| us.iter().position(|&x| x == pi)) {
                                uv[k] = v;
                            }
                        }
                        self.input.advance(t.size());
                    }
                    Kind::List(ct, it) => {
                        if !self.input.ensure(ct.size()).map_err(|err| self.io(err))? {
                            return Err(self.ends(e, done));
                        }
                        let count = ct.read_int(self.input.available(), big);
                        let indices = role == Role::Face && list == Some(pi);
                        let count = if indices {
                            self.corners(count)?
                        } else if face_uv == Some(pi) && count > 2 * MAX_FACE_CORNERS as i64 {
                            // Checked before the list is held: a face has at most that many.
                            return Err(self.fail(format!(
                                "face {}: its {FACE_UV_NAME} list has {count} values, more than a face's corners can use",
                                done + 1
                            )));
                        } else if count < 0 {
                            return Err(self.fail(format!(
                                "list {} has a negative length {count}",
                                prop.name
                            )));
                        } else {
                            count as usize
                        };
                        let bytes = count
                            .checked_mul(it.size())
                            .filter(|&b| b <= usize::MAX - ct.size())
                            .ok_or_else(|| self.fail(format!("list {} is too long", prop.name)))?;
                        self.input.advance(ct.size());
                        if indices {
                            if !self.input.ensure(bytes).map_err(|err| self.io(err))? {
                                return Err(self.ends(e, done));
                            }
                            for c in 0..count {
                                let at = self.input.pos + c * it.size();
                                let index = it.read_int(&self.input.buf[at..], big);
                                self.corner(index)?;
                            }
                            self.mesh.arities.push(count as u32);
                            self.input.advance(bytes);
                        } else if face_uv == Some(pi) {
                            if !self.input.ensure(bytes).map_err(|err| self.io(err))? {
                                return Err(self.ends(e, done));
                            }
                            let at = self.input.pos;
                            let values = &self.input.buf[at..at + bytes];
                            self.texcoord
                                .extend(values.chunks_exact(it.size()).map(|b| it.read(b, big)));
                            self.input.advance(bytes);
                        } else {
                            self.skip(bytes, e, done)?;
                        }
                    }
                }
            }
            if role == Role::Vertex {
                self.vertex(p, h.normals.map(|_| n), h.uv.map(|_| uv))?;
            }
            if face_uv.is_some() {
                self.face_texcoords()?;
            }
        }
        Ok(())
    }

    /// Skips `bytes` of the input without holding them all at once.
    fn skip(&mut self, mut bytes: usize, e: &Element, done: u64) -> Result<()> {
        while bytes > 0 {
            if !self.input.ensure(1).map_err(|err| self.io(err))? {
                return Err(self.ends(e, done));
            }
            let k = self.input.available().len().min(bytes);
            self.input.advance(k);
            bytes -= k;
        }
        Ok(())
    }

    /// The next line that is not blank, or `None` at the end.
    fn next_line(&mut self) -> Result<Option<String>> {
        loop {
            let text = self
                .input
                .line(MAX_LINE_BYTES)
                .map_err(|m| Error::mesh(self.path, Some(self.line + 1), format!("line {m}")))?;
            let Some(text) = text else { return Ok(None) };
            self.line += 1;
            if !text.trim().is_empty() {
                return Ok(Some(text));
            }
        }
    }

    /// ASCII records: one per line.
    fn ascii(&mut self, e: &Element, role: Role) -> Result<()> {
        let h = self.header;
        let list = h.face.map(|f| f.1);
        let face_uv = h.face_uv.filter(|_| role == Role::Face);
        for done in 0..e.count {
            let Some(text) = self.next_line()? else {
                return Err(self.ends(e, done));
            };
            let mut tokens = text.split_ascii_whitespace();
            let mut p = [0.0; 3];
            let mut n = [0.0; 3];
            let mut uv = [0.0; 2];
            for (pi, prop) in e.properties.iter().enumerate() {
                let mut next = |what: &str| -> Result<&str> {
                    tokens.next().ok_or_else(|| {
                        self.fail(format!(
                            "{} {} has fewer values than the header's properties (no {what})",
                            e.name,
                            done + 1
                        ))
                    })
                };
                match prop.kind {
                    Kind::Scalar(t) => {
                        let token = next(&prop.name)?;
                        if role == Role::Vertex {
                            let v = t
                                .parse_token(token)
                                .map_err(|m| self.fail(format!("{}: {m}", prop.name)))?;
                            if let Some(k) = h.xyz.iter().position(|&x| x == pi) {
                                p[k] = v;
                            }
                            if let Some(k) =
                                h.normals.and_then(|ns| ns.iter().position(|&x| x == pi))
                            {
                                n[k] = v;
                            }
                            if let Some(k) = h.uv.and_then(|us| us.iter().position(|&x| x == pi)) {
                                uv[k] = v;
                            }
                        }
                    }
                    Kind::List(ct, it) => {
                        let token = next(&prop.name)?;
                        let count = ct
                            .parse_token(token)
                            .map_err(|m| self.fail(format!("{}: {m}", prop.name)))?
                            as i64;
                        let indices = role == Role::Face && list == Some(pi);
                        if indices {
                            let count = self.corners(count)?;
                            for _ in 0..count {
                                let token = tokens.next().ok_or_else(|| {
                                    self.fail(format!(
                                        "face {}: {count} indices declared, fewer given",
                                        done + 1
                                    ))
                                })?;
                                let index = it
                                    .parse_token(token)
                                    .map_err(|m| self.fail(format!("{}: {m}", prop.name)))?;
                                self.corner(index as i64)?;
                            }
                            self.mesh.arities.push(count as u32);
                        } else {
                            for _ in 0..count.max(0) {
                                let token = tokens.next().ok_or_else(|| {
                                    self.fail(format!(
                                        "list {}: fewer values than its length",
                                        prop.name
                                    ))
                                })?;
                                let v = it
                                    .parse_token(token)
                                    .map_err(|m| self.fail(format!("{}: {m}", prop.name)))?;
                                if face_uv == Some(pi) {
                                    self.texcoord.push(v);
                                }
                            }
                        }
                    }
                }
            }
            if let Some(extra) = tokens.next() {
                return Err(self.fail(format!(
                    "{} {} has more values than the header's properties ({extra:?} is one too many)",
                    e.name,
                    done + 1
                )));
            }
            if role == Role::Vertex {
                self.vertex(p, h.normals.map(|_| n), h.uv.map(|_| uv))?;
            }
            if face_uv.is_some() {
                self.face_texcoords()?;
            }
        }
        Ok(())
    }

    /// Refuses data after the last declared element.
    fn trailing(&mut self) -> Result<()> {
        match self.header.encoding {
            Encoding::Ascii => {
                if self.next_line()?.is_some() {
                    return Err(
                        self.fail("more data than the header's element counts declare".into())
                    );
                }
            }
            Encoding::Binary { .. } => {
                if self.input.ensure(1).map_err(|e| self.io(e))? {
                    return Err(self.fail(format!(
                        "{} or more bytes follow the last element the header declares",
                        self.input.available().len()
                    )));
                }
            }
        }
        Ok(())
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Role {
    Vertex,
    Face,
    Other,
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse_bytes(b: &[u8]) -> Result<Mesh> {
        parse(&mut &b[..], Path::new("m.ply"))
    }

    const QUAD_ASCII: &str = "ply\nformat ascii 1.0\ncomment a quad and a triangle\n\
        element vertex 5\nproperty float x\nproperty float y\nproperty float z\n\
        property uchar red\nelement face 2\nproperty list uchar int vertex_indices\n\
        property int flags\nend_header\n\
        0 0 0 9\n1 0 0 9\n1 1 0 9\n0 1 0 9\n0.1 0.2 0.3 9\n4 0 1 2 3 7\n3 0 1 4 7\n";

    /// The same mesh in binary: the header with `encoding`, records written by hand.
    fn quad_binary(big: bool) -> Vec<u8> {
        let mut out = QUAD_ASCII[..QUAD_ASCII.find("end_header\n").unwrap() + 11]
            .replace(
                "ascii",
                if big {
                    "binary_big_endian"
                } else {
                    "binary_little_endian"
                },
            )
            .into_bytes();
        let f = |x: f32| {
            if big {
                x.to_be_bytes()
            } else {
                x.to_le_bytes()
            }
        };
        let i = |x: i32| {
            if big {
                x.to_be_bytes()
            } else {
                x.to_le_bytes()
            }
        };
        for v in [
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [1.0, 1.0, 0.0],
            [0.0, 1.0, 0.0],
            [0.1, 0.2, 0.3],
        ] {
            for c in v {
                out.extend(f(c));
            }
            out.push(9);
        }
        for face in [&[0, 1, 2, 3][..], &[0, 1, 4]] {
            out.push(face.len() as u8);
            for &k in face {
                out.extend(i(k));
            }
            out.extend(i(7));
        }
        out
    }

    #[test]
    fn ascii_and_binary_of_either_endian_are_the_same_mesh() {
        let a = parse_bytes(QUAD_ASCII.as_bytes()).unwrap();
        assert_eq!(a.arities, [4, 3]);
        assert_eq!(
            a.corners.iter().map(|c| c[0]).collect::<Vec<_>>(),
            [0, 1, 2, 3, 0, 1, 4]
        );
        assert!(!a.has_normals());
        // "0.1" declared float is the f32 nearest 0.1, as a binary file holds it.
        assert_eq!(a.positions[4].x, f64::from(0.1f32));
        for big in [false, true] {
            let b = parse_bytes(&quad_binary(big)).unwrap();
            assert_eq!(b.positions, a.positions, "big endian: {big}");
            assert_eq!(b.corners, a.corners);
            assert_eq!(b.arities, a.arities);
        }
    }

    #[test]
    fn normals_and_vertex_index_and_crlf() {
        let m = parse_bytes(
            b"ply\r\nformat ascii 1.0\r\nelement vertex 3\r\nproperty double x\r\nproperty double y\r\n\
              property double z\r\nproperty float nx\r\nproperty float ny\r\nproperty float nz\r\n\
              element face 1\r\nproperty list uint8 uint32 vertex_index\r\nend_header\r\n\
              0 0 0 0 0 1\r\n1 0 0 0 0 1\r\n0 1 0 0 0 1\r\n3 0 1 2\r\n\r\n",
        )
        .unwrap();
        assert!(m.has_normals());
        assert_eq!(m.normals[2], DVec3::Z);
        assert_eq!(m.corners, [[0, 0], [1, 1], [2, 2]]);
    }

    #[test]
    fn binary_normals_are_read_and_checked_as_ascii_ones_are() {
        let head = |ty: &str, big: bool| {
            let format = if big { "big" } else { "little" };
            let props: String = ["x", "y", "z", "nx", "ny", "nz"]
                .iter()
                .map(|p| format!("property {ty} {p}\n"))
                .collect();
            format!(
                "ply\nformat binary_{format}_endian 1.0\nelement vertex 3\n{props}\
                 element face 1\nproperty list uchar int vertex_indices\nend_header\n"
            )
        };
        let rows = [
            [0.0, 0.0, 0.0, 0.0, 0.0, 1.0],
            [1.0, 0.0, 0.0, 0.0, 0.6, 0.8],
            [0.0, 1.0, 0.0, 1.0, 0.0, 0.0],
        ];
        let file = |ty: &str, big: bool, rows: &[[f64; 6]]| {
            let mut b = head(ty, big).into_bytes();
            for v in rows.iter().flatten() {
                match (ty, big) {
                    ("float", false) => b.extend((*v as f32).to_le_bytes()),
                    ("float", true) => b.extend((*v as f32).to_be_bytes()),
                    (_, false) => b.extend(v.to_le_bytes()),
                    (_, true) => b.extend(v.to_be_bytes()),
                }
            }
            b.push(3);
            for i in 0i32..3 {
                b.extend(if big {
                    i.to_be_bytes()
                } else {
                    i.to_le_bytes()
                });
            }
            b
        };
        for ty in ["float", "double"] {
            for big in [false, true] {
                let m = parse_bytes(&file(ty, big, &rows)).unwrap();
                assert_eq!(m.normals.len(), 3, "{ty} {big}");
                let expect = match ty {
                    "float" => DVec3::new(0.0, f64::from(0.6f32), f64::from(0.8f32)),
                    _ => DVec3::new(0.0, 0.6, 0.8),
                };
                assert_eq!(m.normals[1], expect, "{ty} {big}");
                assert_eq!(m.positions[2], DVec3::Y);
                assert!(m.has_normals());
                let mut bad = rows;
                bad[1][4] = f64::NAN;
                let e = parse_bytes(&file(ty, big, &bad)).unwrap_err().to_string();
                assert!(
                    e.contains("normal of vertex 2 has a non-finite component"),
                    "{e}"
                );
                let mut bad = rows;
                bad[2][0] = f64::INFINITY;
                let e = parse_bytes(&file(ty, big, &bad)).unwrap_err().to_string();
                assert!(e.contains("vertex 3 has a non-finite coordinate"), "{e}");
            }
        }
    }

    #[test]
    fn bad_files_name_the_file_the_line_and_the_fault() {
        let ascii = |body: &str| QUAD_ASCII.replace("0 0 0 9\n1 0 0 9\n", body);
        let cases: Vec<(String, &str)> = vec![
            ("".into(), "m.ply:1: "),
            ("plx\n".into(), "m.ply:1: "),
            ("ply\nformat ascii 2.0\n".into(), "m.ply:2: "),
            (
                "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nend_header\n0\n".into(),
                "m.ply:3: ",
            ),
            (
                "ply\nformat ascii 1.0\nproperty float x\n".into(),
                "m.ply:3: ",
            ),
            (
                "ply\nformat ascii 1.0\nelement vertex 3\nproperty quad x\n".into(),
                "m.ply:4: ",
            ),
            (
                "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\n".into(),
                "m.ply:4: ",
            ),
            (ascii("nan 0 0 9\n1 0 0 9\n"), "m.ply:13: "),
            (ascii("2e15 0 0 9\n1 0 0 9\n"), "m.ply:13: "),
            (ascii("0 0 9\n1 0 0 9\n"), "m.ply:13: "),
            (ascii("0 0 0 9 9\n1 0 0 9\n"), "m.ply:13: "),
            (ascii("0 0 x 9\n1 0 0 9\n"), "m.ply:13: "),
            (QUAD_ASCII.replace("3 0 1 4 7", "3 0 1 5 7"), "m.ply:19: "),
            (QUAD_ASCII.replace("3 0 1 4 7", "3 0 -1 4 7"), "m.ply:19: "),
            (QUAD_ASCII.replace("3 0 1 4 7", "2 0 1 7"), "m.ply:19: "),
            (QUAD_ASCII.replace("3 0 1 4 7", "3 0 1 7"), "m.ply:19: "),
            (
                QUAD_ASCII.replace("element face 2", "element face 3"),
                "m.ply:19: ",
            ),
            (
                QUAD_ASCII.replace("element face 2", "element face 1"),
                "m.ply:19: ",
            ),
            (QUAD_ASCII.replace("3 0 1 4 7", "300 0 1 4 7"), "m.ply:19: "),
        ];
        for (bad, prefix) in cases {
            let e = parse_bytes(bad.as_bytes()).unwrap_err().to_string();
            assert!(e.starts_with(prefix), "{bad:?} -> {e}");
            assert!(!e.contains('\n'), "{e}");
        }
        let whole = quad_binary(false);
        for cut in [whole.len() - 1, whole.len() - 30, whole.len() - 60] {
            let e = parse_bytes(&whole[..cut]).unwrap_err().to_string();
            assert!(
                e.starts_with("m.ply: at byte ") && e.contains("the file ends"),
                "{e}"
            );
        }
        let mut longer = whole.clone();
        longer.push(0);
        let e = parse_bytes(&longer).unwrap_err().to_string();
        assert!(e.contains("follow the last element"), "{e}");
    }

    #[test]
    fn faces_across_buffer_refills_and_a_bad_index_in_the_fast_path() {
        // 300k quads and triangles (over 3 MiB): faces straddle the 1 MiB buffer.
        let faces = 300_000u32;
        let head = |format: &str| {
            format!(
                "ply\nformat {format} 1.0\nelement vertex 4\nproperty float x\nproperty float y\n\
                 property float z\nelement face {faces}\nproperty list uchar int vertex_indices\nend_header\n"
            )
        };
        let mut ascii = head("ascii") + "0 0 0\n1 0 0\n1 1 0\n0 1 0\n";
        let mut binary = head("binary_little_endian").into_bytes();
        for v in [
            [0f32, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [1.0, 1.0, 0.0],
            [0.0, 1.0, 0.0],
        ] {
            for c in v {
                binary.extend(c.to_le_bytes());
            }
        }
        for k in 0..faces {
            let face: &[i32] = if k % 3 == 0 {
                &[0, 1, 2, 3]
            } else {
                &[(k % 4) as i32, 1, 2]
            };
            ascii += &face.len().to_string();
            binary.push(face.len() as u8);
            for &i in face {
                ascii += &format!(" {i}");
                binary.extend(i.to_le_bytes());
            }
            ascii += "\n";
        }
        let a = parse_bytes(ascii.as_bytes()).unwrap();
        let b = parse_bytes(&binary).unwrap();
        assert_eq!(a.arities.len(), faces as usize);
        assert_eq!(
            (a.corners == b.corners, a.arities == b.arities),
            (true, true)
        );
        // From a file, whose length sizes the corners up front.
        let path = std::env::temp_dir().join(format!("sheen-ply-faces-{}.ply", std::process::id()));
        std::fs::write(&path, &binary).unwrap();
        let c = load(&path).unwrap();
        std::fs::remove_file(&path).unwrap();
        assert_eq!(
            (c.corners == b.corners, c.arities == b.arities),
            (true, true)
        );
        // The last face's last index out of range, then negative.
        for bad in [4i32, -1] {
            let mut broken = binary.clone();
            let n = broken.len();
            broken[n - 4..].copy_from_slice(&bad.to_le_bytes());
            let e = parse_bytes(&broken).unwrap_err().to_string();
            assert!(
                e.contains(&format!("face {faces} refers to vertex {bad}")),
                "{e}"
            );
        }
    }

    /// A value of type `ty` (whose name the header uses) in the encoding `big` picks.
    fn value(ty: &str, big: bool, v: f64) -> Vec<u8> {
        macro_rules! bytes {
            ($x:expr) => {
                if big {
                    $x.to_be_bytes().to_vec()
                } else {
                    $x.to_le_bytes().to_vec()
                }
            };
        }
        match ty {
            "float" => bytes!(v as f32),
            "double" => bytes!(v),
            "uchar" => vec![v as u8],
            "short" => bytes!(v as i16),
            "int" => bytes!(v as i32),
            "ushort" => bytes!(v as u16),
            _ => unreachable!("{ty}"),
        }
    }

    /// A quad and a triangle whose vertices have texture coordinates named `names`, of
    /// type `ty`, in `format` (`ascii` or a binary one); with `extra`, each vertex also has
    /// a list, which the binary reader reads property by property.
    fn textured(names: [&str; 2], ty: &str, format: &str, extra: bool) -> Vec<u8> {
        let list = if extra {
            "property list uchar int extra\n"
        } else {
            ""
        };
        let mut out = format!(
            "ply\nformat {format} 1.0\nelement vertex 5\nproperty float x\nproperty {ty} {}\n\
             property float y\n{list}property float z\nproperty {ty} {}\nelement face 2\n\
             property list uchar int vertex_indices\nend_header\n",
            names[0], names[1]
        )
        .into_bytes();
        let big = format == "binary_big_endian";
        let scale = if ty == "float" || ty == "double" {
            0.25
        } else {
            1.0
        };
        for (i, [x, y]) in [[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0], [0.5, 2.0]]
            .into_iter()
            .enumerate()
        {
            let (u, v) = (i as f64 * scale, (4 - i) as f64 * scale);
            if format == "ascii" {
                let list = if extra { " 1 7" } else { "" };
                out.extend(format!("{x} {u} {y}{list} 0 {v}\n").bytes());
                continue;
            }
            out.extend(value("float", big, x));
            out.extend(value(ty, big, u));
            out.extend(value("float", big, y));
            if extra {
                out.push(1);
                out.extend(value("int", big, 7.0));
            }
            out.extend(value("float", big, 0.0));
            out.extend(value(ty, big, v));
        }
        for face in [&[0, 1, 2, 3][..], &[0, 1, 4]] {
            if format == "ascii" {
                let words: Vec<String> = face.iter().map(|i| i.to_string()).collect();
                out.extend(format!("{} {}\n", face.len(), words.join(" ")).bytes());
                continue;
            }
            out.push(face.len() as u8);
            for &k in face {
                out.extend(value("int", big, f64::from(k)));
            }
        }
        out
    }

    #[test]
    fn vertex_texture_coordinates_of_every_name_type_and_encoding() {
        let formats = ["ascii", "binary_little_endian", "binary_big_endian"];
        for (k, names) in UV_NAMES.into_iter().enumerate() {
            for ty in ["float", "double", "uchar", "short"] {
                for format in formats {
                    for extra in [false, true] {
                        let what = format!("{names:?} {ty} {format} {extra}");
                        let m = parse_bytes(&textured(names, ty, format, extra)).expect(&what);
                        let scale = if ty == "float" || ty == "double" {
                            0.25
                        } else {
                            1.0
                        };
                        let want: Vec<DVec2> = (0..5)
                            .map(|i| DVec2::new(i as f64, (4 - i) as f64) * scale)
                            .collect();
                        assert_eq!(m.uvs, want, "{what}");
                        // Each corner takes its vertex's.
                        assert_eq!(m.corner_uvs, [0, 1, 2, 3, 0, 1, 4], "{what}");
                        assert_eq!(m.positions[4], DVec3::new(0.5, 2.0, 0.0), "{what}");
                        assert_eq!(m.arities, [4, 3], "{what}");
                        if k > 0 || ty != "float" || extra {
                            continue;
                        }
                        // One of a pair without the other is refused, naming it.
                        let text = String::from_utf8_lossy(&textured(names, ty, format, extra))
                            .replace("property float v\n", "");
                        let e = parse_bytes(text.as_bytes()).unwrap_err().to_string();
                        assert!(
                            e.starts_with(
                                "m.ply:3: the vertex element has a `u` property but no `v`"
                            ),
                            "{e}"
                        );
                    }
                }
            }
        }
        // The first pair there is the one read.
        let both = "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n\
            property float z\nproperty float s\nproperty float t\nproperty uchar u\n\
            property uchar v\nelement face 1\nproperty list uchar int vertex_indices\n\
            end_header\n0 0 0 0.5 0.5 1 2\n1 0 0 0.5 0.5 1 2\n0 1 0 0.5 0.5 1 2\n3 0 1 2\n";
        let m = parse_bytes(both.as_bytes()).unwrap();
        assert_eq!(m.uvs, [DVec2::new(1.0, 2.0); 3]);
        // None: both tables stay empty.
        let plain = parse_bytes(QUAD_ASCII.as_bytes()).unwrap();
        assert!(plain.uvs.is_empty() && plain.corner_uvs.is_empty());
        // Non-finite ones are refused, in either encoding.
        let text = String::from_utf8_lossy(&textured(["u", "v"], "float", "ascii", false))
            .replace("1 0.25 0 0 0.75", "1 0.25 0 0 nan");
        let e = parse_bytes(text.as_bytes()).unwrap_err().to_string();
        assert!(
            e.starts_with("m.ply:13: texture coordinates of vertex 2 have a non-finite"),
            "{e}"
        );
        let mut binary = textured(["u", "v"], "float", "binary_little_endian", false);
        let header = binary
            .windows(11)
            .position(|w| w == b"end_header\n")
            .unwrap()
            + 11;
        // Vertex 2's v: its record is 5 floats, v the last.
        binary[header + 20 + 16..header + 40].copy_from_slice(&f32::INFINITY.to_le_bytes());
        let e = parse_bytes(&binary).unwrap_err().to_string();
        assert!(
            e.contains("texture coordinates of vertex 2 have a non-finite"),
            "{e}"
        );
    }

    /// A quad and a triangle whose faces list their corners' texture coordinates, in
    /// `format`; `values` gives the triangle's list.
    fn face_textured(format: &str, values: &[f32]) -> Vec<u8> {
        let mut out = format!(
            "ply\nformat {format} 1.0\nelement vertex 4\nproperty float x\nproperty float y\n\
             property float z\nproperty float u\nproperty float v\nelement face 2\n\
             property list uchar float texcoord\nproperty list uchar int vertex_indices\n\
             property uchar flags\nend_header\n"
        )
        .into_bytes();
        let big = format == "binary_big_endian";
        let quad: [f32; 8] = [0.0, 0.0, 1.0, 0.0, 1.0, 1.0, 0.0, 1.0];
        let faces: [(&[f32], &[i32]); 2] = [(&quad, &[0, 1, 2, 3]), (values, &[0, 2, 3])];
        if format == "ascii" {
            out.extend(b"0 0 0 9 9\n1 0 0 9 9\n1 1 0 9 9\n0 1 0 9 9\n");
            for (uv, face) in faces {
                let uv: Vec<String> = uv.iter().map(|t| t.to_string()).collect();
                let face: Vec<String> = face.iter().map(|i| i.to_string()).collect();
                let line = format!(
                    "{} {} {} {} 5\n",
                    uv.len(),
                    uv.join(" "),
                    face.len(),
                    face.join(" ")
                );
                out.extend(line.bytes());
            }
            return out;
        }
        for p in [[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]] {
            for c in [p[0], p[1], 0.0, 9.0, 9.0] {
                out.extend(value("float", big, c));
            }
        }
        for (uv, face) in faces {
            out.push(uv.len() as u8);
            for &t in uv {
                out.extend(value("float", big, f64::from(t)));
            }
            out.push(face.len() as u8);
            for &i in face {
                out.extend(value("int", big, f64::from(i)));
            }
            out.push(5);
        }
        out
    }

    #[test]
    fn face_texture_coordinates_are_each_corners_own() {
        let tri = [0.0, 0.0, 0.5, 0.5, 0.25, 1.0];
        for format in ["ascii", "binary_little_endian", "binary_big_endian"] {
            let m = parse_bytes(&face_textured(format, &tri)).expect(format);
            let t = |u: f32, v: f32| DVec2::new(f64::from(u), f64::from(v));
            // The faces' own, in place of the vertices' (9 9).
            assert_eq!(
                m.uvs,
                [
                    t(0.0, 0.0),
                    t(1.0, 0.0),
                    t(1.0, 1.0),
                    t(0.0, 1.0),
                    t(0.0, 0.0),
                    t(0.5, 0.5),
                    t(0.25, 1.0)
                ],
                "{format}"
            );
            assert_eq!(m.corner_uvs, [0, 1, 2, 3, 4, 5, 6], "{format}");
            assert_eq!(
                m.corners[4..].iter().map(|c| c[0]).collect::<Vec<_>>(),
                [0, 2, 3]
            );
            // Not two for each corner, or not finite: refused, naming the face.
            for (bad, says) in [
                (
                    &tri[..4],
                    "face 2: its texcoord list has 4 values, not 2 for each of its 3",
                ),
                (
                    &[0.0, 0.0, 1.0, f32::NAN, 0.0, 1.0][..],
                    "face 2: its texcoord list has a non-finite",
                ),
            ] {
                let e = parse_bytes(&face_textured(format, bad))
                    .unwrap_err()
                    .to_string();
                let at = if format == "ascii" {
                    "m.ply:19: "
                } else {
                    "m.ply: at byte "
                };
                assert!(e.starts_with(at) && e.contains(says), "{format}: {e}");
            }
        }
    }

    #[test]
    fn a_header_that_lies_is_refused_before_anything_is_reserved() {
        let dir = std::env::temp_dir().join(format!("sheen-ply-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("liar.ply");
        let bytes = String::from_utf8_lossy(&quad_binary(false))
            .into_owned()
            .replace("element vertex 5", "element vertex 4000000000");
        std::fs::write(&path, bytes.as_bytes()).unwrap();
        let e = load(&path).unwrap_err().to_string();
        assert!(
            e.contains("liar.ply:4: ") && e.contains("4000000000"),
            "{e}"
        );
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
