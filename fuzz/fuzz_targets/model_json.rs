//! `model.json` parser on arbitrary bytes: an error with a message, or a description whose grid
//! exists, is 2:1 and within the network height limit.
#![no_main]

use libfuzzer_sys::fuzz_target;
use pnvs_core::Limits;
use pnvs_formats::model::ModelInfo;

fuzz_target!(|data: &[u8]| {
    match ModelInfo::parse(data, &Limits::DEFAULT) {
        Ok(info) => {
            let grid = info.grid().expect("a parsed description has a grid");
            assert_eq!(grid.width(), 2 * grid.height());
            assert!(u64::from(grid.height()) <= Limits::DEFAULT.network_height);
            assert!((5..=256).contains(&info.channels));
            assert!(!info.core_upsampling || info.upsample);
        }
        Err(e) => assert!(!e.to_string().is_empty()),
    }
});
