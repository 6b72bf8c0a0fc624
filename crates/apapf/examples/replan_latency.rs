//! Fig. 10 protocol (an obstacle dropped on the plan) on paper-city, one thread:
//! median APA-APF replan latency and median RRT-from-scratch time in the same run.
//!
//! `cargo run --release -p apapf --example replan_latency -- [TRIALS] [REPEATS]`

use apapf::planner::apa_apf::ApaApfConfig;
use apapf::planner::replanning::{obstacle_on_plan_trials, ReplanTrialConfig};

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n == 0 {
        return f64::NAN;
    }
    if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let trials: usize = args.next().map(|a| a.parse()).transpose()?.unwrap_or(20);
    let repeats: usize = args.next().map(|a| a.parse()).transpose()?.unwrap_or(1);
    let scenario = apapf::scenario::builtin::load("paper-city")?;
    eprintln!("paper-city: {} obstacles", scenario.world.obstacles().len());
    let config = ReplanTrialConfig {
        trials: 0..trials,
        planner: ApaApfConfig { threads: 1, ..ApaApfConfig::default() },
        ..ReplanTrialConfig::default()
    };
    for _ in 0..repeats {
        let rows = obstacle_on_plan_trials(&scenario, &config)?;
        let of = |m: &str| rows.iter().filter(|r| r.method == m).map(|r| r.latency_ms).collect::<Vec<_>>();
        let (apa, rrt) = (median(of("apa-apf")), median(of("rrt")));
        let mut hows: Vec<String> =
            rows.iter().filter_map(|r| r.how.map(|h| h.as_str().to_string())).collect::<Vec<_>>();
        hows.sort();
        hows.dedup();
        let counts: Vec<String> = hows
            .iter()
            .map(|h| format!("{h}: {}", rows.iter().filter(|r| r.how.map(|x| x.as_str()) == Some(h)).count()))
            .collect();
        println!(
            "apa-apf median {apa:.3} ms, rrt median {rrt:.3} ms, ratio {:.1}x, valid {}/{}, {}",
            rrt / apa,
            rows.iter().filter(|r| r.method == "apa-apf" && r.valid).count(),
            trials,
            counts.join(", ")
        );
    }
    Ok(())
}
