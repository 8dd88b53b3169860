//! Import + layer time for a 4096 x 4096 f32 GeoTIFF (the goal: under 1 s).
//!
//! Run: `cargo bench --bench terrain_io -- --quick`
//!
//! The GeoTIFF is generated in the setup (fractal ground, uncompressed strips,
//! north-up with ModelPixelScale + ModelTiepoint), so the bench needs no files.
//! Also timed: the decode alone, the layers alone, and the 4096^2 fractal.

use criterion::{BatchSize, Criterion, criterion_group, criterion_main};
use rover_planner::terrain::io::{ImportOptions, geotiff};
use rover_planner::terrain::{GeneratorSpec, Layers, Terrain};
use std::hint::black_box;
use std::io::Cursor;
use std::time::Duration;
use tiff::encoder::{TiffEncoder, colortype};
use tiff::tags::Tag;

const N: usize = 4096;

fn fractal() -> GeneratorSpec {
    GeneratorSpec::from_value(serde_json::json!({
        "generator": "fractal", "rows": N, "cols": N, "cell_size": 0.5, "seed": 1
    }))
    .expect("a valid generator")
}

fn geotiff_4096() -> Vec<u8> {
    let grid = fractal().generate(N * N).expect("the fractal generates");
    // North row first, as GeoTIFFs are.
    let mut data = Vec::with_capacity(N * N);
    for r in (0..N).rev() {
        data.extend(grid.heights()[r * N..(r + 1) * N].iter().map(|&z| z as f32));
    }
    let mut buf = Vec::new();
    {
        let mut enc = TiffEncoder::new(Cursor::new(&mut buf)).expect("an encoder");
        let mut img = enc
            .new_image::<colortype::Gray32Float>(N as u32, N as u32)
            .expect("an image");
        img.encoder()
            .write_tag(Tag::ModelPixelScaleTag, &[0.5f64, 0.5, 0.0][..])
            .expect("a tag");
        img.encoder()
            .write_tag(
                Tag::ModelTiepointTag,
                &[0.0f64, 0.0, 0.0, 1000.0, 3000.0, 0.0][..],
            )
            .expect("a tag");
        img.write_data(&data).expect("the data");
    }
    buf
}

fn bench(c: &mut Criterion) {
    let bytes = geotiff_4096();
    let opts = ImportOptions::default();
    let mut g = c.benchmark_group("terrain_io_4096");
    g.sample_size(10)
        .warm_up_time(Duration::from_secs(1))
        .measurement_time(Duration::from_secs(10));
    // One output at a time, dropped outside the timed region: freeing ~1.3 GB is
    // not part of importing (with `iter` its munmap and TLB shootdowns would be
    // timed), and `iter_with_large_drop` would keep a batch of outputs alive, several
    // GB, whose memory pressure slows the very allocations being timed.
    let once = BatchSize::PerIteration;
    g.bench_function("geotiff_import", |b| {
        b.iter_batched(
            || (),
            |()| geotiff::read(black_box(&bytes), &opts, N * N).expect("imports"),
            once,
        )
    });
    let grid = geotiff::read(&bytes, &opts, N * N).expect("imports");
    g.bench_function("layers", |b| {
        b.iter_batched(|| (), |()| Layers::compute(black_box(&grid)), once)
    });
    // What a stored upload costs before it is usable: decode, content id, layers.
    g.bench_function("geotiff_import_and_layers", |b| {
        b.iter_batched(
            || (),
            |()| {
                let grid = geotiff::read(black_box(&bytes), &opts, N * N).expect("imports");
                Terrain::new(grid)
            },
            once,
        )
    });
    // The generator other benchmarks build their terrain with.
    let spec = fractal();
    g.bench_function("fractal_generate", |b| {
        b.iter_batched(
            || (),
            |()| spec.generate(black_box(N * N)).expect("generates"),
            once,
        )
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
