//! Golden files for the training code (`train/pnvs_train`): its differentiable splat
//! (`splat.py`) and its downsampling of colour and depth (`data.py`), both held to the core.
//!
//! The core splats a few deterministic scenes — a room's layout depth with a box-shaped occluder
//! in front of the walls, random features, several translations, equal and different source and
//! target grids, both [`WeightDepth`] choices — and the inputs and outputs are stored as `.npy`
//! files in `train/tests/golden/`. The Python tests read them and require their splat to agree
//! within 1e-5; this test keeps the files true to the core (within 1e-6).
//!
//! Downsampling: a colour map and a depth map with occluder edges that cut through blocks and
//! missing readings, reduced by 2 and 4 with [`downsample_area`] and [`downsample_depth`]
//! (`downsample_*.npy`); Python's `block_mean` must agree within 1e-6 and `depth_median` exactly.
//!
//! Free floor: a soft step mask per column (some columns without floor, some with a partial
//! row, values outside `[0, 1]`), the rows and the free-floor depth over the L-shaped room
//! (`free_floor_*.npy`); Python's `free_floor_rows` and `free_floor_depth` must agree within
//! 1e-4 (they compute in `f32`, the core in `f64`).
//!
//! Regenerate them only on purpose: `PNVS_BLESS=1 cargo test -p pnvs-tests --test splat_golden`.

use std::path::{Path, PathBuf};

use pnvs_core::{
    CameraHeight, DVec2, DVec3, FeatureMap, FeatureMapRef, Room, SplatOptions, SplatOutput,
    WeightDepth, downsample_area, downsample_depth, free_floor, splat,
};

const CHANNELS: usize = 4;

struct Case {
    name: &'static str,
    source: (usize, usize),
    target: (usize, usize),
    translation: DVec3,
    weight_depth: WeightDepth,
}

/// Translations are exact in `f32`, so the stored `.npy` values are the ones the core used.
fn cases() -> Vec<Case> {
    let case = |name, source, target, t: [f64; 3], weight_depth| Case {
        name,
        source,
        target,
        translation: DVec3::from_array(t),
        weight_depth,
    };
    use WeightDepth::{Source, Target};
    vec![
        case("identity", (32, 64), (32, 64), [0.0; 3], Target),
        case("forward", (32, 64), (32, 64), [0.0, 0.625, 0.0], Target),
        case(
            "diagonal",
            (32, 64),
            (32, 64),
            [0.875, -0.6875, 0.1875],
            Target,
        ),
        case(
            "diagonal_source_depth",
            (32, 64),
            (32, 64),
            [0.875, -0.6875, 0.1875],
            Source,
        ),
        case(
            "upsampled",
            (64, 128),
            (32, 64),
            [-1.25, 0.375, -0.125],
            Target,
        ),
        case(
            "coarse_target",
            (32, 64),
            (16, 32),
            [0.3125, 1.125, 0.0],
            Target,
        ),
    ]
}

/// SplitMix64, so the inputs are the same on every machine.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> f32 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        ((z ^ (z >> 31)) >> 40) as f32 / (1u64 << 24) as f32
    }
}

/// Layout depth of an L-shaped room, with a box nearer than the walls over part of the view.
fn depth(h: usize, w: usize) -> Vec<f32> {
    let p = DVec2::new;
    let l = [
        p(-2.0, -1.5),
        p(3.0, -1.5),
        p(3.0, 1.0),
        p(1.0, 1.0),
        p(1.0, 3.5),
        p(-2.0, 3.5),
    ];
    let room = Room::new(&l, -1.5, 1.2).unwrap();
    let mut depth = FeatureMap::zeros(1, h, w).unwrap();
    room.layout_depth(depth.view_mut()).unwrap();
    let mut depth = depth.into_vec();
    for j in h * 9 / 16..h * 13 / 16 {
        for i in w * 5 / 16..w * 8 / 16 {
            depth[j * w + i] = depth[j * w + i].min(1.1);
        }
    }
    depth
}

fn golden_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../train/tests/golden")
}

/// A little-endian `f32` `.npy` file (format 1.0, C order).
fn write_npy(path: &Path, shape: &[usize], data: &[f32]) {
    let dims: Vec<String> = shape.iter().map(|d| format!("{d},")).collect();
    let mut header = format!(
        "{{'descr': '<f4', 'fortran_order': False, 'shape': ({}), }}",
        dims.join(" ")
    );
    while (10 + header.len() + 1) % 64 != 0 {
        header.push(' ');
    }
    header.push('\n');
    let mut bytes = b"\x93NUMPY\x01\x00".to_vec();
    bytes.extend_from_slice(&(header.len() as u16).to_le_bytes());
    bytes.extend_from_slice(header.as_bytes());
    for x in data {
        bytes.extend_from_slice(&x.to_le_bytes());
    }
    std::fs::write(path, bytes).unwrap();
}

/// The data of a `.npy` file written by [`write_npy`].
fn read_npy(path: &Path) -> Vec<f32> {
    let bytes = std::fs::read(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let header_len = usize::from(u16::from_le_bytes([bytes[8], bytes[9]]));
    bytes[10 + header_len..]
        .chunks_exact(4)
        .map(|b| f32::from_le_bytes([b[0], b[1], b[2], b[3]]))
        .collect()
}

/// Writes (when blessing) or checks one golden array.
fn golden(bless: bool, path: &Path, shape: &[usize], data: &[f32], tolerance: f32) {
    if bless {
        write_npy(path, shape, data);
        return;
    }
    let stored = read_npy(path);
    assert_eq!(stored.len(), data.len(), "{}", path.display());
    let worst = stored
        .iter()
        .zip(data)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0f32, f32::max);
    assert!(worst <= tolerance, "{}: differs by {worst}", path.display());
}

#[test]
fn golden_downsampling_matches_the_core() {
    let bless = pnvs_tests::bless();
    let dir = golden_dir();
    let (h, w) = (64, 128);
    let mut rng = Rng(77);
    let colour: Vec<f32> = (0..3 * h * w).map(|_| rng.next()).collect();
    // Depth: the room, a nearer box whose edges cut blocks of 2 and 4 unevenly, a far strip, and
    // missing readings (0), some whole blocks of them.
    let mut depth = self::depth(h, w);
    for j in 0..h {
        for i in 0..w {
            let d = &mut depth[j * w + i];
            if (37..50).contains(&j) && (41..63).contains(&i) {
                *d = 0.9 + 0.01 * (i % 5) as f32;
            }
            if (j * w + i) % 7 == 3 || (j < 4 && i < 4) {
                *d = 0.0;
            }
        }
    }
    let arrays = [("colour", 3, &colour), ("depth", 1, &depth)];
    for (what, channels, data) in arrays {
        let path = dir.join(format!("downsample_{what}_input.npy"));
        golden(bless, &path, &[channels, h, w], data, 0.0);
    }
    for f in [2, 4] {
        let (nh, nw) = (h / f, w / f);
        let (mut small, mut reduced) = (
            FeatureMap::zeros(3, nh, nw).unwrap(),
            FeatureMap::zeros(1, nh, nw).unwrap(),
        );
        let colour_map = FeatureMapRef::from_slice(&colour, 3, h, w).unwrap();
        downsample_area(colour_map, small.view_mut()).unwrap();
        let path = dir.join(format!("downsample_colour_x{f}.npy"));
        golden(bless, &path, &[3, nh, nw], small.as_slice(), 1e-6);
        let depth_map = FeatureMapRef::from_slice(&depth, 1, h, w).unwrap();
        downsample_depth(depth_map, reduced.view_mut()).unwrap();
        let path = dir.join(format!("downsample_depth_x{f}.npy"));
        golden(bless, &path, &[1, nh, nw], reduced.as_slice(), 0.0);
        // The median is a reading: every output is 0 or a value of its block.
        assert!(
            reduced
                .as_slice()
                .iter()
                .all(|d| *d == 0.0 || depth.contains(d))
        );
    }
}

#[test]
fn golden_free_floor_matches_the_core() {
    let bless = pnvs_tests::bless();
    let dir = golden_dir();
    let (h, w) = (32, 64);
    let mut rng = Rng(5);
    let mut mask = vec![0.0f32; h * w];
    for i in 0..w {
        // Free floor from the bottom up to a random row of the lower half, a soft edge row; every
        // eighth column sees no floor, one has values out of range.
        let top = h / 2 + (rng.next() * (h / 2) as f32) as usize;
        for j in top..h {
            mask[j * w + i] = if i % 8 == 5 { 0.0 } else { 1.0 };
        }
        if top > h / 2 {
            mask[(top - 1) * w + i] = rng.next();
        }
    }
    mask[(h - 1) * w + 3] = 1.5;
    mask[(h - 2) * w + 3] = -0.5;
    let mut rows = vec![0.0f32; w];
    free_floor::rows(
        FeatureMapRef::from_slice(&mask, 1, h, w).unwrap(),
        &mut rows,
    )
    .unwrap();
    let mut prior = FeatureMap::from_vec(depth(h, w), 1, h, w).unwrap();
    free_floor::depth(prior.view_mut(), &rows, CameraHeight::new(1.5).unwrap()).unwrap();
    golden(
        bless,
        &dir.join("free_floor_mask.npy"),
        &[1, h, w],
        &mask,
        0.0,
    );
    golden(
        bless,
        &dir.join("free_floor_room.npy"),
        &[1, h, w],
        &depth(h, w),
        0.0,
    );
    golden(bless, &dir.join("free_floor_rows.npy"), &[w], &rows, 1e-6);
    golden(
        bless,
        &dir.join("free_floor_depth.npy"),
        &[1, h, w],
        prior.as_slice(),
        1e-6,
    );
    // The prior is never farther than the room, and nearer somewhere.
    let room = depth(h, w);
    assert!(prior.as_slice().iter().zip(&room).all(|(p, r)| p <= r));
    assert!(prior.as_slice().iter().zip(&room).any(|(p, r)| p < r));
}

#[test]
fn golden_splats_match_the_core() {
    let bless = pnvs_tests::bless();
    let dir = golden_dir();
    let mut rng = Rng(2026);
    let mut manifest = Vec::new();
    for case in cases() {
        let (sh, sw) = case.source;
        let (th, tw) = case.target;
        let features: Vec<f32> = (0..CHANNELS * sh * sw)
            .map(|_| rng.next() * 2.0 - 1.0)
            .collect();
        let depth = depth(sh, sw);
        let mut out = FeatureMap::zeros(CHANNELS, th, tw).unwrap();
        let (mut weights, mut zbuf) = (vec![0.0; th * tw], vec![0.0; th * tw]);
        let options = SplatOptions {
            weight_depth: case.weight_depth,
            ..SplatOptions::default()
        };
        splat(
            FeatureMapRef::from_slice(&features, CHANNELS, sh, sw).unwrap(),
            &depth,
            case.translation,
            SplatOutput {
                features: out.view_mut(),
                weights: &mut weights,
                depth: &mut zbuf,
            },
            options,
        )
        .unwrap();
        let t = case.translation;
        let arrays: [(&str, Vec<usize>, Vec<f32>); 5] = [
            ("features", vec![CHANNELS, sh, sw], features),
            ("depth", vec![1, sh, sw], depth),
            (
                "translation",
                vec![3],
                vec![t.x as f32, t.y as f32, t.z as f32],
            ),
            ("splat", vec![CHANNELS, th, tw], out.into_vec()),
            ("weights", vec![1, th, tw], weights),
        ];
        for (what, shape, data) in &arrays {
            let path = dir.join(format!("{}_{what}.npy", case.name));
            golden(bless, &path, shape, data, 1e-6);
        }
        let source_depth = case.weight_depth == WeightDepth::Source;
        manifest.push(format!(
            "{} {} {} {}",
            case.name,
            th,
            tw,
            if source_depth { "source" } else { "target" }
        ));
    }
    let manifest = manifest.join("\n") + "\n";
    let path = dir.join("cases.txt");
    if bless {
        std::fs::write(&path, manifest).unwrap();
    } else {
        assert_eq!(std::fs::read_to_string(&path).unwrap(), manifest);
    }
}
