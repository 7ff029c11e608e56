//! Camera path files on arbitrary bytes: an error with a message, or a path of at least two
//! finite keyframes with pitches within ±90° that writes and reads back the same, and rounded
//! for a person reads back within its rounding.
#![no_main]

use libfuzzer_sys::fuzz_target;
use pnvs_core::Limits;
use pnvs_formats::path;

fuzz_target!(|data: &[u8]| {
    match path::parse(data, &Limits::DEFAULT) {
        Ok(p) => {
            assert!(p.keyframes.len() >= 2);
            for k in &p.keyframes {
                assert!(k.position.is_finite() && k.yaw.is_finite());
                assert!((-90.0..=90.0).contains(&k.pitch));
            }
            let again = path::parse(path::format(&p).as_bytes(), &Limits::DEFAULT).unwrap();
            assert_eq!(again, p);
            // Rounded for a person, it still reads back, each value within its rounding.
            let near = path::parse(
                path::format(&path::rounded(&p)).as_bytes(),
                &Limits::DEFAULT,
            )
            .unwrap();
            for (a, b) in near.keyframes.iter().zip(&p.keyframes) {
                // Half a step, and the float error of the rounding at the value's size.
                let close = |x: f64, y: f64, step: f64| {
                    (x - y).abs() <= step * 1.001 + y.abs() * 1e-15 || x == y
                };
                assert!(
                    (0..3).all(|i| close(a.position[i], b.position[i], 0.5e-4)),
                    "{a:?} {b:?}"
                );
                assert!(
                    close(a.yaw, b.yaw, 0.5e-3) && close(a.pitch, b.pitch, 0.5e-3),
                    "{a:?} {b:?}"
                );
            }
        }
        Err(e) => assert!(!e.to_string().is_empty()),
    }
});
