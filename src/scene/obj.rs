//! Wavefront OBJ files, keeping polygons whole, with their MTL materials (through tobj).
//!
//! The geometry has a reader of its own (`obj_text.rs`) that means by each line what tobj
//! means, and here the objects are given their vertices as tobj's models have them. tobj
//! parsed at 160 MB/s, three fifths of the time a 500k-triangle file took from start to
//! PNG (docs/performance.md, "A reader of sheen's own"). The file is read in windows, each
//! cut in two halves parsed on two threads.
//!
//! `mtllib` and `usemtl` lines are noted with their line and resolved here, so that
//! materials never split the mesh (a vertex shared by two materials stays one vertex, and
//! averaged normals do not change with the materials) and every missing library or unknown
//! name has its line.

use super::file_material::FileMaterial;
use super::mesh::{FaceGroup, Mesh, NO_NORMAL, NO_UV};
use super::mtl;
use super::obj_text::{self, Counts, Piece, Stop, TexIndex, MISSING};
use super::Materials;
use crate::{Error, Result};
use glam::{DVec2, DVec3};
use std::collections::HashMap;
use std::io::Read;
use std::path::{Path, PathBuf};

/// The largest OBJ (or PLY) file sheen reads. The reader keeps the whole file's numbers in
/// memory and the mesh and its triangles take a few times that again, so the bound keeps a stray
/// multi-GB file from exhausting memory; 512 MiB is about 20 million triangles.
pub const MAX_OBJ_BYTES: u64 = 512 << 20;

/// What the file says about materials, before any library is read.
#[derive(Clone, Debug, Default, PartialEq)]
pub(super) struct MaterialRefs {
    /// `mtllib` lines: line number and the rest of the line.
    pub libraries: Vec<(usize, String)>,
    /// `usemtl` lines: line number, material name, first polygon under it.
    pub uses: Vec<(usize, String, u32)>,
}

/// A mesh with its materials resolved, and what the user should hear about them.
#[derive(Clone, Debug, Default)]
pub(super) struct Loaded {
    pub mesh: Mesh,
    /// Missing libraries and unknown names that `materials = "auto"` let through.
    pub warnings: Vec<String>,
    /// Values sheen changed or ignored (for `--explain` and the report).
    pub notes: Vec<String>,
    /// The MTL libraries it named, read or missing: what else a cache of the loaded mesh
    /// must watch besides the OBJ itself.
    pub libraries: Vec<PathBuf>,
}

/// Opens `path` after checking its size against [`MAX_OBJ_BYTES`].
pub(super) fn open_bounded(path: &Path) -> Result<std::fs::File> {
    let file = std::fs::File::open(path).map_err(|e| Error::io(path, e))?;
    let len = file.metadata().map_err(|e| Error::io(path, e))?.len();
    if len > MAX_OBJ_BYTES {
        return Err(Error::mesh(
            path,
            None,
            format!(
                "{len} bytes is larger than the {} MiB sheen reads; decimate or split the mesh",
                MAX_OBJ_BYTES >> 20
            ),
        ));
    }
    Ok(file)
}

/// Loads every object and group of the file into one mesh, with its materials as `mode`
/// asks.
pub(super) fn load_with_materials(path: &Path, mode: Materials) -> Result<Loaded> {
    let (mut mesh, refs) = parse_with_refs(&mut open_bounded(path)?, path)?;
    if mode == Materials::Scene {
        return Ok(Loaded {
            mesh,
            ..Loaded::default()
        });
    }
    let dir = path.parent().unwrap_or(Path::new(""));
    let mut out = Loaded::default();
    let libraries = std::cell::RefCell::new(Vec::new());
    resolve_materials(&mut mesh, &refs, path, mode, &mut out, |file| {
        let library = dir.join(file);
        libraries.borrow_mut().push(library.clone());
        mtl::load(&library)
    })?;
    out.libraries = libraries.into_inner();
    out.mesh = mesh;
    Ok(out)
}

/// The library files of one `mtllib` line: the whole rest of the line if that names a file
/// beside the OBJ (names may hold spaces), else each word (the spec's list of names).
fn library_names(dir: &Path, rest: &str) -> Vec<String> {
    if dir.join(rest).is_file() || !rest.contains(char::is_whitespace) {
        vec![rest.to_string()]
    } else {
        rest.split_whitespace().map(str::to_string).collect()
    }
}

/// Reads the libraries of `refs` with `read` and gives `mesh` its face groups.
pub(super) fn resolve_materials(
    mesh: &mut Mesh,
    refs: &MaterialRefs,
    path: &Path,
    mode: Materials,
    out: &mut Loaded,
    read: impl Fn(&str) -> Result<Vec<FileMaterial>>,
) -> Result<()> {
    let strict = mode == Materials::File;
    let here = |line: usize| format!("{}:{line}", path.display());
    if strict && refs.libraries.is_empty() {
        return Err(Error::mesh(
            path,
            None,
            "names no mtllib, and `materials = \"file\"` asks for its materials",
        ));
    }
    let dir = path.parent().unwrap_or(Path::new(""));
    let mut library: Vec<FileMaterial> = Vec::new();
    let mut read_names: Vec<String> = Vec::new();
    // Names a missing library would have defined are covered by its warning.
    let mut missing_library = false;
    for (line, rest) in &refs.libraries {
        for name in library_names(dir, rest) {
            match read(&name) {
                Ok(materials) => {
                    read_names.push(name);
                    for m in materials {
                        if !library.iter().any(|l| l.name == m.name) {
                            library.push(m);
                        }
                    }
                }
                Err(Error::Io { path: p, error }) => {
                    let message = format!("mtllib {name:?}: cannot read {} ({error})", p.display());
                    if strict {
                        return Err(Error::mesh(path, Some(*line), message));
                    }
                    out.warnings.push(format!(
                        "{}: {message}; faces under its materials use the object's material",
                        here(*line)
                    ));
                    missing_library = true;
                }
                Err(e) => return Err(e),
            }
        }
    }
    let mut used: Vec<FileMaterial> = Vec::new();
    let mut index_of: HashMap<&str, u32> = HashMap::new();
    let mut unknown: Vec<&str> = Vec::new();
    let mut groups: Vec<FaceGroup> = Vec::new();
    for (line, name, first) in &refs.uses {
        let material = match index_of.get(name.as_str()) {
            Some(&i) => Some(i),
            None => match library.iter().find(|m| m.name == *name) {
                Some(m) => {
                    let i = used.len() as u32;
                    used.push(m.clone());
                    index_of.insert(name, i);
                    Some(i)
                }
                None => {
                    let message = format!(
                        "usemtl {name:?}: no such material in {}",
                        if read_names.is_empty() {
                            "any library read".to_string()
                        } else {
                            read_names.join(", ")
                        }
                    );
                    if strict {
                        return Err(Error::mesh(path, Some(*line), message));
                    }
                    if !missing_library && !unknown.contains(&name.as_str()) {
                        unknown.push(name);
                        out.warnings.push(format!(
                            "{}: {message}; its faces use the object's material",
                            here(*line)
                        ));
                    }
                    None
                }
            },
        };
        // A later group starting at the same polygon replaces an empty one.
        if groups.last().is_some_and(|g| g.first_polygon == *first) {
            groups.pop();
        }
        if groups.last().is_none_or(|g| g.material != material) {
            groups.push(FaceGroup {
                first_polygon: *first,
                material,
            });
        }
    }
    groups.retain(|g| (g.first_polygon as usize) < mesh.polygon_count());
    if groups.iter().all(|g| g.material.is_none()) {
        groups.clear();
    } else if groups.first().is_some_and(|g| g.first_polygon > 0) {
        groups.insert(
            0,
            FaceGroup {
                first_polygon: 0,
                material: None,
            },
        );
    }
    for m in &used {
        out.notes.extend(m.notes.iter().cloned());
        if !m.ignored.is_empty() {
            out.notes.push(format!(
                "material {:?}: ignored (outside the classic model): {}",
                m.name,
                m.ignored.join(", ")
            ));
        }
    }
    mesh.materials = used;
    mesh.groups = groups;
    Ok(())
}

/// Parses OBJ text from `reader`, ignoring materials; `path` names it in errors.
pub fn parse(reader: &mut impl Read, path: &Path) -> Result<Mesh> {
    parse_with_refs(reader, path).map(|(mesh, _)| mesh)
}

/// How a file is cut for reading: windows of `window` bytes (whole lines), each split in
/// two halves read at once when it is at least `split_at` bytes long.
#[derive(Clone, Copy, Debug)]
pub(super) struct Cuts {
    pub window: usize,
    pub split_at: usize,
}

impl Cuts {
    /// 2 MiB windows keep the text in memory small beside the mesh (the 10M-triangle OBJ
    /// is 364 MB), and the window and the halves' tables in the caches: the 500k-triangle
    /// OBJ loaded in 114 ms against 135 with 8 MiB windows and 131 with 1 MiB ones
    /// (`load_speed`, medians of 8 runs alternating). Below 256 KiB a second thread costs
    /// more than it saves.
    pub const DEFAULT: Cuts = Cuts {
        window: 2 << 20,
        split_at: 256 << 10,
    };
}

/// Parses OBJ text and notes its `mtllib` and `usemtl` lines.
pub(super) fn parse_with_refs(reader: &mut impl Read, path: &Path) -> Result<(Mesh, MaterialRefs)> {
    parse_cut(reader, path, Cuts::DEFAULT)
}

/// [`parse_with_refs`], reading `cuts.window` bytes at a time.
pub(super) fn parse_cut(
    reader: &mut impl Read,
    path: &Path,
    cuts: Cuts,
) -> Result<(Mesh, MaterialRefs)> {
    read_text(reader, path, cuts)?.finish(path)
}

/// The file's records, read `cuts.window` bytes at a time, before objects are remapped.
fn read_text(reader: &mut impl Read, path: &Path, cuts: Cuts) -> Result<Text> {
    // The window and the stretches' tables are freed before the mesh is resolved; mapped,
    // they go back to the kernel then instead of staying in the heap beneath the
    // resolution's peak (1142-1162 against 1137 MiB on the 10M-triangle OBJ).
    let _mapped = crate::gpu::host::map_large_blocks();
    let mut text = Text::default();
    let mut pieces = [Piece::reserved(), Piece::reserved()];
    let mut source = Source {
        reader,
        eof: false,
        first: true,
    };
    // The next window is read while this one's second half is parsed.
    let mut buf = vec![0u8; cuts.window.max(BOM.len())];
    let mut next = vec![0u8; buf.len()];
    let mut filled = 0;
    source.fill(&mut buf, &mut filled, path)?;
    while filled > 0 {
        let cut = if source.eof {
            filled
        } else {
            match buf[..filled].iter().rposition(|&b| b == b'\n') {
                Some(i) => i + 1,
                None => {
                    // One line longer than the window: widen it.
                    buf.resize(buf.len() * 2, 0);
                    source.fill(&mut buf, &mut filled, path)?;
                    continue;
                }
            }
        };
        if next.len() < buf.len() {
            next.resize(buf.len(), 0);
        }
        let mut next_filled = filled - cut;
        next[..next_filled].copy_from_slice(&buf[cut..filled]);
        text.take(&buf[..cut], cuts.split_at, &mut pieces, path, &mut || {
            source.fill(&mut next, &mut next_filled, path)
        })?;
        std::mem::swap(&mut buf, &mut next);
        filled = next_filled;
    }
    let end = text.before;
    text.end_object(end);
    Ok(text)
}

/// The file being read, window by window.
struct Source<'a, R> {
    reader: &'a mut R,
    eof: bool,
    /// Whether nothing has been read yet.
    first: bool,
}

impl<R: Read> Source<'_, R> {
    /// Reads into `buf` after its first `filled` bytes until it is full or the file ends.
    fn fill(&mut self, buf: &mut [u8], filled: &mut usize, path: &Path) -> Result<()> {
        while !self.eof && *filled < buf.len() {
            match self.reader.read(&mut buf[*filled..]) {
                Ok(0) => self.eof = true,
                Ok(n) => *filled += n,
                Err(e) if e.kind() == std::io::ErrorKind::Interrupted => {}
                Err(e) => return Err(Error::io(path, e)),
            }
            // A byte-order mark, as Windows editors write: read as text it would hide the
            // first line's keyword (tobj dropped that line, and with it the first vertex).
            if self.first && (*filled >= BOM.len() || self.eof) {
                self.first = false;
                if buf[..*filled].starts_with(BOM) {
                    buf.copy_within(BOM.len()..*filled, 0);
                    *filled -= BOM.len();
                }
            }
        }
        Ok(())
    }
}

/// UTF-8's byte-order mark.
const BOM: &[u8] = b"\xef\xbb\xbf";

/// The whole file's records, as its stretches arrive, and the objects they end.
#[derive(Default)]
#[cfg_attr(test, derive(Clone))]
struct Text {
    before: Counts,
    positions: Vec<DVec3>,
    normals: Vec<DVec3>,
    texcoords: Vec<DVec2>,
    corners: Vec<[u32; 2]>,
    /// Texture indices beside `corners` ([`MISSING`] where a corner has none); empty until
    /// the file's first corner with one.
    corner_uvs: Vec<u32>,
    arities: Vec<u32>,
    refs: MaterialRefs,
    /// Objects (tobj's models) so far: the faces of each have their own vertices.
    objects: Vec<Object>,
    /// Where the open object began, and its texture indices' largest so far.
    open: Counts,
    open_texcoord: Option<TexIndex>,
}

/// One object's faces, and what the file had defined when it ended: its faces may refer
/// to anything defined up to there (tobj's rule).
#[derive(Clone, Copy, Debug)]
struct Object {
    start: Counts,
    end: Counts,
    /// The largest texture index of its faces, with its line in the file.
    max_texcoord: Option<TexIndex>,
}

impl Object {
    /// Its largest texture index if that refers to no `vt` line up to its end. Where the
    /// file has none there, its texture indices are ignored, as tobj ignores them.
    fn texcoord_beyond(&self) -> Option<TexIndex> {
        let n = self.end.texcoords as u64;
        self.max_texcoord.filter(|t| n > 0 && t.index >= n)
    }
}

// A corner the reader found no texture index for is the mesh's corner without one.
const _: () = assert!(MISSING == NO_UV);

fn fail(path: &Path, line: usize, message: String) -> Error {
    Error::mesh(path, Some(line), message)
}

impl Text {
    /// Reads the whole lines `bytes`, in two halves at once when it is long enough, into
    /// `pieces` (reused from window to window), and calls `read_next` once (an error it
    /// returns comes after any in `bytes`).
    ///
    /// The first half is appended, and the next window read, while the second half is
    /// still being parsed, so the first is cut short of the middle: on the 500k-triangle
    /// OBJ appending took a sixth of the time parsing did, and reading about as long, 19
    /// and 10-15 ms in all on one core while the other waited.
    fn take(
        &mut self,
        bytes: &[u8],
        split_at: usize,
        pieces: &mut [Piece; 2],
        path: &Path,
        read_next: &mut dyn FnMut() -> Result<()>,
    ) -> Result<()> {
        let near = bytes.len() * 7 / 16;
        let mid = if bytes.len() >= split_at {
            bytes[near..]
                .iter()
                .position(|&b| b == b'\n')
                .map(|i| near + i + 1)
                .filter(|&m| m < bytes.len())
        } else {
            None
        };
        let [first, second] = pieces;
        let Some(mid) = mid else {
            let read = obj_text::read(bytes, Some(&self.before), first);
            self.add(first, read, path)?;
            return read_next();
        };
        let (a, b) = bytes.split_at(mid);
        let (read_second, next) = std::thread::scope(|s| {
            let worker = s.spawn(|| obj_text::read(b, None, &mut *second));
            let read_first = obj_text::read(a, Some(&self.before), first);
            let added = self.add(first, read_first, path);
            let next = if added.is_ok() { read_next() } else { Ok(()) };
            let read_second = worker
                .join()
                .unwrap_or_else(|panic| std::panic::resume_unwind(panic));
            added.map(|()| (read_second, next))
        })?;
        let read_second = match read_second {
            Err(Stop::NeedsBase) => obj_text::read(b, Some(&self.before), second),
            other => other,
        };
        self.add(second, read_second, path)?;
        next
    }

    /// Appends a stretch that followed everything so far.
    fn add(
        &mut self,
        piece: &mut Piece,
        read: std::result::Result<(), Stop>,
        path: &Path,
    ) -> Result<()> {
        let b = self.before;
        // A relative position before the file's first vertex, on a corner read before the
        // stretch stopped, is its first error, as it is when the stretch is read knowing
        // its base (the index is checked as soon as its corner is read).
        let read_corners = piece.corners.len();
        for d in piece.deferred.iter().filter(|d| d.corner < read_corners) {
            match d.resolve(&b) {
                Ok(index) => piece.corners[d.corner][d.slot] = index,
                Err(message) => return Err(fail(path, b.lines + d.line, message)),
            }
        }
        match read {
            Ok(()) => {}
            Err(Stop::Bad {
                line,
                record,
                message,
            }) => {
                let message = match record {
                    Some(r) => format!("{} {message}", r.name(&b)),
                    None => message,
                };
                return Err(fail(path, b.lines + line, message));
            }
            Err(Stop::NeedsBase) => unreachable!("a stretch read with its base never waits"),
        }
        // The stretch's lines become the file's.
        let in_file = |t: Option<TexIndex>| {
            t.map(|t| TexIndex {
                line: b.lines + t.line,
                ..t
            })
        };
        for brk in &piece.breaks {
            self.open_texcoord = TexIndex::max(self.open_texcoord, in_file(brk.max_texcoord));
            let at = b.plus(&brk.at);
            self.end_object(at);
        }
        self.open_texcoord = TexIndex::max(self.open_texcoord, in_file(piece.max_texcoord));
        self.positions.extend_from_slice(&piece.positions);
        self.normals.extend_from_slice(&piece.normals);
        self.texcoords.extend_from_slice(&piece.texcoords);
        if !piece.corner_uvs.is_empty() {
            self.corner_uvs.resize(self.corners.len(), MISSING);
            self.corner_uvs.extend_from_slice(&piece.corner_uvs);
        } else if !self.corner_uvs.is_empty() {
            self.corner_uvs
                .resize(self.corners.len() + piece.corners.len(), MISSING);
        }
        self.corners.extend_from_slice(&piece.corners);
        self.arities.extend_from_slice(&piece.arities);
        for (line, rest) in piece.libraries.drain(..) {
            self.refs.libraries.push((b.lines + line, rest));
        }
        for (line, name, polygons) in piece.uses.drain(..) {
            let first = u32::try_from(b.polygons + polygons).unwrap_or(u32::MAX);
            self.refs.uses.push((b.lines + line, name, first));
        }
        self.before = b.plus(&piece.counts);
        Ok(())
    }

    /// Ends the open object at `at` if it has faces (an `o` or `g` line, or the end).
    fn end_object(&mut self, at: Counts) {
        if at.polygons > self.open.polygons {
            self.objects.push(Object {
                start: self.open,
                end: at,
                max_texcoord: self.open_texcoord.take(),
            });
            self.open = at;
        }
    }

    /// Gives each object its own vertices, normals and texture coordinates, in the order
    /// its faces first use them, as tobj's models have them; checks every index against
    /// its object's end.
    fn finish(mut self, path: &Path) -> Result<(Mesh, MaterialRefs)> {
        let no_line = |message: String| Error::mesh(path, None, message);
        if self.arities.is_empty() {
            return Err(no_line("has no faces".into()));
        }
        let refs = std::mem::take(&mut self.refs);
        let mesh = if self.in_file_order() {
            self.kept_in_file_order()
        } else {
            self.remapped(path)?
        };
        Ok((mesh, refs))
    }

    /// The remap of [`Text::finish`], for any file.
    fn remapped(mut self, path: &Path) -> Result<Mesh> {
        let no_line = |message: String| Error::mesh(path, None, message);
        let with_uvs = !self.corner_uvs.is_empty();
        let mut mesh = Mesh {
            positions: Vec::with_capacity(self.positions.len()),
            normals: Vec::with_capacity(self.normals.len()),
            uvs: Vec::with_capacity(if with_uvs { self.texcoords.len() } else { 0 }),
            ..Mesh::default()
        };
        // Per file position, normal and texture coordinate: the object that last used it,
        // and its index there.
        let mut position_of = vec![(u32::MAX, 0u32); self.positions.len()];
        let mut normal_of = vec![(u32::MAX, 0u32); self.normals.len()];
        let mut uv_of = vec![(u32::MAX, 0u32); if with_uvs { self.texcoords.len() } else { 0 }];
        let mut without_normals = false;
        for (o, object) in self.objects.iter().enumerate() {
            let o = o as u32;
            let e = &object.end;
            if let Some(t) = object.texcoord_beyond() {
                return Err(texcoord_beyond(path, t, e.texcoords));
            }
            if with_uvs {
                // As normals are, but a corner without a texture index keeps none: unlike a
                // normal, a texture coordinate borrowed from the corner before would be
                // wrong, not merely rough.
                for t in &mut self.corner_uvs[object.start.corners..e.corners] {
                    if *t == MISSING || e.texcoords == 0 {
                        *t = NO_UV;
                        continue;
                    }
                    // In range: `texcoord_beyond` checked the largest.
                    let slot = &mut uv_of[*t as usize];
                    if slot.0 != o {
                        *slot = (o, mesh.uvs.len() as u32);
                        mesh.uvs.push(self.texcoords[*t as usize]);
                    }
                    *t = slot.1;
                }
            }
            let has_normals = e.normals > 0;
            without_normals |= !has_normals;
            let mut last_normal = None;
            for c in &mut self.corners[object.start.corners..e.corners] {
                let v = c[0] as usize;
                if v >= e.positions {
                    return Err(no_line(format!(
                        "a face refers to vertex {} beyond the {} vertices",
                        v + 1,
                        e.positions
                    )));
                }
                let slot = &mut position_of[v];
                if slot.0 != o {
                    *slot = (o, mesh.positions.len() as u32);
                    mesh.positions.push(self.positions[v]);
                }
                c[0] = slot.1;
                if !has_normals {
                    c[1] = NO_NORMAL;
                    continue;
                }
                // A corner without a normal takes the one before it in its object (the
                // object's first, the file's first normal): tobj's rule.
                let n = match (c[1], last_normal) {
                    (MISSING, Some(last)) => {
                        c[1] = last;
                        continue;
                    }
                    (MISSING, None) => 0,
                    (n, _) if n as usize >= e.normals => {
                        return Err(no_line(format!(
                            "a face refers to normal {} beyond the {} normals",
                            u64::from(n) + 1,
                            e.normals
                        )))
                    }
                    (n, _) => n as usize,
                };
                let slot = &mut normal_of[n];
                if slot.0 != o {
                    *slot = (o, mesh.normals.len() as u32);
                    mesh.normals.push(self.normals[n]);
                }
                c[1] = slot.1;
                last_normal = Some(slot.1);
            }
        }
        if without_normals {
            for c in &mut self.corners {
                c[1] = NO_NORMAL;
            }
        }
        mesh.corners = self.corners;
        mesh.arities = self.arities;
        if !mesh.uvs.is_empty() {
            mesh.corner_uvs = self.corner_uvs;
        }
        Ok(mesh)
    }

    /// Whether the file is one object whose faces first use its positions, normals and
    /// texture coordinates in the order the file defines them, every index in range: then
    /// the remap in [`Text::finish`] would copy them as they are. Exporters write most
    /// files this way; on the 500k-triangle OBJ, copying and the remap's tables took 3,600
    /// page faults.
    fn in_file_order(&self) -> bool {
        let [object] = self.objects[..] else {
            return false;
        };
        let e = &object.end;
        if object.texcoord_beyond().is_some() {
            return false;
        }
        if e.texcoords > 0 {
            let mut uvs = 0;
            for &t in &self.corner_uvs {
                if t == MISSING {
                    continue;
                }
                if t as usize > uvs {
                    return false;
                }
                uvs += usize::from(t as usize == uvs);
            }
        }
        let (mut positions, mut normals, mut used_normal) = (0, 0, false);
        for c in &self.corners[object.start.corners..e.corners] {
            let v = c[0] as usize;
            if v > positions || v >= e.positions {
                return false;
            }
            positions += usize::from(v == positions);
            if e.normals == 0 {
                continue;
            }
            let n = match c[1] {
                MISSING if used_normal => continue,
                MISSING => 0,
                n => n as usize,
            };
            if n > normals || n >= e.normals {
                return false;
            }
            normals += usize::from(n == normals);
            used_normal = true;
        }
        true
    }

    /// The mesh [`Text::finish`] makes of a file [`Text::in_file_order`]: the positions,
    /// normals and texture coordinates the faces use, kept where they are, and each corner
    /// without a normal given the one before it (tobj's rule, as in the remap).
    fn kept_in_file_order(mut self) -> Mesh {
        // What the object's end had defined, as in the remap: a `g` line after the last
        // face ends the object before any `vn` or `vt` that follows it.
        let end = self.objects.first().map_or(self.before, |o| o.end);
        let has_normals = end.normals > 0;
        let mut uvs = Vec::new();
        let mut corner_uvs = Vec::new();
        if end.texcoords > 0 && !self.corner_uvs.is_empty() {
            // MISSING is NO_UV: the indices are kept as they are.
            let used = self
                .corner_uvs
                .iter()
                .filter(|&&t| t != MISSING)
                .map(|&t| t as usize + 1)
                .max()
                .unwrap_or(0);
            if used > 0 {
                self.texcoords.truncate(used);
                uvs = self.texcoords;
                corner_uvs = self.corner_uvs;
            }
        }
        let (mut positions, mut normals, mut last) = (0, 0, None);
        for c in &mut self.corners {
            positions = positions.max(c[0] as usize + 1);
            if !has_normals {
                c[1] = NO_NORMAL;
                continue;
            }
            let n = match (c[1], last) {
                (MISSING, Some(last)) => last,
                (MISSING, None) => 0,
                (n, _) => n,
            };
            c[1] = n;
            last = Some(n);
            normals = normals.max(n as usize + 1);
        }
        self.positions.truncate(positions);
        self.normals.truncate(normals);
        Mesh {
            positions: self.positions,
            normals: self.normals,
            corners: self.corners,
            arities: self.arities,
            uvs,
            corner_uvs,
            ..Mesh::default()
        }
    }
}

/// A face's texture index `t` that refers to none of the `count` texture coordinates its
/// object may use.
fn texcoord_beyond(path: &Path, t: TexIndex, count: usize) -> Error {
    fail(
        path,
        t.line,
        format!(
            "face corner texture index {} refers to none of the {count} `vt` lines before its object ends",
            t.written
        ),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse_str(s: &str) -> Result<Mesh> {
        parse(&mut s.as_bytes(), Path::new("m.obj"))
    }

    /// One object's faces over `positions` positions, `normals` normals and `texcoords`
    /// texture coordinates, made by a small LCG: in the file's order where `in_order` (each
    /// corner an index used before or the next new one), else anywhere; some corners
    /// without a normal or a texture index; some of each after the last one used.
    fn one_object(seed: u64, in_order: bool) -> String {
        let mut state = seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        let mut next = |n: usize| {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (state >> 33) as usize % n.max(1)
        };
        let (positions, normals) = (3 + next(40), next(3) * (1 + next(30)));
        let texcoords = next(3) * (1 + next(30));
        let mut out = String::new();
        for i in 0..positions {
            out += &format!("v {i} {} 0.5\n", i % 7);
        }
        for i in 0..normals {
            out += &format!("vn 0 {} 1\n", i % 5);
        }
        for i in 0..texcoords {
            out += &format!("vt {} {}\n", i % 3, i % 4);
        }
        let (mut used_p, mut used_n, mut used_t) = (0, 0, 0);
        let pick = |used: &mut usize, count: usize, next: &mut dyn FnMut(usize) -> usize| {
            let i = if in_order {
                let i = next(*used + 1).min(count - 1);
                *used = (*used).max(i + 1);
                i
            } else {
                next(count)
            };
            i + 1
        };
        for _ in 0..1 + next(30) {
            out += "f";
            for _ in 0..3 + next(3) {
                let v = pick(&mut used_p, positions, &mut next);
                let t = if texcoords > 0 && next(4) > 0 {
                    pick(&mut used_t, texcoords, &mut next).to_string()
                } else {
                    String::new()
                };
                if normals > 0 && next(4) > 0 {
                    let n = pick(&mut used_n, normals, &mut next);
                    out += &format!(" {v}/{t}/{n}");
                } else if t.is_empty() {
                    out += &format!(" {v}");
                } else {
                    out += &format!(" {v}/{t}");
                }
            }
            out += "\n";
        }
        out
    }

    #[test]
    fn a_file_in_order_keeps_its_arrays_as_the_remap_would_make_them() {
        let path = Path::new("m.obj");
        let (mut kept, mut textured) = (0, 0);
        for seed in 0..400 {
            let text = one_object(seed, seed % 4 != 0);
            let read = read_text(&mut text.as_bytes(), path, Cuts::DEFAULT).unwrap();
            let in_order = read.in_file_order();
            if seed % 4 != 0 {
                assert!(in_order, "{text}");
            }
            if in_order {
                kept += 1;
                let remapped = read.clone().remapped(path).unwrap();
                let kept = read.kept_in_file_order();
                assert_eq!(kept.positions, remapped.positions, "{text}");
                assert_eq!(kept.normals, remapped.normals, "{text}");
                assert_eq!(kept.corners, remapped.corners, "{text}");
                assert_eq!(kept.arities, remapped.arities, "{text}");
                assert_eq!(kept.uvs, remapped.uvs, "{text}");
                assert_eq!(kept.corner_uvs, remapped.corner_uvs, "{text}");
                textured += usize::from(!kept.uvs.is_empty());
            }
        }
        assert!(kept >= 300 && textured >= 100, "{kept} {textured}");
        // A `g` line after the last face ends the object before the `vn` and `vt` lines
        // that follow: its faces have neither, however the file is kept.
        let late = "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1/1/1 2/1/1 3/1/1\ng\nvn 0 0 1\nvt 0 0\n";
        let read = read_text(&mut late.as_bytes(), path, Cuts::DEFAULT).unwrap();
        assert!(read.in_file_order());
        let (kept, remapped) = (
            read.clone().kept_in_file_order(),
            read.remapped(path).unwrap(),
        );
        assert_eq!(kept, remapped);
        assert!(!kept.has_normals() && kept.uvs.is_empty() && kept.corner_uvs.is_empty());
        // Out of order, two objects, or an index out of range: the remap decides.
        for text in [
            "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 2 1 3\n",
            "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\no b\nf 1 2 3\n",
            "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 4\n",
            "v 0 0 0\nv 1 0 0\nv 0 1 0\nvn 0 0 1\nf 1//1 2//2 3//1\n",
            "v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvt 1 0\nf 1/2 2/1 3\n",
            "v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nf 1/1 2/2 3\n",
        ] {
            let read = read_text(&mut text.as_bytes(), path, Cuts::DEFAULT).unwrap();
            assert!(!read.in_file_order(), "{text}");
        }
    }

    #[test]
    fn quads_keep_their_arity() {
        let m = parse_str("v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3 4\n").unwrap();
        assert_eq!(m.arities, vec![4]);
        assert!(!m.has_normals());
    }

    #[test]
    fn normals_follow_their_own_indices() {
        let m = parse_str("v 0 0 0\nv 1 0 0\nv 0 1 0\nvn 0 0 1\nf 1//1 2//1 3//1\n").unwrap();
        assert!(m.has_normals());
        assert_eq!(m.corners, vec![[0, 0], [1, 0], [2, 0]]);
    }

    fn with_materials(obj: &str, mtl: &str, mode: Materials) -> Result<Loaded> {
        let path = Path::new("m.obj");
        let (mut mesh, refs) = parse_with_refs(&mut obj.as_bytes(), path)?;
        let mut out = Loaded::default();
        resolve_materials(&mut mesh, &refs, path, mode, &mut out, |name| {
            if name == "m.mtl" {
                mtl::parse(&mut mtl.as_bytes(), Path::new("m.mtl"))
            } else {
                Err(Error::io(
                    name,
                    std::io::Error::from(std::io::ErrorKind::NotFound),
                ))
            }
        })?;
        out.mesh = mesh;
        Ok(out)
    }

    const TWO_MATERIALS: &str = "mtllib m.mtl\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\n\
        f 1 2 3\nusemtl red\nf 1 3 4\nf 1 2 4\nusemtl nope\nf 2 3 4\nusemtl blue\nf 1 2 3\n";
    const LIBRARY: &str = "newmtl red\nKd 1 0 0\nnewmtl blue\nKd 0 0 1\n";

    #[test]
    fn usemtl_runs_become_face_groups_without_splitting_the_mesh() {
        let l = with_materials(TWO_MATERIALS, LIBRARY, Materials::Auto).unwrap();
        let m = &l.mesh;
        // Four positions, shared by every material: materials do not split the mesh.
        assert_eq!(m.positions.len(), 4);
        assert_eq!(m.arities.len(), 5);
        let names: Vec<&str> = m.materials.iter().map(|m| m.name.as_str()).collect();
        assert_eq!(names, ["red", "blue"]);
        let g: Vec<(u32, Option<u32>)> = m
            .groups
            .iter()
            .map(|g| (g.first_polygon, g.material))
            .collect();
        assert_eq!(g, [(0, None), (1, Some(0)), (3, None), (4, Some(1))]);
        assert_eq!(l.warnings.len(), 1);
        assert!(
            l.warnings[0].starts_with("m.obj:10: usemtl \"nope\""),
            "{:?}",
            l.warnings
        );
        // The same file without its materials is the same geometry.
        let plain = parse(&mut TWO_MATERIALS.as_bytes(), Path::new("m.obj")).unwrap();
        assert_eq!(plain.corners, m.corners);
        assert!(plain.groups.is_empty());
    }

    #[test]
    fn file_mode_refuses_what_auto_warns_of() {
        let e = with_materials(TWO_MATERIALS, LIBRARY, Materials::File).unwrap_err();
        assert!(
            e.to_string().starts_with("m.obj:10: usemtl \"nope\""),
            "{e}"
        );
        let missing = TWO_MATERIALS.replace("mtllib m.mtl", "mtllib gone.mtl");
        let l = with_materials(&missing, LIBRARY, Materials::Auto).unwrap();
        assert!(
            l.warnings[0].starts_with("m.obj:1: mtllib \"gone.mtl\""),
            "{:?}",
            l.warnings
        );
        assert!(l.mesh.groups.is_empty());
        let e = with_materials(&missing, LIBRARY, Materials::File).unwrap_err();
        assert!(
            e.to_string().starts_with("m.obj:1: mtllib \"gone.mtl\""),
            "{e}"
        );
        // A bad library is an error in either mode.
        let e = with_materials(TWO_MATERIALS, "newmtl red\nKd 1 0\n", Materials::Auto).unwrap_err();
        assert!(e.to_string().starts_with("m.mtl:2: "), "{e}");
    }

    /// Objects, relative indices (in every stretch), materials, a missing normal or texture
    /// index, CRLF, a non-ASCII space, and a texture coordinate after the face that uses
    /// it: everything a cut could separate from what it depends on.
    const MIXED: &str = "mtllib m.mtl\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvn 0 0 1\n\
        vt 0 0\nf 1/1/1 2//1 3//1\ng side\r\nv 0 0 1 2\nf -1/-1/1 -2//1 -3/1/1 -4//1\n\
        usemtl red\nf 2 3 5\no next\nvn 0 1 0\nf 1//-1 4/1/-1 5 3//2\n\
        v\u{a0}1 1 1\nf -1//1 -2//1 -3//1\ng\ng\nusemtl blue\nf 1/2/1 2//1 -1/-1/1\n\
        vt 0.5 1 7\n";

    #[test]
    fn every_cut_of_a_file_reads_as_the_whole() {
        let path = Path::new("m.obj");
        let (whole, refs) = parse_cut(
            &mut MIXED.as_bytes(),
            path,
            Cuts {
                window: 1 << 20,
                split_at: 256 << 10,
            },
        )
        .unwrap();
        assert_eq!(whole.arities, [3, 4, 3, 4, 3, 3]);
        assert_eq!(refs.uses.iter().map(|u| u.2).collect::<Vec<_>>(), [2, 5]);
        // Windows smaller than a line widen; halves of every size wait for their base.
        for window in [1, 7, 20, 33, 64, 100, 1 << 10] {
            for split_at in [0, 10, 50, usize::MAX] {
                let cuts = Cuts { window, split_at };
                let (m, r) = parse_cut(&mut MIXED.as_bytes(), path, cuts).unwrap();
                assert_eq!(m.positions, whole.positions, "{cuts:?}");
                assert_eq!(m.normals, whole.normals, "{cuts:?}");
                assert_eq!(m.corners, whole.corners, "{cuts:?}");
                assert_eq!(m.arities, whole.arities, "{cuts:?}");
                assert_eq!(m.uvs, whole.uvs, "{cuts:?}");
                assert_eq!(m.corner_uvs, whole.corner_uvs, "{cuts:?}");
                assert_eq!(r, refs, "{cuts:?}");
            }
        }
        // An error is the same however the file was cut: a bad word, a relative index
        // before the first vertex (which a half read without its base finds late), and the
        // two on one line, the earlier one first.
        for (bad, says) in [
            ("f 2 3 x", "m.obj:13: face corner \"x\""),
            ("f 2 -99 5", "m.obj:13: face corner index -99 refers"),
            ("f -99 3 x", "m.obj:13: face corner index -99 refers"),
            ("f 2 -99/x 5", "m.obj:13: face corner \"-99/x\""),
            // Texture indices beyond the object's, found only when it ends.
            (
                "f 2 3/9 5",
                "m.obj:13: face corner texture index 9 refers to none of the 1",
            ),
            (
                "f 2/-7 3 5",
                "m.obj:13: face corner texture index -7 refers to none of the 1",
            ),
            ("f 2 3 -99/-7", "m.obj:13: face corner index -99 refers"),
        ] {
            let broken = MIXED.replace("f 2 3 5", bad);
            for window in [16, 64, 200, 1 << 20] {
                for split_at in [0, usize::MAX] {
                    let cuts = Cuts { window, split_at };
                    let e = parse_cut(&mut broken.as_bytes(), path, cuts).unwrap_err();
                    assert!(e.to_string().starts_with(says), "{bad} {cuts:?}: {e}");
                }
            }
        }
    }

    /// Gives at most `step` bytes a read, then fails once `fail_at` bytes are given.
    struct Trickle<'a> {
        bytes: &'a [u8],
        at: usize,
        step: usize,
        fail_at: usize,
    }

    impl Read for Trickle<'_> {
        fn read(&mut self, out: &mut [u8]) -> std::io::Result<usize> {
            if self.at >= self.fail_at {
                return Err(std::io::Error::other("the disk went away"));
            }
            let n = out
                .len()
                .min(self.step)
                .min(self.bytes.len() - self.at)
                .min(self.fail_at - self.at);
            out[..n].copy_from_slice(&self.bytes[self.at..self.at + n]);
            self.at += n;
            Ok(n)
        }
    }

    #[test]
    fn short_reads_and_a_failing_disk_read_as_a_file_should() {
        let path = Path::new("m.obj");
        let whole = parse(&mut MIXED.as_bytes(), path).unwrap();
        let marked = format!("\u{feff}{MIXED}");
        for text in [MIXED.to_string(), marked] {
            for step in [1, 2, 5, 64] {
                for window in [16, 64, 1 << 10] {
                    for split_at in [0, usize::MAX] {
                        let mut r = Trickle {
                            bytes: text.as_bytes(),
                            at: 0,
                            step,
                            fail_at: usize::MAX,
                        };
                        let (m, _) = parse_cut(&mut r, path, Cuts { window, split_at }).unwrap();
                        assert_eq!(m.corners, whole.corners, "{step} {window} {split_at}");
                        assert_eq!(m.positions, whole.positions, "{step} {window} {split_at}");
                        assert_eq!(m.uvs, whole.uvs, "{step} {window} {split_at}");
                        assert_eq!(m.corner_uvs, whole.corner_uvs, "{step} {window} {split_at}");
                    }
                }
            }
        }
        // The disk fails after the first window's worth: the read fails, naming the file,
        // unless that window already held a bad line, in either half, which is named first.
        let early = MIXED.replace("v 0 1 0", "v 0 x 0");
        let late = MIXED.replace("v 0 0 1 2", "v 0 x 1 2");
        assert!(early != MIXED && late != MIXED);
        for (text, says) in [
            (MIXED, "the disk went away"),
            (early.as_str(), "m.obj:5:"),
            (late.as_str(), "m.obj:10:"),
        ] {
            for split_at in [0, usize::MAX] {
                let mut r = Trickle {
                    bytes: text.as_bytes(),
                    at: 0,
                    step: 1 << 20,
                    fail_at: 120,
                };
                let cuts = Cuts {
                    window: 120,
                    split_at,
                };
                let e = parse_cut(&mut r, path, cuts).unwrap_err().to_string();
                assert!(e.contains("m.obj") && e.contains(says), "{split_at}: {e}");
            }
        }
    }

    #[test]
    fn a_byte_order_mark_hides_no_line() {
        let path = Path::new("m.obj");
        let plain = parse(&mut MIXED.as_bytes(), path).unwrap();
        let (_, refs) = parse_with_refs(&mut MIXED.as_bytes(), path).unwrap();
        let marked = format!("\u{feff}{MIXED}");
        for window in [1, 2, 3, 4, 64, 1 << 20] {
            let cuts = Cuts {
                window,
                split_at: 0,
            };
            let (m, r) = parse_cut(&mut marked.as_bytes(), path, cuts).unwrap();
            assert_eq!(m.positions, plain.positions, "{window}");
            assert_eq!(m.corners, plain.corners, "{window}");
            // The first line, `mtllib`, is still read.
            assert_eq!(r, refs, "{window}");
        }
        // Only at the start: elsewhere it is a word like any other.
        let inner = MIXED.replacen("v 0 0 0", "\u{feff}v 0 0 0", 1);
        let e = parse(&mut inner.as_bytes(), path).unwrap_err();
        assert!(e.to_string().contains("vertex"), "{e}");
    }

    #[test]
    fn objects_have_their_own_vertices_and_normals() {
        let (m, _) = parse_with_refs(&mut MIXED.as_bytes(), Path::new("m.obj")).unwrap();
        // Each object lists the vertices its faces use, in the order they first use them:
        // the first uses 1, 2, 3; `side` then uses 5 (weighted), 4, 3, 2.
        let p = |x: f64, y: f64, z: f64| DVec3::new(x, y, z);
        assert_eq!(
            m.positions[..7],
            [
                p(0., 0., 0.),
                p(1., 0., 0.),
                p(1., 1., 0.),
                p(0., 0., 0.5),
                p(0., 1., 0.),
                p(1., 1., 0.),
                p(1., 0., 0.)
            ]
        );
        assert_eq!(m.corners[..3], [[0, 0], [1, 0], [2, 0]]);
        // `side` has its own copy of normal 1; its face without normals takes the last.
        assert_eq!(m.corners[7..10], [[6, 1], [5, 1], [3, 1]]);
        // Four objects (the second `g` ends none): 15 vertices, 5 normals.
        assert_eq!((m.positions.len(), m.normals.len()), (15, 5));
        // Texture coordinates too: each object has its own copy of the first, and the
        // last object its own of the second, written after its face. Corners without a
        // texture index keep none.
        let t = |u: f64, v: f64| DVec2::new(u, v);
        assert_eq!(
            m.uvs,
            [t(0., 0.), t(0., 0.), t(0., 0.), t(0.5, 1.), t(0., 0.)]
        );
        let x = NO_UV;
        #[rustfmt::skip]
        assert_eq!(
            m.corner_uvs,
            [
                0, x, x, // first object
                1, x, 1, x, x, x, x, // `side`
                x, 2, x, x, x, x, x, // `next`
                3, x, 4, // the last
            ]
        );
    }

    #[test]
    fn texture_coordinates_follow_their_own_indices() {
        let quad = "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvt 0 0\nvt 1 0 0.5\nvt 1 1\n";
        let t = |u: f64, v: f64| DVec2::new(u, v);
        // A corner written `v` or `v//vn` has none, beside corners that have one.
        let m = parse_str(&format!(
            "{quad}vn 0 0 1\nf 1/1 2/2 3/3/1\nf 1/1/1 3/3 4//1\n"
        ))
        .unwrap();
        assert_eq!(m.uvs, [t(0., 0.), t(1., 0.), t(1., 1.)]);
        assert_eq!(m.corner_uvs, [0, 1, 2, 0, 2, NO_UV]);
        // Used out of order: the remap lists them as the faces first use them.
        let m = parse_str(&format!("{quad}f 1/3 2/1 3/3\n")).unwrap();
        assert_eq!(m.uvs, [t(1., 1.), t(0., 0.)]);
        assert_eq!(m.corner_uvs, [0, 1, 0]);
        // No corner with a texture index, or none with a `vt` line to refer to (whose
        // indices tobj ignores): both tables stay empty.
        for text in [
            format!("{quad}f 1 2 3\nf 1//1 2//1 3//1\nvn 0 0 1\n"),
            "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1/1 2/7 3/-9\n".to_string(),
            "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1/1 2/1 3/1\no b\nvt 0 0\nf 1 2 3\n".to_string(),
        ] {
            let m = parse_str(&text).unwrap();
            assert!(m.uvs.is_empty() && m.corner_uvs.is_empty(), "{text}");
        }
    }

    #[test]
    fn texture_indices_beyond_their_coordinates_name_the_line() {
        let tri = "vt 0 0\nv 0 0 0\nv 1 0 0\nv 0 1 0\n";
        for (faces, says) in [
            (
                "f 1/5 2/1 3/1\n",
                "m.obj:5: face corner texture index 5 refers to none of the 1",
            ),
            (
                "f 1/1 2/-3 3/1\n",
                "m.obj:5: face corner texture index -3 refers to none of the 1",
            ),
            // The largest is named, where it is first written.
            (
                "f 1/1 2/1 3/2\nf 1/3 2/1 3/3\nf 1/3 2 3\n",
                "m.obj:6: face corner texture index 3",
            ),
            // Checked against the object's end: a later `vt` does not count for an object
            // that ended before it.
            (
                "f 1/2 2/1 3/1\ng\nvt 1 1\n",
                "m.obj:5: face corner texture index 2",
            ),
        ] {
            let e = parse_str(&format!("{tri}{faces}")).unwrap_err().to_string();
            assert!(e.starts_with(says) && !e.contains('\n'), "{faces:?}: {e}");
        }
        let m = parse_str(&format!("{tri}f 1/2 2/1 3/1\nvt 1 1\n")).unwrap();
        assert_eq!(m.corner_uvs, [0, 1, 1]);
        let e = parse_str(&format!("{tri}vt 0 nan\nf 1/1 2/1 3/1\n")).unwrap_err();
        assert!(
            e.to_string()
                .starts_with("m.obj:5: texture coordinate 2 has a non-finite component"),
            "{e}"
        );
    }

    #[test]
    fn usemtl_counts_faces_however_their_lines_begin() {
        let obj = "v 0 0 0\nv 1 0 0\nv 0 1 0\n\u{b}f 1 2 3\n\u{a0}f 1 2 3\n  l 1 2 3\n\
            vn 0 0 1\nusemtl red\nf 1 2 3\n";
        let (mesh, refs) = parse_with_refs(&mut obj.as_bytes(), Path::new("m.obj")).unwrap();
        assert_eq!(mesh.arities.len(), 4);
        assert_eq!(refs.uses, [(8, "red".to_string(), 3)]);
    }

    #[test]
    fn bad_files_name_the_file() {
        for bad in [
            "v 0 0 0\n",
            "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 7\n",
            "v nan 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n",
            "v 0 0 0\nv 1 0 0\nf 1 2\n",
            "v 0 0 0\nv 2e15 0 0\nv 0 1 0\nf 1 2 3\n",
            "v 0 0 0\nv 1 0 0\nv 0 1 0\nvn inf 0 0\nf 1//1 2//1 3//1\n",
            "\u{0}\u{7f}garbage\nf x y z\n",
        ] {
            let e = parse_str(bad).unwrap_err().to_string();
            assert!(e.starts_with("m.obj:"), "{bad:?} -> {e}");
        }
    }
}
