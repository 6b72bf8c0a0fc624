//! MovingAI `.map` bytes: parsed (then turned into a world, as loading does) or
//! rejected. A small cell limit keeps each input cheap.
#![no_main]
use apapf::io::{grid_world, parse_movingai_map, GridConversion, GridLimits};
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let limits = GridLimits { max_cells: 1 << 16 };
    match parse_movingai_map(data, 1.0, &limits) {
        Ok(grid) => {
            let cells = (grid.width() * grid.height()) as u64;
            assert!(cells <= limits.max_cells);
            grid_world(&grid, &GridConversion::default()).expect("a parsed grid becomes a world");
        }
        Err(e) => assert!(e.is_user_error(), "{e}"),
    }
});
