//! MovingAI `.scen` text: parsed or rejected; every parsed task lies inside its map.
#![no_main]
use apapf::io::parse_movingai_scen;
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let text = String::from_utf8_lossy(data);
    match parse_movingai_scen(&text) {
        Ok(tasks) => {
            for t in tasks {
                assert!(t.start[0] < t.map_width && t.start[1] < t.map_height);
                assert!(t.goal[0] < t.map_width && t.goal[1] < t.map_height);
                assert!(t.optimal_length.is_finite() && t.optimal_length >= 0.0);
            }
        }
        Err(e) => assert!(e.is_user_error(), "{e}"),
    }
});
