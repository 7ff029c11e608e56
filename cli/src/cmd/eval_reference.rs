//! `pnvs eval-reference`: the networks' layout and depth against a reference layout file.

use std::path::PathBuf;

use anyhow::{Context, Result};
use pnvs_core::{CameraHeight, CornerOptions, Room, Sigma};
use pnvs_pipeline::pipeline::turned;
use pnvs_tools::{files, image_io, structure, warp};

use crate::common::load_models;

#[derive(clap::Args)]
pub struct EvalReferenceArgs {
    /// Panorama (PNG/JPEG, any 2:1 size).
    #[arg(long)]
    pub image: PathBuf,
    /// Its reference layout (layout.txt or HorizonNet JSON).
    #[arg(long)]
    pub layout: PathBuf,
    /// Camera height above the floor, metres.
    #[arg(long, default_value_t = 1.6)]
    pub camera_height: f64,
    /// Networks folder [default: the trained networks built into pnvs].
    #[arg(long)]
    pub models: Option<PathBuf>,
    /// Also write the panorama with the reference room drawn over it in white and the fitted
    /// room in colour (wall–wall red, ceiling–wall green, floor–wall blue, corners yellow).
    #[arg(long)]
    pub draw: Option<PathBuf>,
    /// Also score the panorama turned by 1, 2, … TURNS − 1 network columns, the layout turned
    /// with it, and print each turn's figures and their means: G_L reads a turned panorama a
    /// little differently, so one orientation is one draw of its error.
    #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u32).range(1..=64))]
    pub turns: u32,
}

/// Runs `pnvs eval-reference`.
///
/// # Errors
/// When a file cannot be read or the camera height is invalid.
pub fn run(args: EvalReferenceArgs) -> Result<()> {
    let models = load_models(args.models.as_deref())?;
    let image = image_io::read_panorama(&args.image)?;
    let layout = files::read_layout(&args.layout, image.grid()?)?;
    let height = CameraHeight::new(args.camera_height).context("--camera-height")?;
    let s = structure::reference_scores(&models, &image, &layout.points, height)
        .with_context(|| format!("{}", args.layout.display()))?;
    if let Some(path) = &args.draw {
        let reference = Room::from_corners(
            image.grid()?,
            &layout.points,
            height,
            CornerOptions::default(),
        )?;
        let mut drawn =
            warp::overlay_layout_in(&reference, image.view(), Sigma::default(), [[1.0; 3]; 4])?;
        if let Some(room) = &s.room {
            drawn = warp::overlay_layout(room, drawn.view(), Sigma::default())?;
        }
        image_io::save(
            &image::DynamicImage::ImageRgb8(image_io::to_rgb8(drawn.view())?),
            path,
        )?;
    }
    let (w, h) = (image.width(), image.height());
    match s.corner_error {
        Some(e) => println!("corner error (median, {w}×{h} px): {e:.2}"),
        None => println!("corner error: no room fits the estimated layout"),
    }
    if !s.corners.is_empty() {
        let each: Vec<String> = s
            .corners
            .iter()
            .map(|c| format!("{:.0}: {:.2} / {:.2}", c.column, c.ceiling, c.floor))
            .collect();
        println!(
            "by reference corner (column: ceiling / floor px): {}",
            each.join(", ")
        );
    }
    println!("3D IoU: {:.4}", s.iou_3d);
    if args.turns > 1 {
        let step = (w / (2 * models.info().height)).max(1);
        let mut each = vec![format!("0: {} / {:.4}", shown(s.corner_error), s.iou_3d)];
        let (mut errors, mut ious) = (Vec::from_iter(s.corner_error), vec![s.iou_3d]);
        for k in 1..args.turns as usize {
            let columns = (k * step) % w;
            let points: Vec<_> = layout
                .points
                .iter()
                .map(|p| pnvs_core::DVec2::new((p.x + columns as f64) % w as f64, p.y))
                .collect();
            let t = structure::reference_scores(&models, &turned(&image, columns), &points, height)
                .with_context(|| {
                    format!("{} turned by {columns} columns", args.layout.display())
                })?;
            each.push(format!(
                "{columns}: {} / {:.4}",
                shown(t.corner_error),
                t.iou_3d
            ));
            errors.extend(t.corner_error);
            ious.push(t.iou_3d);
        }
        println!(
            "by turn (columns: corner error px / 3D IoU): {}",
            each.join(", ")
        );
        let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len().max(1) as f64;
        println!(
            "over {} turns: mean corner error {:.2} px ({} without a fit), mean 3D IoU {:.4}, \
             least {:.4}",
            args.turns,
            mean(&errors),
            ious.len() - errors.len(),
            mean(&ious),
            ious.iter().copied().fold(f64::INFINITY, f64::min)
        );
    }
    if let Some(a) = s.agreement {
        println!("the layout network's readings agree on the room: mean 3D IoU {a:.4}");
    }
    println!(
        "depth AbsRel against the reference layout depth (upper half): G_D over the fitted room \
         {:.4}, G_D over the reference room {:.4}, the fitted room's layout depth {:.4}",
        s.depth_abs_rel, s.depth_abs_rel_reference, s.prior_abs_rel
    );
    Ok(())
}

/// A corner error as printed, or `-` where no room fits.
fn shown(error: Option<f64>) -> String {
    error.map_or_else(|| "-".to_owned(), |e| format!("{e:.2}"))
}
