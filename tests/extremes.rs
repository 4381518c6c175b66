//! The extremes matrix at CI size (`bubbly study extremes --quick`, src/extremes.rs): every
//! case runs to its end with its physics-derived checks passed, or is stopped or refused
//! with a diagnostic naming its limit; none runs on past a failed check.

use bubbly::extremes::{self, Outcome, Report, Size};

/// Runs the CI-size cases of `axis`, prints their table and returns their reports.
fn run_axis(axis: &str) -> Vec<Report> {
    let reports: Vec<Report> = extremes::matrix(Size::Ci)
        .iter()
        .filter(|c| c.axis == axis)
        .map(|c| extremes::run(c, &mut |_, _| {}))
        .collect();
    assert!(!reports.is_empty(), "no case on the axis {axis}");
    eprintln!("{}", extremes::table(&reports));
    for r in &reports {
        assert!(
            !matches!(r.outcome, Outcome::Failed(_)),
            "{} {}: a silent wrong answer: {}",
            r.axis,
            r.value,
            r.outcome.detail()
        );
    }
    reports
}

/// Every case of the axis ran to its end.
fn all_stable(axis: &str) {
    for r in run_axis(axis) {
        assert_eq!(
            r.outcome,
            Outcome::Stable,
            "{} {}: {}",
            r.axis,
            r.value,
            r.outcome.detail()
        );
        assert!(
            r.time >= r.end_time * (1.0 - 1e-9),
            "{} {}",
            r.axis,
            r.value
        );
    }
}

#[test]
fn density_ratios_from_1_25_to_1000_run_stably() {
    all_stable("density_ratio");
}

#[test]
fn viscosities_from_1e_4_to_10_run_stably() {
    all_stable("viscosity");
}

#[test]
fn surface_tensions_from_1e_4_to_100_run_stably() {
    all_stable("surface_tension");
}

#[test]
fn bond_numbers_to_500_run_stably() {
    all_stable("bond_number");
}

#[test]
fn discs_that_start_on_a_wall_run_stably() {
    all_stable("wall_start");
}

#[test]
fn heaters_far_below_and_above_melting_run_stably() {
    all_stable("heater");
}

/// Up to the sound-speed margin the channel runs; beyond it the scene is refused, naming
/// the key and the limit.
#[test]
fn inflow_runs_up_to_its_sound_speed_margin_and_is_refused_beyond_it() {
    for r in run_axis("inflow") {
        if r.value.starts_with("1.5 ") {
            let Outcome::Refused(why) = &r.outcome else {
                panic!("{}: {:?}", r.value, r.outcome);
            };
            assert!(
                why.contains("inlet.feed.max_velocity") && why.contains("sound speed"),
                "{why}"
            );
        } else {
            assert_eq!(
                r.outcome,
                Outcome::Stable,
                "{}: {}",
                r.value,
                r.outcome.detail()
            );
        }
    }
}
