//! How fast a mesh file loads, against the floor of copying its bytes: reads the file into
//! memory and copies it (the floor), parses it as PLY or OBJ (the reader alone), and loads
//! it as a scene's mesh (parse, check and resolve into triangles), in f64 and in f32 (the
//! report's `load` in `sheen render`, where only the GPU reads the mesh).
//! Each figure is the best of five runs, with the file in the page cache.
//!
//! `cargo run --release --example load_speed MESH.ply`

use sheen::scene::{parse_obj, parse_ply, Object};
use sheen::Scene;
use std::path::Path;
use std::time::Instant;

fn best(mut f: impl FnMut() -> Result<(), sheen::Error>) -> Result<f64, sheen::Error> {
    let mut best = f64::MAX;
    for _ in 0..5 {
        let t = Instant::now();
        f()?;
        best = best.min(t.elapsed().as_secs_f64() * 1e3);
    }
    Ok(best)
}

fn main() -> Result<(), sheen::Error> {
    let Some(arg) = std::env::args().nth(1) else {
        eprintln!("usage: load_speed MESH.ply|MESH.obj");
        std::process::exit(2);
    };
    let path = Path::new(&arg);
    let io = |e| sheen::Error::io(path, e);
    let bytes = std::fs::read(path).map_err(io)?.len();
    let read_copy = best(|| {
        let data = std::fs::read(path).map_err(io)?;
        let copy = data.clone();
        std::hint::black_box(copy);
        Ok(())
    })?;
    let ply = arg.to_ascii_lowercase().ends_with(".ply");
    let mut triangles = 0;
    let parse = best(|| {
        let file = std::fs::File::open(path).map_err(io)?;
        let mesh = if ply {
            parse_ply(&mut std::io::BufReader::new(file), path)?
        } else {
            parse_obj(&mut std::io::BufReader::new(file), path)?
        };
        triangles = mesh.arities.iter().map(|&n| n as usize - 2).sum();
        std::hint::black_box(mesh);
        Ok(())
    })?;
    let scene = Scene {
        objects: vec![Object::new(arg.clone())],
        ..Scene::default()
    };
    let load = best(|| {
        std::hint::black_box(scene.load_meshes()?);
        Ok(())
    })?;
    // As `sheen render` loads for the GPU: positions and normals stored in f32.
    let drawn = best(|| {
        std::hint::black_box(scene.load_meshes_as::<glam::Vec3>()?);
        Ok(())
    })?;
    let mb = bytes as f64 / 1e6;
    println!("{arg}: {mb:.1} MB, {triangles} triangles");
    println!(
        "  read + copy the bytes: {read_copy:8.1} ms ({:.0} MB/s)",
        mb / read_copy * 1e3
    );
    println!(
        "  parse:                 {parse:8.1} ms ({:.0} MB/s)",
        mb / parse * 1e3
    );
    println!("  load (parse, resolve): {load:8.1} ms");
    println!("  the same, f32 meshes:  {drawn:8.1} ms");
    Ok(())
}
