//! Camera path files on arbitrary bytes: an error with a message, or a path of at least two
//! finite keyframes with pitches within ±90° that writes and reads back the same.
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
        }
        Err(e) => assert!(!e.to_string().is_empty()),
    }
});
