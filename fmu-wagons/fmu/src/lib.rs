//! WagonGroup.so: the FMI 2.0 Co-Simulation symbols for the wagon-group model
//! [`fmu_wagons::WagonGroupModel`].
#![allow(non_snake_case)]
model_description::export_fmu!(fmu_wagons::WagonGroupModel);
