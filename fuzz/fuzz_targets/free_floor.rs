//! The free floor on arbitrary masks, rows and depths: a typed error, or rows within `[0, H]`
//! and a depth never farther than the one it started from.
#![no_main]

use arbitrary::{Arbitrary, Unstructured};
use libfuzzer_sys::fuzz_target;
use pnvs_core::{CameraHeight, FeatureMap, free_floor};
use pnvs_fuzz::{float, grid};

fn run(u: &mut Unstructured<'_>) -> arbitrary::Result<()> {
    let g = grid(u, 12)?;
    let (h, w) = (g.height() as usize, g.width() as usize);
    let mut mask = FeatureMap::zeros(1, h, w).unwrap();
    for x in mask.as_mut_slice() {
        *x = if u.is_empty() {
            1.0
        } else {
            float(u, 2.0)? as f32
        };
    }
    let mut rows = vec![0.0f32; w + usize::from(bool::arbitrary(u)?)];
    match free_floor::rows(mask.view(), &mut rows) {
        Ok(()) => assert!(
            rows.iter().all(|r| (0.0..=h as f32).contains(r)),
            "{rows:?}"
        ),
        Err(_) => assert_ne!(rows.len(), w),
    }
    for _ in 0..u.int_in_range(0u8..=4)? {
        let k = u.choose_index(rows.len())?;
        rows[k] = float(u, 2.0 * h as f64)? as f32;
    }
    let mut depth = FeatureMap::zeros(1, h, w).unwrap();
    for x in depth.as_mut_slice() {
        *x = if u.is_empty() {
            3.0
        } else {
            float(u, 10.0)? as f32
        };
    }
    let before = depth.as_slice().to_vec();
    let Ok(camera) = CameraHeight::new(float(u, 3.0)?) else {
        return Ok(());
    };
    if free_floor::depth(depth.view_mut(), &rows, camera).is_ok() {
        for (after, before) in depth.as_slice().iter().zip(&before) {
            // Nearer or the same; a NaN reading stays NaN.
            assert!(
                after <= before || (before.is_nan() && after.is_nan()),
                "{after} > {before}"
            );
        }
    }
    Ok(())
}

fuzz_target!(|data: &[u8]| {
    let _ = run(&mut Unstructured::new(data));
});
