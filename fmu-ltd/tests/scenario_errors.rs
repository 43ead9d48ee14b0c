//! Bad data is refused with an error naming the file, the key and the value.

mod common;

use fmu_ltd::Scenario;

fn refuse(edit: impl Fn(&str) -> String, needles: &[&str]) {
    let text = edit(&common::reference_text());
    let err = Scenario::parse(&text, "bad.toml").expect_err("must be refused");
    let msg = err.to_string();
    assert!(msg.starts_with("bad.toml"), "{msg}");
    for n in needles {
        assert!(msg.contains(n), "{msg:?} lacks {n:?}");
    }
}

#[test]
fn the_reference_scenario_is_valid() {
    let sc = common::reference();
    assert_eq!(sc.vehicle_count(), 243);
    common::test_scenario("constant_effort.toml");
    common::test_scenario("uniform_grade.toml");
}

#[test]
fn negative_mass() {
    refuse(
        |t| t.replacen("mass = 130000.0", "mass = -130000.0", 1),
        &["vehicle.wagon.mass", "-130000"],
    );
}

#[test]
fn non_monotonic_envelope() {
    refuse(
        |t| t.replacen("[0.0495, 680.6e3]", "[0.0150, 680.6e3]", 1),
        &["draft_gear.loading[2][0]", "0.015", "non-monotonic"],
    );
    refuse(
        |t| t.replacen("[0.1194, 283.8e3]", "[0.1194, 40.0e3]", 1),
        &["draft_gear.unloading[2][1]", "40000", "non-monotonic"],
    );
}

#[test]
fn unknown_key() {
    refuse(
        |t| t.replacen("axles = 4", "axles = 4\nwheels = 8", 1),
        &["bad.toml:", "unknown field `wheels`"],
    );
}

#[test]
fn missing_key() {
    refuse(
        |t| t.replacen("rotating_mass = 2370.0", "", 1),
        &["bad.toml:", "missing field `rotating_mass`"],
    );
    refuse(
        |t| t.replacen("locked_damping = 0.36e6", "", 1),
        &["missing field `locked_damping`"],
    );
}

#[test]
fn route_gap_and_overlap() {
    refuse(
        |t| t.replacen("from = 28050.0", "from = 28060.0", 1),
        &["route.horizontal[2].from", "28060", "gap"],
    );
    refuse(
        |t| t.replacen("from = 28050.0", "from = 28040.0", 1),
        &["route.horizontal[2].from", "28040", "overlaps"],
    );
    refuse(
        |t| t.replacen("from = 30500.0", "from = 30400.0", 1),
        &["route.grade[1].from", "30400", "overlaps"],
    );
}

#[test]
fn other_bad_values() {
    refuse(
        |t| t.replacen("radius = 200.0", "radius = 0.0", 1),
        &["route.horizontal[2].radius", "0"],
    );
    refuse(
        |t| t.replacen("[260.0, -4.0]", "[260.0, -9.0]", 1),
        &["control.notch_schedule[5][1]", "-9"],
    );
    refuse(
        |t| {
            t.replacen(
                "group = { rear = 117, front = 120 }",
                "group = { rear = 120, front = 117 }",
                1,
            )
        },
        &["consist.group"],
    );
    refuse(
        |t| {
            t.replacen(
                "vehicle = \"locomotive\", count = 1",
                "vehicle = \"tram\", count = 1",
                1,
            )
        },
        &["consist.blocks[1].vehicle", "tram"],
    );
}
