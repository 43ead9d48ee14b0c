//! `contact-table`: the rigid wheel-rail contact geometry of a wheelset on a track, as CSV, from
//! SIMPACK profiles. The same code (`fmu_wagons::contact::geometry::ContactTable`) the wagon model
//! tabulates at start-up.

use anyhow::{bail, Context};
use fmu_wagons::contact::geometry::{
    equivalent_conicity, flange_contact_onset, secant_conicity, ContactTable, SearchSettings,
    TableSettings, TrackWheelset, WheelContact, WheelsetContact, WheelsetGeometry,
};
use fmu_wagons::contact::profile::read_profile;
use std::io::Write;
use std::path::PathBuf;

#[derive(clap::Args)]
pub struct Args {
    /// Wheel profile, SIMPACK .prw
    #[arg(long)]
    wheel: PathBuf,
    /// Rail profile, SIMPACK .prr
    #[arg(long)]
    rail: PathBuf,
    /// Track gauge between the gauge points (m)
    #[arg(long)]
    gauge: f64,
    /// Depth of the gauge point below the top of rail (m)
    #[arg(long)]
    gauge_depth: f64,
    /// Rail inclination to add to the rail profile (rad, positive tilting the head toward the
    /// track centre; 0 for a profile that already contains it)
    #[arg(long)]
    rail_inclination: f64,
    /// Distance between the flange backs of the two wheels (m)
    #[arg(long)]
    flange_back: f64,
    /// Rolling radius at the taping line (m)
    #[arg(long)]
    wheel_radius: f64,
    /// Distance from the flange back to the wheel profile's y = 0, the taping line (m); 0.070 is
    /// S1002's (EN 13715), which the Manchester profile places at y = -70 mm
    #[arg(long, default_value_t = 0.070)]
    taping_line_offset: f64,
    /// Largest lateral shift (m); the table runs from -y-max to +y-max
    #[arg(long)]
    y_max: f64,
    /// Lateral step (m)
    #[arg(long)]
    dy: f64,
    /// Yaw angle of the wheelset (rad)
    #[arg(long, default_value_t = 0.0)]
    yaw: f64,
    /// A second gap minimum within this distance (m) counts as a second contact point
    #[arg(long, default_value_t = 1.0e-4)]
    two_point_tolerance: f64,
    /// Sampling step of the gap along the wheel profile before refinement (m)
    #[arg(long, default_value_t = 2.0e-4)]
    wheel_step: f64,
    /// Draw the rolling-radius difference and the contact angles against y to this PNG file
    #[arg(long)]
    plot: Option<PathBuf>,
}

pub fn run(args: Args) -> anyhow::Result<()> {
    let wheel = read_profile(&args.wheel)?;
    let rail = read_profile(&args.rail)?;
    let dims = TrackWheelset {
        gauge: args.gauge,
        gauge_depth: args.gauge_depth,
        rail_inclination: args.rail_inclination,
        flange_back_distance: args.flange_back,
        flange_back_to_taping_line: args.taping_line_offset,
        nominal_radius: args.wheel_radius,
    };
    let search = SearchSettings {
        wheel_step: args.wheel_step,
        two_point_tolerance: args.two_point_tolerance,
        // the merge depth only raises the gap of shallow second points (the wheelset model's
        // continuity); the table tool keeps the library's recommended value
        ..SearchSettings::default()
    };
    let geometry = WheelsetGeometry::new(&wheel, &rail, dims, search)?;
    if !args.dy.is_finite() || args.dy <= 0.0 || !args.y_max.is_finite() || args.y_max <= 0.0 {
        bail!(
            "--dy and --y-max must be positive (got dy = {}, y-max = {})",
            args.dy,
            args.y_max
        );
    }
    let n = (args.y_max / args.dy).round();
    if (n * args.dy - args.y_max).abs() > 1e-9 {
        bail!(
            "--y-max {} is not a whole multiple of --dy {}",
            args.y_max,
            args.dy
        );
    }
    let table = ContactTable::build(
        &geometry,
        TableSettings {
            y_max: args.y_max,
            dy: args.dy,
            yaw_max: 0.0,
            yaw_nodes: 1,
            jump: TableSettings::default().jump,
        },
    )
    .context("solving the contact geometry")?;
    // yaw: the table's single row is at yaw 0; for a yawed table solve the rows directly
    let rows: Vec<WheelsetContact> = if args.yaw == 0.0 {
        (0..table.y_nodes().count())
            .map(|i| *table.node(i, 0))
            .collect()
    } else {
        let mut out = Vec::new();
        let mut roll = 0.0;
        for y in table.y_nodes() {
            let c = geometry.solve(y, args.yaw, roll)?;
            roll = c.roll;
            out.push(c);
        }
        out
    };

    let stdout = std::io::stdout();
    let mut w = std::io::BufWriter::new(stdout.lock());
    writeln!(
        w,
        "y,roll,left.contact_y,left.contact_angle,left.rolling_radius,left.points,right.contact_y,right.contact_angle,right.rolling_radius,right.points"
    )?;
    for c in &rows {
        let cols = |wc: &WheelContact| {
            let p = wc.main();
            format!(
                "{},{},{},{}",
                p.y, p.contact_angle, p.rolling_radius, wc.count
            )
        };
        writeln!(w, "{},{},{},{}", c.y, c.roll, cols(&c.left), cols(&c.right))?;
    }
    let amplitude = 0.003;
    if args.y_max >= amplitude && args.yaw == 0.0 {
        writeln!(
            w,
            "# equivalent conicity at 3 mm: {:.4} (harmonic linearisation: first harmonic of delta_r(y)/2 over y = 3 mm sin(theta), delta_r of the touching points); secant delta_r(3 mm)/(2*3 mm) = {:.4}",
            equivalent_conicity(&table, amplitude),
            secant_conicity(&table, amplitude)
        )?;
    } else {
        writeln!(
            w,
            "# equivalent conicity at 3 mm: not computed (needs --y-max >= 0.003 and --yaw 0)"
        )?;
    }
    let onset = flange_contact_onset(
        &geometry,
        args.yaw,
        1.0,
        args.y_max,
        args.dy.min(2.5e-4),
        1e-6,
        false,
    )?;
    let near = flange_contact_onset(
        &geometry,
        args.yaw,
        1.0,
        args.y_max,
        args.dy.min(2.5e-4),
        1e-6,
        true,
    )?;
    match (onset, near) {
        (Some(a), Some(b)) => writeln!(
            w,
            "# flange contact (left wheel, contact angle > 1 rad) from y = {a:.6} m; within the two-point tolerance from y = {b:.6} m"
        )?,
        _ => writeln!(w, "# flange contact (contact angle > 1 rad): none up to y-max")?,
    }
    w.flush()?;
    if let Some(path) = &args.plot {
        plot(path, &rows).with_context(|| format!("drawing {}", path.display()))?;
    }
    Ok(())
}

/// Registers DejaVu Sans (embedded by the `dejavu` crate, so a fresh machine without system
/// fonts still gets labelled plots) as the plot's sans-serif font.
fn register_font() -> bool {
    plotters::style::register_font(
        "sans-serif",
        plotters::style::FontStyle::Normal,
        dejavu::sans::regular(),
    )
    .is_ok()
}

fn plot(path: &std::path::Path, rows: &[WheelsetContact]) -> anyhow::Result<()> {
    use plotters::prelude::*;
    let labels = register_font();
    if !labels {
        eprintln!("warning: the embedded font could not be registered; the plot has no labels");
    }
    let root = BitMapBackend::new(path, (1000, 800)).into_drawing_area();
    root.fill(&WHITE)?;
    let (top, bottom) = root.split_vertically(400);
    let ys: Vec<f64> = rows.iter().map(|c| c.y * 1e3).collect();
    let (y0, y1) = (ys[0], ys[ys.len() - 1]);
    let dr: Vec<f64> = rows
        .iter()
        .map(|c| c.rolling_radius_difference() * 1e3)
        .collect();
    let (dmin, dmax) = dr
        .iter()
        .fold((f64::MAX, f64::MIN), |a, &v| (a.0.min(v), a.1.max(v)));
    let pad = 0.05 * (dmax - dmin).max(1e-3);
    let font = ("sans-serif", 18);
    {
        let mut b = ChartBuilder::on(&top);
        b.margin(15).x_label_area_size(40).y_label_area_size(70);
        if labels {
            b.caption("rolling-radius difference r_left - r_right", font);
        }
        let mut chart = b.build_cartesian_2d(y0..y1, (dmin - pad)..(dmax + pad))?;
        if labels {
            chart
                .configure_mesh()
                .x_desc("lateral shift y (mm)")
                .y_desc("delta r (mm)")
                .draw()?;
        }
        chart.draw_series(LineSeries::new(
            ys.iter().copied().zip(dr.iter().copied()),
            BLUE.stroke_width(2),
        ))?;
    }
    {
        let la: Vec<f64> = rows.iter().map(|c| c.left.main().contact_angle).collect();
        let ra: Vec<f64> = rows.iter().map(|c| c.right.main().contact_angle).collect();
        let amax = la.iter().chain(&ra).fold(0.0f64, |a, &v| a.max(v));
        let mut b = ChartBuilder::on(&bottom);
        b.margin(15).x_label_area_size(40).y_label_area_size(70);
        if labels {
            b.caption("contact angle (point with the larger angle)", font);
        }
        let mut chart = b.build_cartesian_2d(y0..y1, 0.0..(amax * 1.05).max(0.1))?;
        if labels {
            chart
                .configure_mesh()
                .x_desc("lateral shift y (mm)")
                .y_desc("contact angle (rad)")
                .draw()?;
        }
        let left = chart.draw_series(LineSeries::new(
            ys.iter().copied().zip(la),
            RED.stroke_width(2),
        ))?;
        if labels {
            left.label("left")
                .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], RED));
        }
        let right = chart.draw_series(LineSeries::new(
            ys.iter().copied().zip(ra),
            GREEN.stroke_width(2),
        ))?;
        if labels {
            right
                .label("right")
                .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], GREEN));
            chart
                .configure_series_labels()
                .background_style(WHITE)
                .border_style(BLACK)
                .position(SeriesLabelPosition::UpperLeft)
                .draw()?;
        }
    }
    root.present()?;
    Ok(())
}
