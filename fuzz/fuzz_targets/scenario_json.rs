//! Scenario files in JSON: parsed or rejected with an error naming the file; a
//! scenario that loads must save and load again.
#![no_main]
use apapf::io::{parse_scenario_file_str, scenario_file_to_json, ScenarioFormat};
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else { return };
    match parse_scenario_file_str(text, ScenarioFormat::Json, "fuzz.json") {
        Ok(file) => {
            let again = scenario_file_to_json(&file);
            parse_scenario_file_str(&again, ScenarioFormat::Json, "again.json")
                .expect("a loaded scenario saves and loads again");
        }
        Err(e) => assert!(e.is_user_error() && e.to_string().starts_with("fuzz.json"), "{e}"),
    }
});
