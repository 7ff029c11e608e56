//! The warp map f of Eq. (1): finite in, finite out; f(t) then f(−t) returns to the source pixel.
#![no_main]

use arbitrary::Unstructured;
use libfuzzer_sys::fuzz_target;
use pnvs_core::Warp;
use pnvs_fuzz::{float, grid, uv, vec3};

fn run(u: &mut Unstructured<'_>) -> arbitrary::Result<()> {
    let (source, target) = (grid(u, 2048)?, grid(u, 2048)?);
    let t = vec3(u, 5.0)?;
    let Ok(warp) = Warp::new(source, target, t) else {
        assert!(!t.is_finite());
        return Ok(());
    };
    let p = uv(u, source)?;
    let depth = float(u, 20.0)?;
    let Some(there) = warp.map(p, depth) else {
        return Ok(());
    };
    let (tw, th) = (f64::from(target.width()), f64::from(target.height()));
    assert!(
        p.is_finite() && depth.is_finite() && depth > 0.0,
        "{p:?} {depth}"
    );
    assert!(
        (0.0..tw).contains(&there.uv.x) && (0.0..=th).contains(&there.uv.y),
        "{there:?}"
    );
    assert!(
        there.distance.is_finite() && there.distance >= Warp::MIN_DISTANCE,
        "{there:?}"
    );

    // Well-conditioned cases come back: the target distance is not tiny against |t| and D.
    let scale = t.length().max(depth);
    if (1e-6..1e6).contains(&depth) && t.length() < 1e6 && there.distance.min(depth) >= 1e-3 * scale
    {
        let back = warp
            .inverse()
            .map(there.uv, there.distance)
            .expect("the source point is not at the source camera");
        let (a, b) = (
            source.uv_to_direction(p).unwrap(),
            source.uv_to_direction(back.uv).unwrap(),
        );
        let angle = a.cross(b).length().atan2(a.dot(b));
        assert!(angle <= 1e-9, "{p:?} → {there:?} → {back:?}: {angle} rad");
        assert!(
            (back.distance - depth).abs() <= 1e-9 * scale,
            "{} vs {depth}",
            back.distance
        );
    }
    Ok(())
}

fuzz_target!(|data: &[u8]| {
    let _ = run(&mut Unstructured::new(data));
});
