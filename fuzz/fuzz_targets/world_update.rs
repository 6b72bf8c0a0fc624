//! Live world updates (`AnytimePlanner.update`, an event table without `time`) as
//! JSON or TOML text: parsed or rejected with an error naming the origin; a parsed
//! update applied to a small world either changes it or is rejected, never panics.
#![no_main]
use apapf::geometry::Shape;
use apapf::io::{parse_world_update_str, ScenarioFormat};
use apapf::world::{Bounds, Obstacle, World};
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Some((&first, rest)) = data.split_first() else { return };
    let Ok(text) = std::str::from_utf8(rest) else { return };
    let format = if first % 2 == 0 { ScenarioFormat::Json } else { ScenarioFormat::Toml };
    match parse_world_update_str(text, format, "update") {
        Ok(update) => {
            let mut world = World::new(
                Bounds::new(0.0, 0.0, 100.0, 100.0),
                vec![Obstacle::new(7, Shape::Circle { center: [50.0, 50.0], radius: 2.0 })],
            )
            .expect("a valid world");
            let before = world.obstacles().len();
            match update.apply(&mut world) {
                Ok(()) => assert!(world.obstacles().len().abs_diff(before) <= 1),
                Err(e) => {
                    assert!(e.is_user_error(), "{e}");
                    assert_eq!(world.obstacles().len(), before, "a rejected update leaves the world unchanged");
                }
            }
        }
        Err(e) => assert!(e.is_user_error() && e.to_string().starts_with("update"), "{e}"),
    }
});
