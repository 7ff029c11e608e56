//! Pixel ↔ angles ↔ direction ↔ point: errors exactly for bad input, round trips within 1e-4 px.
#![no_main]

use arbitrary::Unstructured;
use libfuzzer_sys::fuzz_target;
use pnvs_core::LonLat;
use pnvs_fuzz::{float, grid, uv, vec3};

fn run(u: &mut Unstructured<'_>) -> arbitrary::Result<()> {
    let g = grid(u, 4096)?;
    let (w, h) = (f64::from(g.width()), f64::from(g.height()));
    let p = uv(u, g)?;
    let r = float(u, 100.0)?;
    match g.uv_to_point(p, r) {
        Ok(point) => {
            assert!(point.is_finite(), "{p:?} r={r} → {point:?}");
            if (1e-100..1e100).contains(&r) {
                let (back, d) = g
                    .point_to_uv(point)
                    .expect("a non-zero point has a direction");
                assert!(
                    (0.0..w).contains(&back.x) && (0.0..=h).contains(&back.y),
                    "{back:?}"
                );
                let (a, b) = (
                    g.uv_to_direction(p).unwrap(),
                    g.uv_to_direction(back).unwrap(),
                );
                let error_px = a.cross(b).length().atan2(a.dot(b)) * h / std::f64::consts::PI;
                assert!(
                    error_px <= 1e-4,
                    "{p:?} → {point:?} → {back:?}: {error_px} px"
                );
                assert!((d - r).abs() <= 1e-9 * r, "{d} vs {r}");
            }
        }
        Err(_) => assert!(
            !p.is_finite() || !(0.0..=h).contains(&p.y) || !r.is_finite() || r < 0.0,
            "{p:?} r={r}"
        ),
    }

    let (lon, lat) = (float(u, 4.0)?, float(u, 2.0)?);
    match LonLat::new(lon, lat) {
        Ok(ll) => {
            assert!(
                (-std::f64::consts::PI..std::f64::consts::PI).contains(&ll.lon()),
                "{ll:?}"
            );
            let d = ll.direction();
            assert!((d.length() - 1.0).abs() < 1e-12, "{d:?}");
            let uv = g.lonlat_to_uv(ll);
            assert!(
                (0.0..w).contains(&uv.x) && (0.0..=h).contains(&uv.y),
                "{ll:?} → {uv:?}"
            );
        }
        Err(_) => {
            assert!(!lon.is_finite() || !lat.is_finite() || lat.abs() > std::f64::consts::FRAC_PI_2)
        }
    }

    let v = vec3(u, 10.0)?;
    match g.direction_to_uv(v) {
        Ok(uv) => assert!(
            (0.0..w).contains(&uv.x) && (0.0..=h).contains(&uv.y),
            "{v:?} → {uv:?}"
        ),
        Err(_) => assert!(!v.is_finite() || v == pnvs_core::DVec3::ZERO, "{v:?}"),
    }
    Ok(())
}

fuzz_target!(|data: &[u8]| {
    let _ = run(&mut Unstructured::new(data));
});
