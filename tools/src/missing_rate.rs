//! `pnvs missing-rate`: the fraction of target pixels no source pixel reaches after splatting with
//! the ground-truth depth, against the translation distance, with and without 2× upsampling.

use std::fmt::Write as _;
use std::path::Path;

use anyhow::{Context, Result};
use pnvs_core::{CameraHeight, Clearance, CornerOptions, Room};
use pnvs_synth::Rng;

use crate::dataset::random_direction;
use crate::samples;
use crate::warp::{WarpSettings, splat_view};

/// What to measure.
#[derive(Clone, Debug)]
pub struct MissingRateSpec<'a> {
    /// Dataset folder (sources with depth, layout and camera).
    pub dir: &'a Path,
    /// Split whose sources to use.
    pub split: &'a str,
    /// Translation distances, metres.
    pub distances: &'a [f64],
    /// Random directions per source and distance.
    pub directions: usize,
    /// At most this many sources.
    pub limit: Option<usize>,
    /// Downsampling factor of the panoramas.
    pub downsample: usize,
}

/// Mean missing rate at one distance.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MissingRate {
    /// Translation distance, metres.
    pub distance: f64,
    /// Mean fraction of target pixels without a splat, without upsampling.
    pub plain: f64,
    /// The same with the source 2× nearest-upsampled before splatting.
    pub upsampled: f64,
    /// Moves measured.
    pub count: usize,
}

/// Clearance of a move from the walls, metres (as the dataset's cameras).
const CLEARANCE: f64 = 0.3;

/// Measures the missing rate: per source, `directions` random moves per distance whose end
/// point keeps `CLEARANCE` from the true room's walls (`Room::is_clear`; [`random_direction`], the
/// dataset's).
///
/// # Errors
/// When the split or a sample cannot be read, or its layout is not a room.
pub fn measure(spec: &MissingRateSpec<'_>) -> Result<Vec<MissingRate>> {
    let entries = samples::entries(spec.dir, spec.split, samples::Per::Source, spec.limit)?;
    let mut rates: Vec<MissingRate> = spec
        .distances
        .iter()
        .map(|&distance| MissingRate {
            distance,
            plain: 0.0,
            upsampled: 0.0,
            count: 0,
        })
        .collect();
    let margins = Clearance::new(CLEARANCE, 0.0, 0.0)?;
    let bar = crate::progress::bar(entries.len(), "sources", "missing rate");
    for (n, entry) in entries.iter().enumerate() {
        let source = entry.source();
        let mut sample = samples::read_sample(spec.dir, &source, entry.index)?;
        sample.downsample(spec.downsample)?;
        let room = Room::from_corners(
            sample.source.grid()?,
            &sample.source_layout,
            CameraHeight::new(sample.camera_height())?,
            CornerOptions::default(),
        )
        .with_context(|| format!("{source}: layout"))?;
        let mut rng = Rng::stream(n as u64, 17);
        for rate in &mut rates {
            let mut found = 0;
            for _ in 0..200 {
                if found == spec.directions {
                    break;
                }
                let t = random_direction(&mut rng) * rate.distance;
                if !room.is_clear(t, margins) {
                    continue;
                }
                found += 1;
                for upsample in [false, true] {
                    let settings = WarpSettings {
                        upsample,
                        ..WarpSettings::default()
                    };
                    let out = splat_view(&sample.source, &sample.source_depth, t, &settings)?;
                    let holes = out.holes.iter().filter(|&&h| h).count() as f64;
                    let fraction = holes / out.holes.len() as f64;
                    if upsample {
                        rate.upsampled += fraction;
                    } else {
                        rate.plain += fraction;
                    }
                }
                rate.count += 1;
            }
        }
        bar.inc(1);
    }
    bar.finish_and_clear();
    for rate in &mut rates {
        let c = rate.count.max(1) as f64;
        rate.plain /= c;
        rate.upsampled /= c;
    }
    Ok(rates)
}

/// The Markdown table of the rates.
#[must_use]
pub fn table(rates: &[MissingRate]) -> String {
    let mut out = String::from(
        "| distance (m) | missing, no upsampling | missing, 2× upsampling | views |\n|---|---|---|---|\n",
    );
    for r in rates {
        let _ = writeln!(
            out,
            "| {:.2} | {:.2}% | {:.2}% | {} |",
            r.distance,
            100.0 * r.plain,
            100.0 * r.upsampled,
            r.count
        );
    }
    out
}

/// The CSV of the rates: `distance_m,upsampling,missing_rate,count`.
#[must_use]
pub fn csv(rates: &[MissingRate]) -> String {
    let mut out = String::from("distance_m,upsampling,missing_rate,count\n");
    for r in rates {
        for (name, rate) in [("none", r.plain), ("2x", r.upsampled)] {
            let _ = writeln!(out, "{},{name},{rate:.6},{}", r.distance, r.count);
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn table_and_csv_carry_every_rate() {
        let rates = [MissingRate {
            distance: 0.5,
            plain: 0.0851,
            upsampled: 0.0342,
            count: 150,
        }];
        assert!(table(&rates).contains("| 0.50 | 8.51% | 3.42% | 150 |"));
        assert_eq!(
            csv(&rates),
            "distance_m,upsampling,missing_rate,count\n0.5,none,0.085100,150\n0.5,2x,0.034200,150\n"
        );
    }
}
