//! The threaded splat and layout maps give the single-threaded results bit for bit.
#![cfg(feature = "rayon")]

use pnvs_core::splat::{SUPERSAMPLE_SPACING, splat_supersampled};
use pnvs_core::{
    DVec2, DVec3, FeatureMap, Room, Sigma, SplatOptions, SplatOutput, SplatStats, WeightDepth,
    ZBuffer, draw_boundaries, draw_corners, parallel, splat,
};

type Splatted = (SplatStats, Vec<f32>, Vec<f32>, Vec<f32>);

fn pool(threads: usize) -> rayon::ThreadPool {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap()
}

fn room() -> Room {
    let poly = [
        DVec2::new(-2.0, -1.5),
        DVec2::new(3.0, -1.5),
        DVec2::new(3.0, 0.5),
        DVec2::new(1.0, 0.5),
        DVec2::new(1.0, 2.5),
        DVec2::new(-2.0, 2.5),
    ];
    Room::new(&poly, -1.6, 1.2).unwrap()
}

/// A source of `channels` × `h` × 2h with the room's layout depth (plus furniture-like steps), a
/// few bad depths and a few bad features.
fn source(channels: usize, h: usize) -> (FeatureMap, Vec<f32>) {
    let mut depth = FeatureMap::zeros(1, h, 2 * h).unwrap();
    room().layout_depth(depth.view_mut()).unwrap();
    let mut depth = depth.into_vec();
    for (k, d) in depth.iter_mut().enumerate() {
        if k % 97 == 0 {
            *d *= 0.6;
        }
        if k % 1009 == 0 {
            *d = f32::NAN;
        }
    }
    let n = h * 2 * h;
    let mut data: Vec<f32> = (0..channels * n)
        .map(|k| ((k * 2_654_435_761) % 1000) as f32 / 1000.0 - 0.3)
        .collect();
    data[7] = f32::INFINITY;
    (
        FeatureMap::from_vec(data, channels, h, 2 * h).unwrap(),
        depth,
    )
}

/// The splat (supersampled with a `spacing`) on the calling thread or a pool of `threaded`.
fn run(
    threaded: Option<usize>,
    src: &FeatureMap,
    depth: &[f32],
    t: DVec3,
    th: usize,
    options: SplatOptions,
    spacing: Option<f32>,
) -> Splatted {
    let mut out = FeatureMap::zeros(src.channels(), th, 2 * th).unwrap();
    let (mut weights, mut zbuf) = (vec![0.0; 2 * th * th], vec![0.0; 2 * th * th]);
    let o = SplatOutput {
        features: out.view_mut(),
        weights: &mut weights,
        depth: &mut zbuf,
    };
    let source = src.view();
    let stats = match (threaded, spacing) {
        (Some(n), None) => pool(n).install(|| parallel::splat(source, depth, t, o, options)),
        (None, None) => splat(source, depth, t, o, options),
        (Some(n), Some(s)) => {
            pool(n).install(|| parallel::splat_supersampled(source, depth, t, o, options, s))
        }
        (None, Some(s)) => splat_supersampled(source, depth, t, o, options, s),
    }
    .unwrap();
    (stats, out.into_vec(), weights, zbuf)
}

fn bits(x: &[f32]) -> Vec<u32> {
    x.iter().map(|v| v.to_bits()).collect()
}

#[test]
fn the_threaded_splat_matches_the_single_threaded_one_bit_for_bit() {
    // 640×1280: two column blocks of tiles (1024 + 256), 640 rows: 1280 tiles, 20 blocks of 64.
    let (src, depth) = source(5, 640);
    let options = [
        SplatOptions::default(),
        SplatOptions {
            zbuffer: ZBuffer::Softmax { temperature: 0.05 },
            ..SplatOptions::default()
        },
        SplatOptions {
            zbuffer: ZBuffer::Hard,
            weight_depth: WeightDepth::Source,
            ..SplatOptions::default()
        },
    ];
    // Supersampled: 640 rows in 320 pairs, 10 column blocks of 128.
    for (options, spacing) in options
        .into_iter()
        .flat_map(|o| [(o, None), (o, Some(SUPERSAMPLE_SPACING)), (o, Some(0.5))])
    {
        for (t, th) in [
            (DVec3::new(0.6, 0.8, 0.0), 256),
            (DVec3::new(-0.3, 0.2, 0.4), 320),
        ] {
            let reference = run(None, &src, &depth, t, th, options, spacing);
            assert!(reference.0.bad_depth > 0 && reference.0.bad_feature > 0);
            for threads in [1, 2, 3] {
                let threaded = run(Some(threads), &src, &depth, t, th, options, spacing);
                let case = format!("{options:?} {spacing:?} {threads} threads");
                assert_eq!(threaded.0, reference.0, "{case}");
                for (a, b) in [
                    (&threaded.1, &reference.1),
                    (&threaded.2, &reference.2),
                    (&threaded.3, &reference.3),
                ] {
                    assert_eq!(bits(a), bits(b), "{case}");
                }
            }
        }
    }
}

#[test]
fn each_channel_and_the_weights_come_out_as_splatted_alone_for_any_channel_count() {
    // Channels go in groups of 8 (4 for up to 4) and `Σ w` in a spare lane or on its own: none of
    // that may change a value. 1, 3: Σ w rides with the channels; 4, 8, 12: alone; 5, 9, 17: it
    // rides in the last group.
    let t = DVec3::new(0.6, 0.8, 0.0);
    let (single, depth) = source(1, 96);
    for spacing in [None, Some(SUPERSAMPLE_SPACING)] {
        channels_alone(&single, &depth, t, spacing);
    }
}

fn channels_alone(single: &FeatureMap, depth: &[f32], t: DVec3, spacing: Option<f32>) {
    let options = SplatOptions::default();
    let run = |threads, src: &FeatureMap| run(threads, src, depth, t, 48, options, spacing);
    let alone = run(None, single);
    for channels in [1, 3, 4, 5, 8, 9, 12, 17] {
        let (src, _) = source(channels, 96);
        let plane = src.plane_len();
        for threads in [None, Some(2)] {
            let (stats, features, weights, zbuf) = run(threads, &src);
            assert_eq!(bits(&weights), bits(&alone.2), "{channels} channels");
            assert_eq!(bits(&zbuf), bits(&alone.3), "{channels} channels");
            assert_eq!(stats, alone.0, "{channels} channels");
            for c in 0..channels {
                // Channel 0's bad value drops its pixel from every channel.
                let mut data = src.as_slice()[c * plane..][..plane].to_vec();
                data[7] = f32::INFINITY;
                let one = FeatureMap::from_vec(data, 1, 96, 192).unwrap();
                let (_, want, _, _) = run(None, &one);
                let target_plane = want.len();
                assert_eq!(
                    bits(&features[c * target_plane..][..target_plane]),
                    bits(&want),
                    "channel {c} of {channels}"
                );
            }
        }
    }
}

#[test]
fn the_threaded_splat_reports_the_same_errors() {
    let (src, depth) = source(3, 32);
    let mut out = FeatureMap::zeros(3, 16, 32).unwrap();
    let (mut weights, mut zbuf) = (vec![0.0; 512], vec![0.0; 511]);
    let o = SplatOutput {
        features: out.view_mut(),
        weights: &mut weights,
        depth: &mut zbuf,
    };
    let threaded = parallel::splat(src.view(), &depth, DVec3::X, o, SplatOptions::default());
    let o = SplatOutput {
        features: out.view_mut(),
        weights: &mut weights,
        depth: &mut zbuf,
    };
    assert_eq!(
        threaded,
        splat(src.view(), &depth, DVec3::X, o, SplatOptions::default())
    );
    assert!(threaded.is_err());
}

#[test]
fn the_threaded_layout_maps_match_bit_for_bit() {
    let moved = room().moved(DVec3::new(0.4, -0.3, 0.1)).unwrap();
    for h in [64, 256] {
        let mut b = FeatureMap::zeros(3, h, 2 * h).unwrap();
        let mut c = FeatureMap::zeros(1, h, 2 * h).unwrap();
        draw_boundaries(&moved, b.view_mut(), Sigma::default()).unwrap();
        draw_corners(&moved, c.view_mut(), Sigma::default()).unwrap();
        let mut pb = FeatureMap::zeros(3, h, 2 * h).unwrap();
        let mut pc = FeatureMap::zeros(1, h, 2 * h).unwrap();
        pool(2)
            .install(|| {
                parallel::draw_layout_maps(&moved, pb.view_mut(), pc.view_mut(), Sigma::default())
            })
            .unwrap();
        assert_eq!(bits(b.as_slice()), bits(pb.as_slice()));
        assert_eq!(bits(c.as_slice()), bits(pc.as_slice()));
        assert!(b.as_slice().iter().any(|&x| x > 0.9));
    }
}
