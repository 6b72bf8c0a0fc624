//! Scenario files in TOML: any text is parsed to a valid scenario or rejected with an
//! `Error::Invalid` naming the file; a scenario that loads must save and load again.
#![no_main]
use apapf::io::{parse_scenario_file_str, scenario_file_to_toml, ScenarioFormat};
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else { return };
    match parse_scenario_file_str(text, ScenarioFormat::Toml, "fuzz.toml") {
        Ok(file) => {
            let again = scenario_file_to_toml(&file);
            parse_scenario_file_str(&again, ScenarioFormat::Toml, "again.toml")
                .expect("a loaded scenario saves and loads again");
        }
        Err(e) => assert!(e.is_user_error() && e.to_string().starts_with("fuzz.toml"), "{e}"),
    }
});
