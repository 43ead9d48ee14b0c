//! `tools wagon-statics`: the group's static equilibrium on tangent track, as a dynamicist
//! checks a new vehicle model first: the 32 wheel loads, then the pad and spring deflections.

use std::path::PathBuf;

use anyhow::Context;
use clap::Args as ClapArgs;
use fmu_wagons::group::WagonGroup;

#[derive(ClapArgs)]
pub struct Args {
    /// Lateral offset of every carbody's centre of mass from its centreline, m (left +).
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    lateral_cg_offset: f64,
    /// Wagon data file.
    #[arg(long, default_value = "fmu-wagons/resources/wagon.toml")]
    wagon: PathBuf,
    /// Train scenario (route, gear, resistances).
    #[arg(long, default_value = "fmu-ltd/resources/train4.toml")]
    scenario: PathBuf,
    /// Arc length of wagon 120's centre, m (on tangent track).
    #[arg(long, default_value_t = 25_000.0)]
    position: f64,
    /// Rolling speed, m/s.
    #[arg(long, default_value_t = 5.0)]
    speed: f64,
}

pub fn run(a: Args) -> anyhow::Result<()> {
    if !a.lateral_cg_offset.is_finite() {
        anyhow::bail!("--lateral-cg-offset must be a finite length in m");
    }
    let (mut g, solver) =
        WagonGroup::load(&a.wagon, &a.scenario).context("loading the wagon group")?;
    if g.route().curvature(a.position) != 0.0 {
        anyhow::bail!("--position {} m is not on tangent track", a.position);
    }
    g.offset_carbody_mass(a.lateral_cg_offset);
    let st = g
        .quasi_static(a.position, a.speed, &solver)
        .context("solving the static equilibrium")?;
    println!("wagon,axle,side,Q");
    for (k, w) in g.wheel_forces.iter().enumerate() {
        let wagon = g.front_wagon - k / 4;
        for (side, wheel) in ["left", "right"].iter().zip(&w.wheels) {
            println!("{wagon},{},{side},{}", k % 4 + 1, wheel.vertical);
        }
    }
    println!(
        "# static solve: {} Newton iterations, residual {:.1e} g, common acceleration {:.4e} m/s^2",
        st.iterations, st.residual, st.acceleration
    );
    println!("# deflections (m, x y z in the element's axes; z < 0 compressed)");
    for (name, d) in g.deflections() {
        println!("# {name}: {:.6} {:.6} {:.6}", d.x, d.y, d.z);
    }
    Ok(())
}
