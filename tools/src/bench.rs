//! `pnvs bench`: the hot paths' figures on this machine, and their inputs and outputs written as
//! NumPy files so `scripts/bench.py` can run reference implementations (PyTorch, NumPy,
//! onnxruntime) on the same data in the same run and check that the outputs agree.
//!
//! - **memory**: a plain copy of 256 MiB, one and two threads: the bandwidth the splat is held
//!   against;
//! - **splat**: a 512×1024 source with the layout depth of an L-shaped room, `C` = 1, 3 and 64
//!   features (at one channel the time is nearly all the points' geometry), into a 256×512
//!   target moved by (0.6, 0.8, 0) m: [`pnvs_core::splat()`] and [`pnvs_core::parallel::splat`]
//!   on one and two threads;
//! - **maps**: the boundary and corner maps of the moved room at 256×512;
//! - **networks**: each shipped network run alone by tract on the real bedroom's tensors.
//!
//! Every figure is the median of `runs` timed runs after one untimed run.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{Context, Result};
use pnvs_core::{
    CameraHeight, DVec2, DVec3, FeatureMap, Room, Sigma, SplatOptions, SplatOutput, parallel,
};
use pnvs_pipeline::{Models, Network, RoomTrust};
use serde_json::json;

/// Source height of the splat (the width is twice it).
pub const SPLAT_SOURCE: usize = 512;
/// Target height of the splat and of the maps.
pub const SPLAT_TARGET: usize = 256;
/// The camera translation of the splat and the maps, metres.
pub const TRANSLATION: [f64; 3] = [0.6, 0.8, 0.0];
/// Floor plan of the bench room, metres (camera at the origin).
pub const ROOM: [[f64; 2]; 6] = [
    [-2.0, -1.5],
    [3.0, -1.5],
    [3.0, 0.5],
    [1.0, 0.5],
    [1.0, 2.5],
    [-2.0, 2.5],
];
/// Floor and ceiling of the bench room, metres relative to the camera.
pub const FLOOR_CEILING: [f64; 2] = [-1.6, 1.2];

/// What to measure.
#[derive(Debug)]
pub struct BenchSpec<'a> {
    /// Folder for the inputs, outputs and `pnvs.json`.
    pub out: PathBuf,
    /// Timed runs per figure.
    pub runs: usize,
    /// The networks.
    pub models: &'a Models,
    /// The panorama whose tensors the networks run on.
    pub panorama: PathBuf,
}

/// The features of the splat: `((k · 2654435761) mod 1000) / 1000` over the `C × H × W` values,
/// the same in `scripts/bench.py`.
#[must_use]
pub fn features(channels: usize, height: usize) -> FeatureMap {
    let n = channels * height * 2 * height;
    let data = (0..n as u64)
        .map(|k| ((k * 2_654_435_761) % 1000) as f32 / 1000.0)
        .collect();
    FeatureMap::from_vec(data, channels, height, 2 * height).expect("a 2:1 size")
}

fn room() -> Result<Room> {
    let poly = ROOM.map(|[x, y]| DVec2::new(x, y));
    Ok(Room::new(&poly, FLOOR_CEILING[0], FLOOR_CEILING[1])?)
}

/// Median seconds of `runs` calls of `f` after one untimed call.
fn time(runs: usize, mut f: impl FnMut() -> Result<()>) -> Result<f64> {
    f()?;
    let mut seconds = Vec::with_capacity(runs);
    for _ in 0..runs.max(1) {
        let started = Instant::now();
        f()?;
        seconds.push(started.elapsed().as_secs_f64());
    }
    seconds.sort_by(f64::total_cmp);
    Ok(seconds[seconds.len() / 2])
}

fn pool(threads: usize) -> Result<rayon::ThreadPool> {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .context("cannot start the threads")
}

/// Writes `data` as a little-endian `float32` NumPy array of `shape`.
///
/// # Errors
/// When the file cannot be written.
pub fn save_npy(path: &Path, shape: &[usize], data: &[f32]) -> Result<()> {
    let dims: Vec<String> = shape.iter().map(ToString::to_string).collect();
    let tuple = if dims.len() == 1 {
        format!("({},)", dims[0])
    } else {
        format!("({})", dims.join(", "))
    };
    let mut header = format!("{{'descr': '<f4', 'fortran_order': False, 'shape': {tuple}, }}");
    // Magic (6) + version (2) + length (2) + header + '\n', padded to a multiple of 64.
    while (10 + header.len() + 1) % 64 != 0 {
        header.push(' ');
    }
    header.push('\n');
    let mut bytes = Vec::with_capacity(10 + header.len() + 4 * data.len());
    bytes.extend_from_slice(b"\x93NUMPY\x01\x00");
    bytes.extend_from_slice(&u16::try_from(header.len())?.to_le_bytes());
    bytes.extend_from_slice(header.as_bytes());
    for x in data {
        bytes.extend_from_slice(&x.to_le_bytes());
    }
    std::fs::write(path, bytes).with_context(|| format!("cannot write {}", path.display()))
}

/// Copy bandwidth, bytes per second (read + write), on `threads` threads.
fn bandwidth(runs: usize, threads: usize) -> Result<f64> {
    use rayon::prelude::*;
    let n = 64 << 20; // 64 Mi f32 = 256 MiB
    let src = vec![1.0f32; n];
    let mut dst = vec![0.0f32; n];
    let pool = pool(threads)?;
    let chunk = n / threads;
    let s = time(runs, || {
        pool.install(|| {
            dst.par_chunks_mut(chunk)
                .zip(src.par_chunks(chunk))
                .for_each(|(d, s)| d.copy_from_slice(s));
        });
        std::hint::black_box(&dst);
        Ok(())
    })?;
    Ok(2.0 * 4.0 * n as f64 / s)
}

/// Runs the benchmarks, writes `pnvs.json` and the arrays into `spec.out`, and returns the
/// figures as a Markdown table.
///
/// # Errors
/// When the networks or the panorama fail, or the output cannot be written.
pub fn run(spec: &BenchSpec<'_>) -> Result<String> {
    std::fs::create_dir_all(&spec.out)
        .with_context(|| format!("cannot create {}", spec.out.display()))?;
    let runs = spec.runs;
    let mut table = String::from("| benchmark | pnvs |\n|---|---|\n");
    let mut figures = serde_json::Map::new();

    let bw1 = bandwidth(runs, 1)?;
    let bw2 = bandwidth(runs, 2)?;
    writeln!(
        table,
        "| copy bandwidth, 1 / 2 threads | {:.1} / {:.1} GB/s |",
        bw1 / 1e9,
        bw2 / 1e9
    )?;
    figures.insert("bandwidth".into(), json!({"1": bw1, "2": bw2}));

    // The splat.
    let room = room()?;
    let (sh, th) = (SPLAT_SOURCE, SPLAT_TARGET);
    let mut depth = FeatureMap::zeros(1, sh, 2 * sh)?;
    room.layout_depth(depth.view_mut())?;
    save_npy(
        &spec.out.join("splat_depth.npy"),
        &[sh, 2 * sh],
        depth.as_slice(),
    )?;
    let t = DVec3::from_array(TRANSLATION);
    let mut splat_figures = serde_json::Map::new();
    for channels in [1, 3, 64] {
        let source = features(channels, sh);
        let mut out = FeatureMap::zeros(channels, th, 2 * th)?;
        let (mut weights, mut zbuf) = (vec![0.0; 2 * th * th], vec![0.0; 2 * th * th]);
        let mut go = |threads: Option<&rayon::ThreadPool>| -> Result<()> {
            let o = SplatOutput {
                features: out.view_mut(),
                weights: &mut weights,
                depth: &mut zbuf,
            };
            let options = SplatOptions::default();
            match threads {
                Some(p) => {
                    p.install(|| parallel::splat(source.view(), depth.as_slice(), t, o, options))
                }
                None => pnvs_core::splat(source.view(), depth.as_slice(), t, o, options),
            }?;
            Ok(())
        };
        let sequential = time(runs, || go(None))?;
        let (p1, p2) = (pool(1)?, pool(2)?);
        let one = time(runs, || go(Some(&p1)))?;
        let two = time(runs, || go(Some(&p2)))?;
        save_npy(
            &spec.out.join(format!("splat_c{channels}.npy")),
            &[channels, th, 2 * th],
            out.as_slice(),
        )?;
        save_npy(
            &spec.out.join(format!("splat_c{channels}_weights.npy")),
            &[th, 2 * th],
            &weights,
        )?;
        // The least traffic: source features and depth read once, target features and weights
        // read and written once.
        let bytes = 4.0 * ((channels + 1) * sh * 2 * sh + 2 * (channels + 1) * th * 2 * th) as f64;
        writeln!(
            table,
            "| splat C = {channels}, 1 thread (parallel::splat on 1 / 2 threads) | {:.2} ms ({:.2} / {:.2} ms; {:.2} GB/s on 2) |",
            1e3 * sequential,
            1e3 * one,
            1e3 * two,
            bytes / two / 1e9
        )?;
        splat_figures.insert(
            channels.to_string(),
            json!({"sequential": sequential, "1": one, "2": two, "bytes": bytes}),
        );
    }
    figures.insert("splat".into(), splat_figures.into());

    // The layout maps of the moved room.
    let moved = room.moved(t)?;
    let mut boundary = FeatureMap::zeros(3, th, 2 * th)?;
    let mut corner = FeatureMap::zeros(1, th, 2 * th)?;
    let sigma = Sigma::default();
    let sequential = time(runs, || {
        pnvs_core::draw_boundaries(&moved, boundary.view_mut(), sigma)?;
        pnvs_core::draw_corners(&moved, corner.view_mut(), sigma)?;
        Ok(())
    })?;
    let p2 = pool(2)?;
    let two = time(runs, || {
        p2.install(|| {
            parallel::draw_layout_maps(&moved, boundary.view_mut(), corner.view_mut(), sigma)
        })?;
        Ok(())
    })?;
    save_npy(
        &spec.out.join("maps_boundary.npy"),
        &[3, th, 2 * th],
        boundary.as_slice(),
    )?;
    save_npy(
        &spec.out.join("maps_corner.npy"),
        &[th, 2 * th],
        corner.as_slice(),
    )?;
    writeln!(
        table,
        "| layout maps B + C at {}×{th}, 1 / 2 threads | {:.2} / {:.2} ms |",
        2 * th,
        1e3 * sequential,
        1e3 * two
    )?;
    figures.insert("maps".into(), json!({"1": sequential, "2": two}));

    // The networks, on the real panorama's tensors.
    let models = spec.models;
    let full = crate::image_io::read_panorama(&spec.panorama)?;
    let (encoded, fitted) = models.encode_and_fit(&full, CameraHeight::new(1.6)?)?;
    let fitted = fitted.ok();
    let image = &encoded.image;
    let priors = models.depth_priors(
        &encoded,
        fitted.as_ref().map(|f| &f.room),
        RoomTrust::Estimated,
    )?;
    let depth_inputs: Vec<&FeatureMap> = std::iter::once(image).chain(&priors).collect();
    let upsampled = models.upsample_input(&encoded.features)?;
    let inputs: [(Network, Vec<&FeatureMap>); 4] = [
        (Network::Encoder, vec![&image]),
        (Network::Depth, depth_inputs),
        (Network::Upsample, vec![&upsampled]),
        (
            Network::Synth,
            vec![&encoded.features, &encoded.boundary, &encoded.corner],
        ),
    ];
    let mut networks = serde_json::Map::new();
    for (network, maps) in inputs {
        let name = network.name();
        let views: Vec<_> = maps.iter().map(|m| m.view()).collect();
        let mut outputs = Vec::new();
        let s = time(runs, || {
            outputs = models.run_network(network, &views)?;
            Ok(())
        })?;
        let inputs = maps.iter().copied().map(|m| ("in", m));
        let outs = outputs.iter().map(|m| ("out", m));
        for (k, (side, m)) in inputs.enumerate().chain(outs.enumerate()) {
            save_npy(
                &spec.out.join(format!("{name}_{side}{k}.npy")),
                &[1, m.channels(), m.height(), m.width()],
                m.as_slice(),
            )?;
        }
        writeln!(
            table,
            "| {name}.onnx (tract, 1 thread) | {:.1} ms |",
            1e3 * s
        )?;
        networks.insert(
            name.into(),
            json!({"seconds": s, "inputs": maps.len(), "outputs": outputs.len()}),
        );
    }
    figures.insert("networks".into(), networks.into());
    figures.insert("runs".into(), runs.into());
    crate::files::save_text(
        &spec.out.join("pnvs.json"),
        &serde_json::to_string_pretty(&serde_json::Value::Object(figures))?,
    )?;
    Ok(table)
}
