//! sheen's OBJ reader against tobj, which read sheen's OBJ geometry before it: on the
//! fuzzers' corpus, the project's OBJ files and generated files (objects, relative indices,
//! weights, colours, texture indices, missing normals, CRLF, non-ASCII spaces; some long
//! enough to be read on two threads) and mutations of both, both give the same mesh or both
//! refuse the file, the documented differences aside (`common/obj_reference.rs`).

#[path = "common/obj_reference.rs"]
mod obj_reference;

use obj_reference::agree;
use std::path::Path;

fn files_under(dir: &Path) -> Vec<std::path::PathBuf> {
    let mut out: Vec<_> = std::fs::read_dir(dir)
        .map(|d| d.flatten().map(|e| e.path()).collect())
        .unwrap_or_default();
    out.retain(|p| p.is_file());
    out.sort();
    out
}

#[test]
fn corpus_and_project_files_read_as_tobj_reads_them() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut files = files_under(&root.join("fuzz/corpus/obj"));
    files.extend(files_under(&root.join("fuzz/regressions/obj")));
    let corpus = files.len();
    assert!(corpus >= 100, "the OBJ corpus is missing");
    for dir in ["tests/data", "assets", "examples"] {
        files.extend(
            files_under(&root.join(dir))
                .into_iter()
                .filter(|p| p.extension().is_some_and(|e| e == "obj")),
        );
    }
    assert!(files.len() > corpus, "no project OBJ files found");
    let mut read = 0;
    for path in &files {
        let bytes = std::fs::read(path).unwrap();
        read += agree(&path.display().to_string(), &bytes) as usize;
    }
    // The corpus is made of near misses, but many of its files are meshes.
    assert!(read >= 50, "only {read} of {} files read", files.len());
}

/// A small deterministic generator (SplitMix64).
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }

    fn below(&mut self, n: u64) -> u64 {
        self.next() % n
    }

    fn coord(&mut self) -> String {
        match self.below(6) {
            0 => format!("{}", self.below(5) as i64 - 2),
            1 => format!("{:e}", (self.next() as f64 / u64::MAX as f64) * 1e3),
            _ => format!("{}", (self.next() as f64 / u64::MAX as f64) * 2.0 - 1.0),
        }
    }
}

/// An OBJ file of about `faces` faces that uses what files in the wild use.
fn generated(seed: u64, faces: usize) -> String {
    let mut r = Rng(seed);
    let mut out = String::new();
    let (mut v, mut vt, mut vn) = (0i64, 0i64, 0i64);
    let with_normals = r.below(3) != 0;
    let eol = if r.below(4) == 0 { "\r\n" } else { "\n" };
    let space = |r: &mut Rng| match r.below(40) {
        0 => "\t",
        1 => "  ",
        2 => "\u{a0}",
        3 => "\u{b}",
        _ => " ",
    };
    for _ in 0..faces {
        for _ in 0..r.below(3) {
            let s = space(&mut r);
            let mut line = format!("v{s}{} {} {}", r.coord(), r.coord(), r.coord());
            match r.below(12) {
                0 => line += &format!(" {}", 1 + r.below(3)),
                1 => line += " 0.5 0.25 1",
                _ => {}
            }
            out += &line;
            out += eol;
            v += 1;
            if with_normals || r.below(20) == 0 {
                out += &format!("vn {} {} {}{eol}", r.coord(), r.coord(), r.coord());
                vn += 1;
            }
            if r.below(4) == 0 {
                out += &format!("vt {} {}{eol}", r.coord(), r.coord());
                vt += 1;
            }
        }
        match r.below(30) {
            0 => out += &format!("g part{}{eol}", r.below(5)),
            1 => out += &format!("o thing{eol}"),
            2 => out += &format!("usemtl m{}{eol}", r.below(3)),
            3 => out += &format!("# a comment{eol}s 1{eol}{eol}"),
            _ => {}
        }
        if v < 3 {
            continue;
        }
        let n = 3 + r.below(4) * r.below(2);
        let mut line = String::from(if r.below(50) == 0 { "l" } else { "f" });
        for _ in 0..n {
            let pick = |r: &mut Rng, count: i64| {
                let i = 1 + r.below(count.min(50) as u64) as i64;
                // Mostly near the end, as exporters write them; sometimes relative.
                if r.below(5) == 0 {
                    (-i).to_string()
                } else {
                    (count + 1 - i).to_string()
                }
            };
            let p = pick(&mut r, v);
            let corner = match (vt > 0, vn > 0, r.below(10)) {
                (_, true, 0) => p,
                (true, true, 1..=3) => format!("{p}/{}/{}", pick(&mut r, vt), pick(&mut r, vn)),
                (_, true, _) => format!("{p}//{}", pick(&mut r, vn)),
                (true, false, 0..=4) => format!("{p}/{}", pick(&mut r, vt)),
                _ => p,
            };
            line += space(&mut r);
            line += &corner;
        }
        out += &line;
        out += eol;
    }
    out
}

/// Pieces an OBJ mutation splices in: the syntax where the two readers could part.
const SPLICES: &[&str] = &[
    " ",
    "\n",
    "\r\n",
    "\t",
    "\u{a0}",
    "\u{b}",
    "/",
    "//",
    "-",
    "+",
    "0",
    "1",
    "7",
    "-1",
    ".",
    "e",
    "e-3",
    "inf",
    "nan",
    "#",
    "v ",
    "vn ",
    "vt ",
    "f ",
    "l ",
    "o x\n",
    "g\n",
    "usemtl a\n",
    "mtllib m.mtl\n",
    "usemtl\n",
    "\u{e9}",
    "\u{0}",
    "\u{feff}",
    "99999999999999999999",
];

#[test]
fn mutated_files_read_as_tobj_reads_them() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    // The corpus's files are near misses, the generated ones meshes: half of each.
    let corpus: Vec<Vec<u8>> = files_under(&root.join("fuzz/corpus/obj"))
        .iter()
        .map(|p| std::fs::read(p).unwrap())
        .filter(|b| b.len() < 4096)
        .collect();
    let meshes: Vec<Vec<u8>> = (0..40)
        .map(|s| generated(5000 + s, 8).into_bytes())
        .collect();
    let mut r = Rng(7);
    let mut read = 0;
    // SHEEN_OBJ_MUTATIONS=N runs a longer campaign.
    let rounds = std::env::var("SHEEN_OBJ_MUTATIONS")
        .ok()
        .and_then(|n| n.parse().ok())
        .unwrap_or(20_000);
    for round in 0..rounds {
        let seeds = if round % 2 == 0 { &corpus } else { &meshes };
        let mut bytes = seeds[r.below(seeds.len() as u64) as usize].clone();
        for _ in 0..1 + r.below(3) {
            let at = r.below(bytes.len() as u64 + 1) as usize;
            let splice = SPLICES[r.below(SPLICES.len() as u64) as usize].as_bytes();
            match r.below(3) {
                0 if at < bytes.len() => {
                    let end = (at + 1 + r.below(4) as usize).min(bytes.len());
                    bytes.splice(at..end, splice.iter().copied());
                }
                1 if at < bytes.len() => {
                    let end = (at + 1 + r.below(8) as usize).min(bytes.len());
                    bytes.drain(at..end);
                }
                _ => {
                    bytes.splice(at..at, splice.iter().copied());
                }
            }
        }
        read += agree(&format!("mutation {round}"), &bytes) as usize;
    }
    // Most mutations break a file; enough of them must still be meshes to compare.
    assert!(
        read >= rounds / 20,
        "only {read} of {rounds} mutations read"
    );
}

#[test]
fn generated_files_read_as_tobj_reads_them() {
    let mut read = 0;
    for seed in 0..300 {
        let text = generated(seed, 1 + (seed as usize % 40));
        read += agree(&format!("seed {seed}"), text.as_bytes()) as usize;
    }
    assert!(read >= 250, "only {read} of 300 generated files read");
    // Long enough to be read as two halves at once (the second half's relative indices
    // wait for the first), and as several windows.
    for seed in [1000, 1001, 1002] {
        let text = generated(seed, 40_000);
        assert!(text.len() > 1 << 20, "{}", text.len());
        assert!(
            agree(&format!("seed {seed}"), text.as_bytes()),
            "seed {seed}"
        );
    }
}
