//! `cargo run --release -p tools -- <command>`: the packer, the contact tools and the wagon statics.

use clap::{Parser, Subcommand};

mod contact_table;
mod creep_curve;
mod package;
mod wagon_statics;

#[derive(Parser)]
#[command(
    name = "tools",
    about = "railcosim tools: FMU packer, wheel-rail contact tables and creep curves"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Build the thin FMU crates and pack target/fmu/*.fmu (test FMUs into target/fmu-test/).
    Package(package::Args),
    /// Print the contact geometry table of a wheelset on a track as CSV.
    ContactTable(contact_table::Args),
    /// Print a creep-force curve as CSV.
    CreepCurve(creep_curve::Args),
    /// Solve the wagon group's static equilibrium on tangent track: CSV of the 32 wheel loads,
    /// then the pad and spring deflections as comment lines.
    WagonStatics(wagon_statics::Args),
}

fn main() -> anyhow::Result<()> {
    match Cli::parse().command {
        Command::Package(a) => package::run(a),
        Command::ContactTable(a) => contact_table::run(a),
        Command::CreepCurve(a) => creep_curve::run(a),
        Command::WagonStatics(a) => wagon_statics::run(a),
    }
}
