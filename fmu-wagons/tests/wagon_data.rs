//! The wagon data file: the shipped file parses, bad files are refused naming file and key, and
//! the masses agree with the train scenario the LTD runs on.

use fmu_ltd::scenario::Scenario;
use fmu_wagons::data::{WagonData, WagonDataError};

fn shipped_text() -> String {
    std::fs::read_to_string(WagonData::shipped_path()).expect("resources/wagon.toml")
}

fn parse(text: &str) -> Result<WagonData, WagonDataError> {
    WagonData::parse(text, "wagon.toml")
}

fn train4() -> Scenario {
    let path =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../fmu-ltd/resources/train4.toml");
    Scenario::load(&path).expect("train4.toml")
}

/// Replace the first line that starts with `prefix` (trimmed) by `by` ("" removes it).
fn edit(text: &str, prefix: &str, by: &str) -> String {
    let mut done = false;
    let out: Vec<&str> = text
        .lines()
        .map(|l| {
            if !done && l.trim_start().starts_with(prefix) {
                done = true;
                by
            } else {
                l
            }
        })
        .collect();
    assert!(done, "no line starts with {prefix:?}");
    out.join("\n")
}

#[test]
fn shipped_file_parses() {
    let d = WagonData::load(&WagonData::shipped_path()).unwrap();
    assert_eq!(d.spring_nest.coils, 7);
    assert_eq!(d.friction_wedge.wedges_per_side, 2);
    // The shipped file carries the contact and solver sections the group reads.
    assert!(!d.contact.is_empty() && !d.solver.is_empty());
}

#[test]
fn gross_mass_is_130_t() {
    let d = parse(&shipped_text()).unwrap();
    // 118.55 t + 2 x 0.911 + 4 x 0.630 + 4 x 1.77755 = 130.0022 t; the spec asks 130 t within
    // 0.01 % (13 kg): the carbody mass was chosen for that.
    let gross = d.gross_mass();
    assert!((gross / 130e3 - 1.0).abs() < 1e-4, "gross mass {gross} kg");
    // and the LTD's wagon weighs the same (one wagon, two models).
    let ltd = train4().vehicle["wagon"].mass;
    assert!((gross / ltd - 1.0).abs() < 1e-4, "{gross} vs train4 {ltd}");
}

#[test]
fn rotating_mass_matches_the_ltd() {
    let d = parse(&shipped_text()).unwrap();
    // 4 x 138 / 0.4826^2 = 2370.1 kg; the spec's 2370 kg within 1 %, and the LTD's own value.
    let m = d.rotating_mass();
    assert!((m / 2370.0 - 1.0).abs() < 0.01, "rotating mass {m} kg");
    let ltd = train4().vehicle["wagon"].rotating_mass;
    assert!((m / ltd - 1.0).abs() < 0.01, "{m} vs train4 {ltd}");
    // 1.8 % of the wagon (wagon.md)
    assert!((m / d.gross_mass() - 0.018).abs() < 0.0005);
}

#[test]
fn geometry_agrees_with_the_scenario() {
    let d = parse(&shipped_text()).unwrap();
    let w = &train4().vehicle["wagon"];
    let g = &d.geometry;
    assert_eq!(g.bogie_centre_offset, w.bogie_offset);
    assert_eq!(g.coupler_pivot_offset, w.pivot_offset);
    assert!((2.0 * g.coupler_face_offset - w.length).abs() < 1e-12);
    // the neutral gear length is the pivot-to-pivot distance of two wagons buffer to buffer
    let between = 2.0 * (g.coupler_face_offset - g.coupler_pivot_offset);
    assert!((d.draft_gear.neutral_pivot_length - between).abs() < 1e-12);
}

#[test]
fn carbody_inertia_is_the_stated_estimate() {
    // Recompute the estimate the file states (ore block 2.6 t/m^3 + 10 t thin open box) from its
    // stated assumptions; the file's rounded values must match to their 4 digits (0.05 %).
    let d = parse(&shipped_text()).unwrap();
    let c = &d.carbody;
    let (l, w, h) = (c.box_length, c.box_width, c.box_height);
    let shell = 10e3;
    let ore = c.mass - shell;
    let h_ore = ore / (2600.0 * l * w);
    let sigma = shell / (l * w + 2.0 * l * h + 2.0 * w * h);
    // (mass, centroid (x, y, z) from the floor centre, own inertias)
    let mut parts = vec![(
        ore,
        [0.0, 0.0, h_ore / 2.0],
        [
            ore * (w * w + h_ore * h_ore) / 12.0,
            ore * (l * l + h_ore * h_ore) / 12.0,
            ore * (l * l + w * w) / 12.0,
        ],
    )];
    let mf = sigma * l * w;
    parts.push((
        mf,
        [0.0, 0.0, 0.0],
        [
            mf * w * w / 12.0,
            mf * l * l / 12.0,
            mf * (l * l + w * w) / 12.0,
        ],
    ));
    for y in [w / 2.0, -w / 2.0] {
        let m = sigma * l * h;
        parts.push((
            m,
            [0.0, y, h / 2.0],
            [
                m * h * h / 12.0,
                m * (l * l + h * h) / 12.0,
                m * l * l / 12.0,
            ],
        ));
    }
    for x in [l / 2.0, -l / 2.0] {
        let m = sigma * w * h;
        parts.push((
            m,
            [x, 0.0, h / 2.0],
            [
                m * (w * w + h * h) / 12.0,
                m * h * h / 12.0,
                m * w * w / 12.0,
            ],
        ));
    }
    let total: f64 = parts.iter().map(|p| p.0).sum();
    assert!((total / c.mass - 1.0).abs() < 1e-12);
    let zc = parts.iter().map(|p| p.0 * p.1[2]).sum::<f64>() / total;
    let mut inertia = [0.0; 3];
    for (m, [x, y, z], own) in &parts {
        let dz = z - zc;
        inertia[0] += own[0] + m * (y * y + dz * dz);
        inertia[1] += own[1] + m * (x * x + dz * dz);
        inertia[2] += own[2] + m * (x * x + y * y);
    }
    for (k, (file, estimate)) in c.inertia.iter().zip(inertia).enumerate() {
        assert!(
            (file / estimate - 1.0).abs() < 5e-4,
            "axis {k}: file {file} vs estimate {estimate}"
        );
    }
    // the c.g. 0.719 m above the floor puts the floor about 1.03 m above rail, as the file says
    assert!(
        (c.cg_height - zc - 1.031).abs() < 1e-3,
        "floor at {}",
        c.cg_height - zc
    );
}

#[test]
fn missing_key_is_named() {
    let text = edit(&shipped_text(), "rolling_radius", "");
    let e = parse(&text).unwrap_err();
    assert_eq!(e.key, "wheelset.rolling_radius", "{e}");
    assert!(e.to_string().contains("wagon.toml"), "{e}");
    assert!(e.line > 0, "{e}");
    // a whole missing section
    let text = shipped_text().replace("[side_bearing]", "[side_bearing_x]");
    let e = parse(&text).unwrap_err();
    assert!(e.to_string().contains("side_bearing"), "{e}");
}

#[test]
fn unknown_key_is_named_with_its_line() {
    let text = edit(&shipped_text(), "stop_stiffness", "stop_stiffnes = 50.0e6");
    let e = parse(&text).unwrap_err();
    assert_eq!(e.key, "adapter_pad.stop_stiffnes", "{e}");
    let line = text
        .lines()
        .position(|l| l.starts_with("stop_stiffnes"))
        .unwrap()
        + 1;
    assert_eq!(e.line, line, "{e}");
}

#[test]
fn unphysical_values_are_refused_by_key() {
    for (prefix, line, key) in [
        ("mass = 911.0", "mass = -911.0", "bolster.mass"),
        (
            "stiffness = [13.13e6",
            "stiffness = [13.13e6, 0.0, 175.1e6]",
            "adapter_pad.stiffness",
        ),
        (
            "coil_vertical_stiffness",
            "coil_vertical_stiffness = 0.0",
            "spring_nest.coil_vertical_stiffness",
        ),
        (
            "control_spring_installed_length",
            "control_spring_installed_length = 0.19",
            "friction_wedge.control_spring_installed_length",
        ),
        (
            "slope_angle_deg",
            "slope_angle_deg = 95.0",
            "friction_wedge.slope_angle_deg",
        ),
        (
            "slope_friction",
            "slope_friction = 0.9",
            "friction_wedge.slope_friction",
        ),
        ("gap = 0.0254", "gap = -0.001", "side_bearing.gap"),
        (
            "inertia = [91.6",
            "inertia = [91.6, 340.3, 1000.0]",
            "side_frame.inertia",
        ),
        (
            "yaw_friction",
            "yaw_friction = nan",
            "centre_plate.yaw_friction",
        ),
    ] {
        let text = edit(&shipped_text(), prefix, line);
        let e = parse(&text).unwrap_err();
        assert_eq!(e.key, key, "{e}");
        let at = text.lines().position(|l| l == line).unwrap() + 1;
        assert_eq!(e.line, at, "{e}");
    }
}
