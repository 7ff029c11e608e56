//! HDR files (Radiance RGBE, OpenEXR) over arbitrary bytes: a typed error, or a map within the
//! limits whose every value is finite and non-negative, which writes back in both formats and
//! reads again at the same size.
#![no_main]

use libfuzzer_sys::fuzz_target;
use pnvs_core::Limits;
use pnvs_formats::radiance::{self, HdrFormat};

fuzz_target!(|data: &[u8]| {
    // Small images only, so that every run stays fast; the header check comes first either way.
    let limits = Limits {
        image_pixels: 1 << 14,
        ..Limits::DEFAULT
    };
    let Ok(decoded) = radiance::decode(data, &limits) else {
        return;
    };
    let image = &decoded.image;
    assert_eq!(image.channels(), 3);
    assert!((image.width() * image.height()) as u64 <= limits.image_pixels);
    assert!(image.as_slice().iter().all(|x| x.is_finite() && *x >= 0.0));
    assert_eq!(radiance::sniff(data), Some(decoded.format));
    for format in [HdrFormat::Radiance, HdrFormat::OpenExr] {
        let bytes = radiance::encode(image.view(), format).expect("a decoded map encodes");
        let again = radiance::decode(&bytes, &Limits::DEFAULT).expect("what was written reads");
        assert_eq!(
            (again.image.width(), again.image.height()),
            (image.width(), image.height())
        );
    }
});
