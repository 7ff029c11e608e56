//! `pnvs layout`: a Manhattan room fitted to a boundary map and a corner map (the
//! post-processing of pnvs-core), written as a layout file.

use anyhow::{Context, Result};
use pnvs_core::{CameraHeight, DVec2, FeatureMap, FitOptions, FittedLayout, fit_layout};
use pnvs_formats::layout;

/// A fitted room and its layout file's text.
#[derive(Clone, Debug)]
pub struct FittedFile {
    /// The fit.
    pub fit: FittedLayout,
    /// The layout file: `layout.txt`, or HorizonNet JSON.
    pub text: String,
}

/// Fits a room to `boundary` (`3 × H × W`: wall–wall, ceiling–wall, floor–wall) and `corner`
/// (`1 × H × W`) with the camera `height`, and writes its corners on the maps' grid as
/// `layout.txt` or, with `json`, HorizonNet JSON.
///
/// # Errors
/// When the maps are not one 2:1 grid, or no room fits them.
///
/// # Examples
/// ```
/// use pnvs_core::{CameraHeight, DVec2, Equirect, FeatureMap, Room, Sigma, draw_boundaries, draw_corners};
/// let h = CameraHeight::new(1.5).unwrap();
/// let square = [DVec2::new(-2.0, -1.5), DVec2::new(2.5, -1.5), DVec2::new(2.5, 3.0), DVec2::new(-2.0, 3.0)];
/// let room = Room::new(&square, -1.5, 1.2).unwrap();
/// let (mut b, mut c) = (FeatureMap::zeros(3, 128, 256).unwrap(), FeatureMap::zeros(1, 128, 256).unwrap());
/// draw_boundaries(&room, b.view_mut(), Sigma::default()).unwrap();
/// draw_corners(&room, c.view_mut(), Sigma::default()).unwrap();
/// let fitted = pnvs_tools::layout::fit(&b, &c, h, false).unwrap();
/// assert_eq!(fitted.fit.room.corners().len(), 4);
/// assert_eq!(fitted.text.lines().count(), 8);
/// ```
pub fn fit(
    boundary: &FeatureMap,
    corner: &FeatureMap,
    height: CameraHeight,
    json: bool,
) -> Result<FittedFile> {
    let fit = fit_layout(
        boundary.view(),
        corner.view(),
        height,
        FitOptions::default(),
    )
    .context("no room could be fitted to these maps")?;
    let grid = boundary.grid()?;
    let mut points = vec![DVec2::ZERO; 2 * fit.room.corners().len()];
    fit.room.layout_points(grid, &mut points)?;
    let text = if json {
        layout::format_json(&points, grid, fit.room.ceiling_z() / height.get())
    } else {
        layout::format_txt(&points)
    };
    Ok(FittedFile { fit, text })
}
