//! `pnvs upright` (straighten a tilted panorama) and `pnvs eval-upright` (how well the tilt is
//! found on panoramas tilted by known rotations).

use std::path::PathBuf;
use std::time::Instant;

use anyhow::{Context, Result, ensure};
use pnvs_core::upright::Tilt;
use pnvs_tools::{image_io, upright};

#[derive(clap::Args)]
pub struct UprightArgs {
    /// Panorama (PNG, JPEG, WebP, Radiance HDR or OpenEXR; 2:1 equirectangular).
    #[arg(long)]
    pub image: PathBuf,
    /// The straightened panorama (by its extension: PNG, JPEG, WebP, or `.hdr`/`.exr` for an
    /// HDR panorama, whose radiance is turned).
    #[arg(short, long)]
    pub out: PathBuf,
    /// Use this pitch (degrees, the image centre's angle above the horizon) instead of the
    /// estimate; needs --roll.
    #[arg(long, requires = "roll", allow_hyphen_values = true)]
    pub pitch: Option<f64>,
    /// Use this roll (degrees; positive turns the horizon counter-clockwise in the image);
    /// needs --pitch.
    #[arg(long, requires = "pitch", allow_hyphen_values = true)]
    pub roll: Option<f64>,
}

/// Runs `pnvs upright`: prints the tilt found and the rotation applied.
///
/// # Errors
/// A file that cannot be read or written, a panorama without enough straight edges, an angle
/// out of range.
pub fn run(args: UprightArgs) -> Result<()> {
    let panorama = image_io::read_placed(&args.image)?;
    let hdr_out = image_io::hdr_output(&args.out, panorama.hdr.is_some())?;
    ensure!(
        panorama.known.is_none(),
        "{} covers only part of the sphere (its GPano XMP): straighten the whole panorama",
        args.image.display()
    );
    let image = panorama.image;
    let started = Instant::now();
    let (tilt, source, rotation, image) = match (args.pitch, args.roll) {
        (Some(pitch), Some(roll)) => {
            let tilt = Tilt::from_degrees(pitch, roll).context("--pitch/--roll")?;
            let (rotation, image) = upright::level(image, tilt)?;
            (tilt, "given".to_owned(), rotation, image)
        }
        _ => {
            let s = upright::straighten(image)
                .with_context(|| format!("cannot find the vertical of {}", args.image.display()))?;
            let found = format!(
                "estimated from {} straight edges, {:.0}° of them agreeing",
                s.estimate.lines, s.estimate.support
            );
            (s.estimate.tilt, found, s.rotation, s.image)
        }
    };
    let ms = started.elapsed().as_secs_f64() * 1e3;
    match (hdr_out, panorama.hdr) {
        (Some(format), Some(hdr)) => {
            // The estimate looked at the tone-mapped copy; the radiance turns the same way.
            let linear = upright::rotated(&hdr.linear, &rotation)?;
            image_io::save_radiance(&linear, format, &args.out)?;
        }
        _ => image_io::save_view(&image, None, None, &args.out)?,
    }
    println!(
        "tilt: pitch {:.2}°, roll {:.2}° ({source}; {:.2}° from level)",
        tilt.pitch_degrees(),
        tilt.roll_degrees(),
        tilt.angle().to_degrees()
    );
    if rotation.is_identity() {
        println!(
            "level within {:.2}°: copied unchanged",
            pnvs_core::upright::LEVEL.to_degrees()
        );
    } else {
        let r = rotation.rows();
        println!(
            "rotation applied ({:.2}°, rows): [{:.6} {:.6} {:.6}] [{:.6} {:.6} {:.6}] [{:.6} {:.6} {:.6}]",
            rotation.angle().to_degrees(),
            r[0][0],
            r[0][1],
            r[0][2],
            r[1][0],
            r[1][1],
            r[1][2],
            r[2][0],
            r[2][1],
            r[2][2]
        );
    }
    println!("wrote {} in {ms:.0} ms", args.out.display());
    Ok(())
}

#[derive(clap::Args)]
pub struct EvalUprightArgs {
    /// Upright panoramas to tilt (PNG or JPEG).
    #[arg(long, num_args = 1.., required = true)]
    pub images: Vec<PathBuf>,
    /// Tilted copies per panorama.
    #[arg(long, default_value_t = 8)]
    pub cases: usize,
    /// Largest pitch and roll, degrees (each uniform within ±).
    #[arg(long, default_value_t = 20.0)]
    pub max_degrees: f64,
    /// Seed of the tilts.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
}

/// Runs `pnvs eval-upright`: per panorama the tilt found on it as it is and the errors on its
/// tilted copies; then the median, 90th percentile and largest error over all.
///
/// # Errors
/// A file that cannot be read; fails (after printing) when an estimate fails.
pub fn run_eval(args: EvalUprightArgs) -> Result<()> {
    ensure!(
        args.max_degrees.is_finite() && (0.0..=60.0).contains(&args.max_degrees),
        "--max-degrees must be within [0, 60]"
    );
    let cases = upright::cases(args.seed, args.cases, args.max_degrees);
    let (mut level, mut tilted) = (Vec::new(), Vec::new());
    let mut ms = Vec::new();
    for path in &args.images {
        let image = image_io::read_panorama(path)?;
        let started = Instant::now();
        let own = upright::straighten(image.clone())
            .map(|s| s.estimate.tilt.angle().to_degrees())
            .unwrap_or(f64::NAN);
        ms.push(started.elapsed().as_secs_f64() * 1e3);
        level.push(own);
        let errors: Vec<f64> = cases
            .iter()
            .map(|case| upright::case_error(&image, case).map(|e| e.unwrap_or(f64::NAN)))
            .collect::<Result<_>>()?;
        let [median, _, max] = upright::summary(&errors);
        println!(
            "{}: as it is {own:.3}° from level; tilted: median error {median:.3}°, max {max:.3}°",
            path.display()
        );
        tilted.extend(errors);
    }
    let [lm, l90, lmax] = upright::summary(&level);
    let [tm, t90, tmax] = upright::summary(&tilted);
    let [msm, _, msmax] = upright::summary(&ms);
    println!(
        "as they are ({} panoramas): tilt found median {lm:.3}°, p90 {l90:.3}°, max {lmax:.3}°",
        level.len()
    );
    println!(
        "tilted ({} cases, pitch and roll within ±{}°): error median {tm:.3}°, p90 {t90:.3}°, max {tmax:.3}°",
        tilted.len(),
        args.max_degrees
    );
    println!("estimate and straighten: median {msm:.0} ms, max {msmax:.0} ms per panorama");
    ensure!(
        tilted.iter().chain(&level).all(|e| e.is_finite()),
        "some estimates failed (shown as inf)"
    );
    Ok(())
}
