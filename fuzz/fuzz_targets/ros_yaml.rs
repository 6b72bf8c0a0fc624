//! ROS map_server YAML (the core's YAML entry point, `parse_ros_map_yaml`): parsed
//! or rejected; a parsed image path never leaves the YAML's folder.
#![no_main]
use apapf::io::parse_ros_map_yaml;
use libfuzzer_sys::fuzz_target;
use std::path::Path;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else { return };
    let dir = Path::new("/maps/here");
    match parse_ros_map_yaml(text, dir) {
        Ok(meta) => {
            assert!(meta.image.starts_with(dir), "{}", meta.image.display());
            assert!(meta.resolution.is_finite() && meta.resolution > 0.0);
            assert!(meta.origin.iter().all(|v| v.is_finite()));
            assert!(0.0 <= meta.free_thresh && meta.free_thresh < meta.occupied_thresh && meta.occupied_thresh <= 1.0);
        }
        Err(e) => assert!(e.is_user_error(), "{e}"),
    }
});
