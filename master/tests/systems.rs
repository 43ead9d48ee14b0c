//! The committed systems in master/systems/ read and validate with the master's SSP reader.

use std::path::Path;

use master::ssp::{ConnectorType, ParameterValue, SystemDescription};

fn open(name: &str) -> SystemDescription {
    SystemDescription::open(
        &Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("systems")
            .join(name),
    )
    .unwrap()
}

#[test]
fn stepper_chain_reads() {
    let s = open("stepper_chain.ssd");
    assert_eq!(s.name, "stepper_chain");
    let names: Vec<&str> = s.components.iter().map(|c| c.name.as_str()).collect();
    assert_eq!(names, ["A", "B"], "Gauss-Seidel order = document order");
    assert!(s.components[0]
        .path
        .ends_with("target/fmu-test/Stepper.fmu"));
    assert_eq!(s.connections.len(), 1);
    let mode = s.components[0].connector("mode").unwrap();
    assert_eq!(mode.ty, ConnectorType::Enumeration("Mode".into()));
}

#[test]
fn strategy_d_couples_train_and_wagon_group_per_design() {
    let s = open("strategy_d.ssd");
    let names: Vec<&str> = s.components.iter().map(|c| c.name.as_str()).collect();
    assert_eq!(
        names,
        ["train", "wagons"],
        "TrainLTD is stepped first (DESIGN.md data flow)"
    );
    assert_eq!(
        s.connections.len(),
        10,
        "4 kinematic outputs of the group, 6 boundary outputs of the train"
    );
    let fed: Vec<(&str, &str)> = s
        .connections
        .iter()
        .map(|c| (c.end_element.as_str(), c.end_connector.as_str()))
        .collect();
    for input in [
        "group.front.s",
        "group.front.v",
        "group.rear.s",
        "group.rear.v",
    ] {
        assert!(fed.contains(&("train", input)), "{input}");
    }
    for input in [
        "front.force",
        "rear.force",
        "front.neighbour.s",
        "rear.neighbour.s",
        "front.neighbour.y",
        "rear.neighbour.y",
    ] {
        assert!(fed.contains(&("wagons", input)), "{input}");
    }
    assert_eq!(
        s.components[0].parameters[0].value,
        ParameterValue::Boolean(true)
    );
    assert_eq!(
        s.components[1].parameters[0].value,
        ParameterValue::Enumeration("external".into())
    );
}

#[test]
fn every_bound_parameter_of_the_committed_systems_has_a_connector() {
    // SSP 1.0 applies a ParameterBinding's values to the component's connectors of the same
    // name: a value without a parameter connector may be dropped by another SSP tool, which
    // would then run a different system than railcosim.
    for file in ["stepper_chain.ssd", "strategy_d.ssd"] {
        let s = open(file);
        for c in &s.components {
            for p in &c.parameters {
                let k = c.connector(&p.name).unwrap_or_else(|| {
                    panic!(
                        "{file}: component {}: parameter {:?} (line {}) has no connector",
                        c.name, p.name, p.line
                    )
                });
                assert_eq!(
                    k.kind.as_str(),
                    "parameter",
                    "{file}: {}.{}",
                    c.name,
                    p.name
                );
            }
        }
    }
}

#[test]
fn every_unit_the_committed_systems_use_is_defined_in_ssd_units() {
    // SSP 1.0: a connector's unit names a unit of the root ssd:Units.
    let mut used = 0;
    for file in ["stepper_chain.ssd", "strategy_d.ssd"] {
        let s = open(file);
        for c in &s.components {
            for k in &c.connectors {
                if let Some(u) = &k.unit {
                    used += 1;
                    assert!(
                        s.unit(u).is_some(),
                        "{file}: {}.{}: unit {u:?} is not in ssd:Units",
                        c.name,
                        k.name
                    );
                }
            }
        }
    }
    assert!(
        used >= 20,
        "strategy_d's connectors carry their units ({used})"
    );
    let s = open("strategy_d.ssd");
    let n = s.unit("N").unwrap();
    assert_eq!(
        (n.exponents, n.factor, n.offset),
        ([1, 1, -2, 0, 0, 0, 0, 0], 1.0, 0.0)
    );
}
