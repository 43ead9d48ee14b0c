//! Compiles the variadic FMU logger callback (`src/fmu_logger.c`, see there why it is C).
fn main() {
    println!("cargo:rerun-if-changed=src/fmu_logger.c");
    cc::Build::new()
        .file("src/fmu_logger.c")
        .warnings(true)
        .compile("railcosim_fmu_logger");
}
