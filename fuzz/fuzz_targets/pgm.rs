//! PGM bytes (P5 / P2): parsed or rejected; a parsed image has exactly
//! width x height pixels, none above maxval, and becomes an occupancy grid.
#![no_main]
use apapf::io::{parse_pgm, ros_map_grid, GridLimits, MapMode, RosMapMetadata};
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let limits = GridLimits { max_cells: 1 << 16 };
    match parse_pgm(data, &limits) {
        Ok(img) => {
            assert_eq!(img.pixels.len(), img.width * img.height);
            assert!(img.maxval >= 1 && img.pixels.iter().all(|&p| p <= img.maxval));
            let meta = RosMapMetadata {
                image: "m.pgm".into(),
                resolution: 0.05,
                origin: [0.0, 0.0, 0.0],
                occupied_thresh: 0.65,
                free_thresh: 0.196,
                negate: data.len() % 2 == 0,
                mode: [MapMode::Trinary, MapMode::Scale, MapMode::Raw][data.len() % 3],
            };
            ros_map_grid(&meta, &img).expect("a parsed image becomes a grid");
        }
        Err(e) => assert!(e.is_user_error(), "{e}"),
    }
});
