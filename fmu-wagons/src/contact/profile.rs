//! Reader for SIMPACK wheel and rail profile files (`.prw`, `.prr`).
//!
//! The file layout: a `header.begin` … `header.end` block (with `type = 0` for a rail, `1` for a
//! wheel) and a `spline.begin` … `spline.end` block holding the processing keys and, between
//! `point.begin` and `point.end`, one point per line: `y z [weight]` in the file's length unit.
//! `!` starts a comment anywhere on a line, also inside the point block.
//!
//! The processing keys are applied in SIMPACK's order (the numbers in the files' own comments):
//! 1. `point.dist.min`: a point closer than this to the last kept point is dropped;
//! 2. `shift.y`, `shift.z`: added to every point;
//! 3. `rotate`: rotation about the x axis by `rotate / units.ang.f` rad,
//!    `(y, z) -> (y cos a - z sin a, y sin a + z cos a)`;
//! 4. `bound.y.min/max`: points with y outside `[min, max]` are dropped; `bound.z.min/max`: z is
//!    clipped to `[min, max]` (a point below or above is moved onto the bound, as CONTACT's reader
//!    of SIMPACK files does); each applied only where `min < max` (the usual `min = 1 > max = 0`
//!    means "no bound");
//! 5. `mirror.y`, `mirror.z`: `y -> -y`, `z -> -z`;
//! 6. `inversion`: the point order is reversed;
//! 7. `units.len.f` (length unit per metre, 1000 for mm): every coordinate is divided by it.
//!
//! Missing processing keys take their neutral value (no shift, no rotation, no bound, no mirror,
//! no inversion, unit factors 1 = metres and radians). A key given twice must have the same value.
//! `approx.smooth` (SIMPACK's smoothing spline) must be 0: the profile is interpolated, so a
//! non-zero value is refused rather than ignored; for the same reason a point weight (third
//! column) other than 1 is refused (weights act only through the smoothing). Other keys (`file`,
//! `comment`, …) are accepted and ignored: none of them moves a point.
//!
//! The result keeps SIMPACK's profile axes: `y` lateral, `z` pointing down, in metres. Mapping to
//! the project's axes (z up, wheel and rail placed on the track) is done by
//! [`crate::contact::geometry`].

use std::path::Path;

/// What a profile file describes (`type` in the header block).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ProfileKind {
    /// `type = 0`
    Rail,
    /// `type = 1`
    Wheel,
}

/// A processed profile: points in metres, SIMPACK profile axes (y lateral, z down), in the order
/// left after the processing steps.
#[derive(Debug, Clone, PartialEq)]
pub struct Profile {
    /// Rail or wheel, from the header.
    pub kind: ProfileKind,
    /// `[y, z]` in m, z down.
    pub points: Vec<[f64; 2]>,
    /// Where the profile came from (file path or the name given to [`parse_profile`]).
    pub source: String,
}

/// Errors of the profile reader; every variant names the file, and the line where there is one.
#[derive(Debug, thiserror::Error)]
pub enum ProfileError {
    #[error("cannot read profile file {file}: {source}")]
    Io {
        file: String,
        #[source]
        source: std::io::Error,
    },
    #[error("{file}:{line}: {message}")]
    Syntax {
        file: String,
        line: usize,
        message: String,
    },
    #[error("{file}: {message}")]
    Content { file: String, message: String },
}

/// Reads and processes a SIMPACK profile file.
pub fn read_profile(path: &Path) -> Result<Profile, ProfileError> {
    let name = path.display().to_string();
    let text = std::fs::read_to_string(path).map_err(|source| ProfileError::Io {
        file: name.clone(),
        source,
    })?;
    parse_profile(&text, &name)
}

/// The processing keys, in the file's own units.
#[derive(Debug, Clone)]
struct Processing {
    point_dist_min: f64,
    shift_y: f64,
    shift_z: f64,
    rotate: f64,
    bound_y: (f64, f64),
    bound_z: (f64, f64),
    mirror_y: bool,
    mirror_z: bool,
    inversion: bool,
    units_len_f: f64,
    units_ang_f: f64,
}

#[derive(PartialEq, Clone, Copy)]
enum Block {
    Outside,
    Header,
    Spline,
    Points,
}

/// Parses and processes the text of a SIMPACK profile file; `name` is used in error messages.
pub fn parse_profile(text: &str, name: &str) -> Result<Profile, ProfileError> {
    let syntax = |line: usize, message: String| ProfileError::Syntax {
        file: name.to_string(),
        line,
        message,
    };
    let mut block = Block::Outside;
    let mut kind: Option<ProfileKind> = None;
    // key -> (value text, line)
    let mut keys: Vec<(String, f64, usize)> = Vec::new();
    let mut raw: Vec<[f64; 2]> = Vec::new();
    let mut saw_points = false;
    let mut saw_point_end = false;

    for (index, full_line) in text.lines().enumerate() {
        let line_no = index + 1;
        let content = match full_line.find('!') {
            Some(p) => &full_line[..p],
            None => full_line,
        };
        let content = content.trim();
        if content.is_empty() {
            continue;
        }
        match (block, content) {
            (Block::Outside, "header.begin") => {
                block = Block::Header;
                continue;
            }
            (Block::Header, "header.end") => {
                block = Block::Outside;
                continue;
            }
            (Block::Outside, "spline.begin") => {
                block = Block::Spline;
                continue;
            }
            (Block::Spline, "spline.end") => {
                block = Block::Outside;
                continue;
            }
            (Block::Spline, "point.begin") => {
                if saw_points {
                    return Err(syntax(line_no, "second point.begin block".into()));
                }
                saw_points = true;
                block = Block::Points;
                continue;
            }
            (Block::Points, "point.end") => {
                saw_point_end = true;
                block = Block::Spline;
                continue;
            }
            _ => {}
        }
        match block {
            Block::Outside => {
                return Err(syntax(
                    line_no,
                    format!("unexpected '{content}' outside the header and spline blocks"),
                ));
            }
            Block::Points => {
                let fields: Vec<&str> = content.split_whitespace().collect();
                if fields.len() < 2 || fields.len() > 3 {
                    return Err(syntax(
                        line_no,
                        format!("a point line needs 'y z [weight]', found '{content}'"),
                    ));
                }
                let mut values = [0.0; 3];
                for (k, f) in fields.iter().enumerate() {
                    values[k] = parse_number(f).ok_or_else(|| {
                        syntax(
                            line_no,
                            format!("'{f}' is not a number in point line '{content}'"),
                        )
                    })?;
                }
                if fields.len() == 3 && values[2] != 1.0 {
                    return Err(syntax(
                        line_no,
                        format!(
                            "point weight {} in '{content}': weights act only through SIMPACK's \
                             smoothing spline (approx.smooth), which is not implemented; give \
                             weight 1 or none",
                            values[2]
                        ),
                    ));
                }
                raw.push([values[0], values[1]]);
            }
            Block::Header | Block::Spline => {
                let Some((key, value)) = content.split_once('=') else {
                    return Err(syntax(
                        line_no,
                        format!("expected 'key = value', found '{content}'"),
                    ));
                };
                let key = key.trim();
                let value = value.trim();
                if block == Block::Header {
                    if key == "type" {
                        kind = Some(match parse_number(value) {
                            Some(0.0) => ProfileKind::Rail,
                            Some(1.0) => ProfileKind::Wheel,
                            _ => {
                                return Err(syntax(
                                    line_no,
                                    format!(
                                        "header type = '{value}': expected 0 (rail) or 1 (wheel)"
                                    ),
                                ))
                            }
                        });
                    }
                    continue;
                }
                if key == "approx.smooth" {
                    let v = parse_number(value).ok_or_else(|| {
                        syntax(
                            line_no,
                            format!("approx.smooth = '{value}' is not a number"),
                        )
                    })?;
                    if v != 0.0 {
                        return Err(syntax(
                            line_no,
                            format!(
                                "approx.smooth = {v}: SIMPACK's smoothing spline is not \
                                 implemented (the profile is interpolated); smooth the points \
                                 beforehand and set approx.smooth = 0"
                            ),
                        ));
                    }
                    continue;
                }
                if !is_processing_key(key) {
                    continue;
                }
                let v = parse_number(value)
                    .ok_or_else(|| syntax(line_no, format!("{key} = '{value}' is not a number")))?;
                if let Some((_, old, old_line)) = keys.iter().find(|(k, _, _)| k == key) {
                    if *old != v {
                        return Err(syntax(
                            line_no,
                            format!("{key} = {v} contradicts {key} = {old} on line {old_line}"),
                        ));
                    }
                    continue;
                }
                keys.push((key.to_string(), v, line_no));
            }
        }
    }
    let content = |message: String| ProfileError::Content {
        file: name.to_string(),
        message,
    };
    if block != Block::Outside {
        return Err(content(
            "file ends inside a block (missing header.end, spline.end or point.end)".into(),
        ));
    }
    let kind = kind.ok_or_else(|| content("no 'type' in a header block".into()))?;
    if !saw_points || !saw_point_end {
        return Err(content("no point.begin … point.end block".into()));
    }
    let get = |key: &str, default: f64| {
        keys.iter()
            .find(|(k, _, _)| k == key)
            .map(|(_, v, l)| (*v, *l))
            .unwrap_or((default, 0))
    };
    let flag = |key: &str| -> Result<bool, ProfileError> {
        let (v, l) = get(key, 0.0);
        match v {
            0.0 => Ok(false),
            1.0 => Ok(true),
            _ => Err(syntax(l, format!("{key} = {v}: expected 0 or 1"))),
        }
    };
    let positive = |key: &str| -> Result<f64, ProfileError> {
        let (v, l) = get(key, 1.0);
        if v > 0.0 && v.is_finite() {
            Ok(v)
        } else {
            Err(syntax(
                l,
                format!("{key} = {v}: a unit factor must be positive"),
            ))
        }
    };
    let processing = Processing {
        point_dist_min: get("point.dist.min", 0.0).0,
        shift_y: get("shift.y", 0.0).0,
        shift_z: get("shift.z", 0.0).0,
        rotate: get("rotate", 0.0).0,
        bound_y: (get("bound.y.min", 1.0).0, get("bound.y.max", 0.0).0),
        bound_z: (get("bound.z.min", 1.0).0, get("bound.z.max", 0.0).0),
        mirror_y: flag("mirror.y")?,
        mirror_z: flag("mirror.z")?,
        inversion: flag("inversion")?,
        units_len_f: positive("units.len.f")?,
        units_ang_f: positive("units.ang.f")?,
    };
    let points = process(raw, &processing);
    if points.len() < 4 {
        return Err(content(format!(
            "{} points left after processing; a profile needs at least 4",
            points.len()
        )));
    }
    Ok(Profile {
        kind,
        points,
        source: name.to_string(),
    })
}

fn is_processing_key(key: &str) -> bool {
    matches!(
        key,
        "point.dist.min"
            | "shift.y"
            | "shift.z"
            | "rotate"
            | "bound.y.min"
            | "bound.y.max"
            | "bound.z.min"
            | "bound.z.max"
            | "mirror.y"
            | "mirror.z"
            | "inversion"
            | "units.len.f"
            | "units.ang.f"
    )
}

/// Parses a number as SIMPACK writes it (`+1.0e+03`, `-4.37E+01`, `1`).
fn parse_number(text: &str) -> Option<f64> {
    let t = text.trim();
    let t = t.strip_prefix('+').unwrap_or(t);
    t.parse::<f64>().ok().filter(|v| v.is_finite())
}

/// Applies the processing steps in SIMPACK's order.
fn process(raw: Vec<[f64; 2]>, p: &Processing) -> Vec<[f64; 2]> {
    // 1: minimum point distance
    let mut pts: Vec<[f64; 2]> = Vec::with_capacity(raw.len());
    for q in raw {
        if let Some(last) = pts.last() {
            if p.point_dist_min > 0.0 && (q[0] - last[0]).hypot(q[1] - last[1]) < p.point_dist_min {
                continue;
            }
        }
        pts.push(q);
    }
    // 2: shift
    for q in &mut pts {
        q[0] += p.shift_y;
        q[1] += p.shift_z;
    }
    // 3: rotation about x
    let angle = p.rotate / p.units_ang_f;
    if angle != 0.0 {
        let (s, c) = angle.sin_cos();
        for q in &mut pts {
            let (y, z) = (q[0], q[1]);
            q[0] = y * c - z * s;
            q[1] = y * s + z * c;
        }
    }
    // 4: bounds, only where min < max: y cuts (points outside are removed), z clips (values
    // outside are set to the bound)
    let (ymin, ymax) = p.bound_y;
    let (zmin, zmax) = p.bound_z;
    if ymin < ymax {
        pts.retain(|q| q[0] >= ymin && q[0] <= ymax);
    }
    if zmin < zmax {
        for q in &mut pts {
            q[1] = q[1].clamp(zmin, zmax);
        }
    }
    // 5: mirror
    for q in &mut pts {
        if p.mirror_y {
            q[0] = -q[0];
        }
        if p.mirror_z {
            q[1] = -q[1];
        }
    }
    // 6: inversion
    if p.inversion {
        pts.reverse();
    }
    // 7: units
    for q in &mut pts {
        q[0] /= p.units_len_f;
        q[1] /= p.units_len_f;
    }
    pts
}

#[cfg(test)]
mod tests {
    use super::*;

    fn file(body_keys: &str, points: &str) -> String {
        format!(
            "! test\n header.begin\n  version = 1\n  type = 1 ! wheel\n header.end\n spline.begin\n{body_keys}\n point.begin\n{points}\n point.end\n spline.end\n"
        )
    }

    #[test]
    fn bounds_with_min_above_max_keep_every_point() {
        let text = file(
            "bound.y.min = 1\n bound.y.max = 0\n bound.z.min = 1\n bound.z.min = 1\n bound.z.max = 0",
            "0 0\n1 1\n2 4\n3 9\n",
        );
        let p = parse_profile(&text, "t.prw").unwrap();
        assert_eq!(p.points.len(), 4);
    }

    #[test]
    fn bounds_with_min_below_max_cut() {
        let text = file(
            "bound.y.min = 0.5\n bound.y.max = 10",
            "0 0\n1 1\n2 4\n3 9\n4 16\n",
        );
        let p = parse_profile(&text, "t.prw").unwrap();
        assert_eq!(p.points.len(), 4);
        assert_eq!(p.points[0], [1.0, 1.0]);
    }

    #[test]
    fn malformed_point_names_file_and_line() {
        let text = file("", "0 0\n1 x1\n2 4\n3 9\n");
        let e = parse_profile(&text, "bad.prw").unwrap_err().to_string();
        assert!(e.starts_with("bad.prw:10:"), "{e}");
        assert!(e.contains("x1"), "{e}");
    }

    #[test]
    fn contradicting_duplicate_key_is_an_error() {
        let text = file("shift.y = 1\n shift.y = 2", "0 0\n1 1\n2 4\n3 9\n");
        let e = parse_profile(&text, "dup.prr").unwrap_err().to_string();
        assert!(e.contains("dup.prr:8") && e.contains("shift.y"), "{e}");
    }

    #[test]
    fn missing_type_is_an_error() {
        let text = " spline.begin\n point.begin\n0 0\n1 1\n2 2\n3 3\n point.end\n spline.end\n";
        let e = parse_profile(text, "notype.prr").unwrap_err().to_string();
        assert!(e.contains("notype.prr") && e.contains("type"), "{e}");
    }

    #[test]
    fn smoothing_is_refused_naming_file_line_and_key() {
        // SIMPACK's approx.smooth fits a smoothing spline instead of interpolating: not
        // implemented, so a non-zero value must not be silently ignored
        let text = file("approx.smooth = +1.0e-02", "0 0\n1 1\n2 4\n3 9\n");
        let e = parse_profile(&text, "s.prw").unwrap_err().to_string();
        assert!(
            e.starts_with("s.prw:7:") && e.contains("approx.smooth"),
            "{e}"
        );
        let text = file("approx.smooth = +0.0e+00", "0 0\n1 1\n2 4\n3 9\n");
        assert!(parse_profile(&text, "s.prw").is_ok());
    }

    #[test]
    fn point_weights_other_than_one_are_refused() {
        // weights only act through the smoothing spline; with interpolation a weight other
        // than 1 would be ignored, so it is refused by line
        let text = file("", "0 0 1\n1 1 1.0\n2 4 2.5\n3 9\n");
        let e = parse_profile(&text, "w.prw").unwrap_err().to_string();
        assert!(e.starts_with("w.prw:11:") && e.contains("weight"), "{e}");
        let text = file("", "0 0 1\n1 1 1.0\n2 4 +1.000E+00\n3 9\n");
        assert_eq!(parse_profile(&text, "w.prw").unwrap().points.len(), 4);
    }

    #[test]
    fn point_distance_drops_close_points() {
        let text = file("point.dist.min = 0.5", "0 0\n0.1 0\n1 0\n1.2 0\n2 0\n3 0\n");
        let p = parse_profile(&text, "t.prw").unwrap();
        let ys: Vec<f64> = p.points.iter().map(|q| q[0]).collect();
        assert_eq!(ys, vec![0.0, 1.0, 2.0, 3.0]);
    }
}
