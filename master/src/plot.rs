//! The study's plots: PNG through plotters' bitmap backend, labels in DejaVu Sans embedded by
//! the `dejavu` crate (no system font or fontconfig needed on a fresh machine).
//!
//! * `speed_wagon120.png`: the speed of wagon 120 against its position, every run (the seed's
//!   Figure 4);
//! * `yq_wagon120.png`, `yq_wagon118.png`: `YQ2m` of the outer wheel of the wagon's leading
//!   wheelset, one panel per curve zoomed on it (Figures 5 and 6; the windows from the
//!   wheelset's curvature column, with a margin); without a curve in the run, both wheels over
//!   the whole run;
//! * `boundary_forces.png`: the boundary coupler forces (couplers 120 and 116) against time.

use std::path::Path;

use anyhow::{anyhow, Context as _, Result};
use plotters::coord::Shift;
use plotters::prelude::*;

use crate::output::num;
use crate::report::{curves, SeedStudy, Series, WagonSeries, PLOTTED_WAGONS};
use crate::study::StudyRun;

/// Run colours, in run order (cycled beyond).
const COLORS: [RGBColor; 8] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(148, 103, 189),
    RGBColor(255, 127, 14),
    RGBColor(23, 190, 207),
    RGBColor(140, 86, 75),
    RGBColor(0, 0, 0),
];

/// Pixels: the width of a plot and the height of one panel.
const WIDTH: u32 = 1200;
const PANEL_HEIGHT: u32 = 500;

/// Pixels: the legend's column at the right of each panel, outside the plotting area, so that
/// it hides no data.
const LEGEND_WIDTH: u32 = 300;

/// The line width of run `i` of `n`, px: 4 for the first down to 1 for the last, so that where
/// the runs overlap the later (finer-step) ones, drawn on top and thinner, leave the earlier
/// ones visible beside them.
fn run_width(i: usize, n: usize) -> u32 {
    let n = n.max(1);
    1 + (3 * (n - 1 - i.min(n - 1)) / (n - 1).max(1)) as u32
}

/// The margin around a curve's window in the Y/Q panels, as a fraction of its length.
const CURVE_MARGIN: f64 = 0.1;

/// One line of a panel.
struct Line {
    label: String,
    color: RGBColor,
    width: u32,
    points: Vec<(f64, f64)>,
}

/// One panel: its caption, axis labels and lines; `y_include`: values the y range must show
/// (with a labelled horizontal line each).
struct Panel {
    caption: String,
    x_desc: String,
    y_desc: String,
    lines: Vec<Line>,
    y_lines: Vec<(f64, String)>,
}

/// Draws every plot into `dir`; returns (title, file name) of each plot written, for the
/// report, and the error that stopped the rest, if one did (the plots before it are kept).
pub fn draw_all(dir: &Path, runs: &[StudyRun]) -> (Vec<(String, String)>, Option<anyhow::Error>) {
    let mut written = Vec::new();
    let error = draw_each(dir, runs, &mut written).err();
    (written, error)
}

fn draw_each(dir: &Path, runs: &[StudyRun], written: &mut Vec<(String, String)>) -> Result<()> {
    let done: Vec<(&str, &Series)> = runs
        .iter()
        .filter_map(|r| {
            r.outcome
                .as_ref()
                .ok()
                .map(|(_, s)| (r.plan.label.as_str(), s))
        })
        .collect();
    if done.is_empty() {
        return Ok(());
    }
    register_font()?;
    let seed = SeedStudy::load()?;
    let mut draw = |title: &str, file: &str, panels: Vec<Panel>| -> Result<()> {
        let path = dir.join(file);
        draw_panels(&path, &panels).with_context(|| format!("drawing {}", path.display()))?;
        written.push((title.to_string(), file.to_string()));
        Ok(())
    };

    let color = |i: usize| COLORS[i % COLORS.len()];
    // One line per run, its points taken from the run's series.
    let run_lines = |points: &dyn Fn(&Series) -> Vec<(f64, f64)>| -> Vec<Line> {
        done.iter()
            .enumerate()
            .map(|(i, (label, s))| Line {
                label: label.to_string(),
                color: color(i),
                width: run_width(i, done.len()),
                points: points(s),
            })
            .collect()
    };
    // Figure 4.
    let speed = Panel {
        caption: "Speed of wagon 120 against its position".into(),
        x_desc: "position of wagon 120 (carbody centre), s (m)".into(),
        y_desc: "speed of wagon 120, v (m/s)".into(),
        lines: run_lines(&|s| {
            s.front_s
                .iter()
                .copied()
                .zip(s.front_v.iter().copied())
                .collect()
        }),
        y_lines: vec![],
    };
    draw(
        "Speed of wagon 120 against position (the seed's Figure 4)",
        "speed_wagon120.png",
        vec![speed],
    )?;

    // Figures 5 and 6.
    let limit = (
        seed.limits.yq_limit,
        format!("limit {}", num(seed.limits.yq_limit)),
    );
    for (k, figure) in PLOTTED_WAGONS.iter().zip(["5", "6"]) {
        let panels = yq_panels(*k, &done, &limit)?;
        draw(
            &format!(
                "YQ2m of the outer wheel of wagon {k}'s leading wheelset in each curve (the seed's Figure {figure})"
            ),
            &format!("yq_wagon{k}.png"),
            panels,
        )?;
    }

    // Boundary forces.
    let force_panel = |front: bool| Panel {
        caption: if front {
            "Boundary force at the front of the group (coupler 120)".into()
        } else {
            "Boundary force at the rear of the group (coupler 116)".into()
        },
        x_desc: "time, t (s)".into(),
        y_desc: "coupler force, tension positive (kN)".into(),
        lines: run_lines(&|s| {
            s.time
                .iter()
                .zip(if front { &s.front_force } else { &s.rear_force })
                .map(|(&t, &f)| (t, f / 1e3))
                .collect()
        }),
        y_lines: vec![],
    };
    draw(
        "Boundary coupler forces against time",
        "boundary_forces.png",
        vec![force_panel(true), force_panel(false)],
    )?;
    Ok(())
}

/// The Y/Q panels of wagon `k`: one per curve (the union of the runs' windows, in position),
/// or one over the whole run with both wheels when no run entered a curve.
fn yq_panels(k: u32, done: &[(&str, &Series)], limit: &(f64, String)) -> Result<Vec<Panel>> {
    let color = |i: usize| COLORS[i % COLORS.len()];
    let wagon = |s: &Series| -> Result<WagonSeries> {
        s.wagon(k)
            .cloned()
            .ok_or_else(|| anyhow!("the study's series lack wagon {k}"))
    };
    // Per curve index: the position window and the sign.
    let mut windows: Vec<(f64, f64, i8)> = Vec::new();
    for (_, s) in done {
        let w = wagon(s)?;
        for (i, c) in curves(&w.curvature).iter().enumerate() {
            let (lo, hi) = (w.s[c.first], w.s[c.last]);
            match windows.get_mut(i) {
                Some(win) => {
                    win.0 = win.0.min(lo);
                    win.1 = win.1.max(hi);
                }
                None => windows.push((lo, hi, c.sign)),
            }
        }
    }
    let y_desc = "YQ2m of the outer wheel (-)".to_string();
    let x_desc = format!("position of wagon {k} (carbody centre), s (m)");
    if windows.is_empty() {
        let mut lines = Vec::new();
        for (i, (label, s)) in done.iter().enumerate() {
            let w = wagon(s)?;
            // The left wheel in a lighter shade of the run's colour.
            for (side, ys, c) in [
                ("right", &w.right, color(i)),
                ("left", &w.left, lighter(color(i))),
            ] {
                lines.push(Line {
                    label: format!("{label}, {side} wheel"),
                    color: c,
                    width: run_width(i, done.len()),
                    points: w.s.iter().copied().zip(ys.iter().copied()).collect(),
                });
            }
        }
        return Ok(vec![Panel {
            caption: format!(
                "Wagon {k}, leading wheelset: no curve entered in the run, both wheels"
            ),
            x_desc,
            y_desc: "YQ2m (-)".into(),
            lines,
            y_lines: vec![limit.clone()],
        }]);
    }
    let mut panels = Vec::new();
    for (n, &(lo, hi, sign)) in windows.iter().enumerate() {
        let margin = CURVE_MARGIN * (hi - lo).max(1.0);
        let (x0, x1) = (lo - margin, hi + margin);
        let mut lines = Vec::new();
        for (i, (label, s)) in done.iter().enumerate() {
            let w = wagon(s)?;
            let outer = if sign > 0 { &w.right } else { &w.left };
            lines.push(Line {
                label: label.to_string(),
                color: color(i),
                width: run_width(i, done.len()),
                points: w
                    .s
                    .iter()
                    .zip(outer)
                    .filter(|(&x, _)| x >= x0 && x <= x1)
                    .map(|(&x, &y)| (x, y))
                    .collect(),
            });
        }
        panels.push(Panel {
            caption: format!(
                "Wagon {k}, curve {} ({}-hand; outer wheel: {})",
                n + 1,
                if sign > 0 { "left" } else { "right" },
                if sign > 0 { "right" } else { "left" }
            ),
            x_desc: x_desc.clone(),
            y_desc: y_desc.clone(),
            lines,
            y_lines: vec![limit.clone()],
        });
    }
    Ok(panels)
}

/// `c` halfway to white.
fn lighter(c: RGBColor) -> RGBColor {
    let half = |v: u8| v + (255 - v) / 2;
    RGBColor(half(c.0), half(c.1), half(c.2))
}

/// Registers DejaVu Sans (embedded) as the plots' sans-serif font.
fn register_font() -> Result<()> {
    plotters::style::register_font(
        "sans-serif",
        plotters::style::FontStyle::Normal,
        dejavu::sans::regular(),
    )
    .map_err(|_| anyhow!("the embedded DejaVu Sans font could not be registered for the plots"))
}

fn draw_panels(path: &Path, panels: &[Panel]) -> Result<()> {
    let height = PANEL_HEIGHT * panels.len().max(1) as u32;
    let root = BitMapBackend::new(path, (WIDTH, height)).into_drawing_area();
    root.fill(&WHITE)?;
    let areas = root.split_evenly((panels.len().max(1), 1));
    for (area, panel) in areas.iter().zip(panels) {
        draw_panel(area, panel)?;
    }
    root.present()?;
    Ok(())
}

/// The range of `values` with 5 % padding (1 around a single value).
fn padded(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (lo, hi) = values
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
            (a.min(v), b.max(v))
        });
    if !lo.is_finite() {
        return (0.0, 1.0);
    }
    let pad = if hi > lo { 0.05 * (hi - lo) } else { 1.0 };
    (lo - pad, hi + pad)
}

fn draw_panel(area: &DrawingArea<BitMapBackend<'_>, Shift>, p: &Panel) -> Result<()> {
    let (x0, x1) = padded(p.lines.iter().flat_map(|l| l.points.iter().map(|q| q.0)));
    let (y0, y1) = padded(
        p.lines
            .iter()
            .flat_map(|l| l.points.iter().map(|q| q.1))
            .chain(p.y_lines.iter().map(|l| l.0)),
    );
    let (width, _) = area.dim_in_pixel();
    let (plot_area, legend_area) = area.split_horizontally(width.saturating_sub(LEGEND_WIDTH));
    let mut chart = ChartBuilder::on(&plot_area)
        .caption(&p.caption, ("sans-serif", 22))
        .margin(15)
        .x_label_area_size(45)
        .y_label_area_size(80)
        .build_cartesian_2d(x0..x1, y0..y1)?;
    chart
        .configure_mesh()
        .x_desc(p.x_desc.as_str())
        .y_desc(p.y_desc.as_str())
        .label_style(("sans-serif", 15))
        .axis_desc_style(("sans-serif", 17))
        .draw()?;
    for l in &p.lines {
        chart.draw_series(LineSeries::new(
            l.points.iter().copied(),
            l.color.stroke_width(l.width),
        ))?;
    }
    let grey = RGBColor(90, 90, 90);
    for (y, _) in &p.y_lines {
        chart.draw_series(DashedLineSeries::new(
            [(x0, *y), (x1, *y)],
            8,
            6,
            grey.stroke_width(1),
        ))?;
    }
    // The legend in its own column: a sample of each line (its width; the limits dashed).
    // Rows of 22 px, closer (and a smaller font) when many lines must fit the panel's height.
    let top = 50;
    let entries = (p.lines.len() + p.y_lines.len()).max(1) as i32;
    let (_, height) = legend_area.dim_in_pixel();
    let row = ((height as i32 - top - 10) / entries).clamp(8, 22);
    let font = ("sans-serif", (row - 4).min(15)).into_font().color(&BLACK);
    for (j, l) in p.lines.iter().enumerate() {
        let y = top + row * j as i32;
        legend_area.draw(&PathElement::new(
            vec![(10, y), (40, y)],
            l.color.stroke_width(l.width),
        ))?;
        legend_area.draw(&Text::new(
            l.label.as_str(),
            (48, y - row / 2 + 3),
            font.clone(),
        ))?;
    }
    for (j, (_, label)) in p.y_lines.iter().enumerate() {
        let y = top + row * (p.lines.len() + j) as i32;
        for x in [10, 24] {
            legend_area.draw(&PathElement::new(vec![(x, y), (x + 8, y)], grey))?;
        }
        legend_area.draw(&Text::new(
            label.as_str(),
            (48, y - row / 2 + 3),
            font.clone(),
        ))?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::report::tests::made_up;
    use crate::strategy::Strategy;

    #[test]
    fn the_legend_hides_no_data_and_later_runs_are_thinner() {
        // A line through the plotting area's upper right corner, where a legend inside the
        // plot would sit: its colour must show there.
        let color = RGBColor(214, 39, 40);
        let panel = Panel {
            caption: "test".into(),
            x_desc: "x".into(),
            y_desc: "y".into(),
            lines: vec![Line {
                label: "a run with a long label".into(),
                color,
                width: 3,
                points: (0..=100).map(|i| (i as f64, i as f64)).collect(),
            }],
            y_lines: vec![(50.0, "limit".into())],
        };
        let (w, h) = (WIDTH, PANEL_HEIGHT);
        let mut buf = vec![255u8; (w * h * 3) as usize];
        {
            let root = BitMapBackend::with_buffer(&mut buf, (w, h)).into_drawing_area();
            register_font().unwrap();
            draw_panel(&root, &panel).unwrap();
            root.present().unwrap();
        }
        let is_line = |x: u32, y: u32| {
            let k = ((y * w + x) * 3) as usize;
            buf[k..k + 3] == [color.0, color.1, color.2]
        };
        let plot_right = w - LEGEND_WIDTH;
        // The upper right eighth of the plotting area (inside its margins).
        let corner = (plot_right - 200..plot_right - 20)
            .flat_map(|x| (45..130).map(move |y| (x, y)))
            .filter(|&(x, y)| is_line(x, y))
            .count();
        assert!(
            corner > 100,
            "the line is hidden in the upper right corner: {corner} px"
        );
        // The legend's sample, right of the plotting area.
        assert!((plot_right..w).any(|x| (0..h).any(|y| is_line(x, y))));

        assert_eq!(
            (0..6).map(|i| run_width(i, 6)).collect::<Vec<_>>(),
            [4, 3, 2, 2, 1, 1]
        );
        assert_eq!(run_width(0, 1), 1);
    }

    #[test]
    fn a_long_legend_fits_its_panel() {
        // 24 lines (12 runs, both wheels) and the limit: the last line's sample still shows.
        let last = RGBColor(1, 2, 3);
        let lines = (0..24)
            .map(|i| Line {
                label: format!("d-2.5e-5-coupler_line, wheel {i}"),
                color: if i == 23 { last } else { COLORS[0] },
                width: 2,
                points: vec![(0.0, i as f64), (1.0, i as f64)],
            })
            .collect();
        let panel = Panel {
            caption: "test".into(),
            x_desc: "x".into(),
            y_desc: "y".into(),
            lines,
            y_lines: vec![(0.8, "limit 0.8".into())],
        };
        let (w, h) = (WIDTH, PANEL_HEIGHT);
        let mut buf = vec![255u8; (w * h * 3) as usize];
        {
            let root = BitMapBackend::with_buffer(&mut buf, (w, h)).into_drawing_area();
            register_font().unwrap();
            draw_panel(&root, &panel).unwrap();
            root.present().unwrap();
        }
        // Above the panel's bottom edge, where anything drawn below it would be squashed.
        let shown = (w - LEGEND_WIDTH..w).any(|x| {
            (0..h - 5).any(|y| {
                let k = ((y * w + x) * 3) as usize;
                buf[k..k + 3] == [last.0, last.1, last.2]
            })
        });
        assert!(shown, "the 24th legend entry is outside the panel");
    }

    #[test]
    fn the_plots_written_before_a_failure_are_returned() {
        let dir = tempfile::tempdir().unwrap();
        // A folder where the second plot should go: it cannot be written.
        std::fs::create_dir(dir.path().join("yq_wagon120.png")).unwrap();
        let runs = [made_up("b", Strategy::B, 1e-3, 0.0, 0.0, [0.5, 0.45])];
        let (written, error) = draw_all(dir.path(), &runs);
        let files: Vec<&str> = written.iter().map(|(_, f)| f.as_str()).collect();
        assert_eq!(files, ["speed_wagon120.png"]);
        assert!(dir.path().join("speed_wagon120.png").is_file());
        let e = format!("{:#}", error.unwrap());
        assert!(e.contains("yq_wagon120.png"), "{e}");
    }
}
