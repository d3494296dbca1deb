//! `rotorsim plot <run-dir>`: PNG plots of a run from its `log.csv`, the counterparts of the
//! thesis's figures — trajectory, altitude, attitude and cumulative roll, rotor speeds, and
//! estimator error against ground truth, and the flip with its hover-to-hover metric window
//! (`flip.png`, the window of [`crate::record::flip`] computed from the log). Fonts are bundled (DejaVu Sans), so plots render the
//! same on any machine.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use plotters::prelude::*;

use super::RecordError;

use crate::math::Quat;

static FONT: &[u8] = include_bytes!("../../assets/fonts/DejaVuSans.ttf");

fn register_font() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        let _ = plotters::style::register_font("sans-serif", FontStyle::Normal, FONT);
    });
}

/// The columns of a run log, by name, for one vehicle.
struct Columns {
    data: BTreeMap<String, Vec<f64>>,
}

impl Columns {
    fn get(&self, name: &str) -> &[f64] {
        self.data.get(name).map(|v| v.as_slice()).unwrap_or(&[])
    }
}

/// Reads `log.csv` into per-vehicle columns (empty cells read as NaN).
fn read_log(path: &Path) -> Result<BTreeMap<String, Columns>, RecordError> {
    let mut reader = csv::Reader::from_path(path).map_err(|e| RecordError::file(path, e))?;
    let headers: Vec<String> = reader
        .headers()
        .map_err(|e| RecordError::file(path, e))?
        .iter()
        .map(String::from)
        .collect();
    let vehicle_col = headers
        .iter()
        .position(|h| h == "vehicle")
        .ok_or(RecordError::Content {
            path: path.to_path_buf(),
            reason: "no vehicle column",
        })?;
    let mut out: BTreeMap<String, Columns> = BTreeMap::new();
    for record in reader.records() {
        let record = record.map_err(|e| RecordError::file(path, e))?;
        let vehicle = record.get(vehicle_col).unwrap_or("").to_string();
        let cols = out.entry(vehicle).or_insert_with(|| Columns { data: BTreeMap::new() });
        for (h, v) in headers.iter().zip(record.iter()) {
            if h != "vehicle" {
                cols.data
                    .entry(h.clone())
                    .or_default()
                    .push(v.parse().unwrap_or(f64::NAN));
            }
        }
    }
    Ok(out)
}

struct Series<'a> {
    name: String,
    points: Vec<(f64, f64)>,
    color: &'a RGBColor,
}

fn range(series: &[Series], pick: impl Fn(&(f64, f64)) -> f64) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for s in series {
        for p in &s.points {
            let v = pick(p);
            if v.is_finite() {
                lo = lo.min(v);
                hi = hi.max(v);
            }
        }
    }
    if !lo.is_finite() {
        return (0.0, 1.0);
    }
    if hi - lo < 1e-9 {
        return (lo - 0.5, hi + 0.5);
    }
    let pad = 0.05 * (hi - lo);
    (lo - pad, hi + pad)
}

fn chart(
    path: &Path,
    title: &str,
    x_label: &str,
    y_label: &str,
    series: &[Series],
    equal_axes: bool,
) -> Result<(), RecordError> {
    register_font();
    let root = BitMapBackend::new(path, (1000, 600)).into_drawing_area();
    let e = |e: &dyn std::fmt::Display| RecordError::file(path, e.to_string());
    root.fill(&WHITE).map_err(|x| e(&x))?;
    let (mut x0, mut x1) = range(series, |p| p.0);
    let (mut y0, mut y1) = range(series, |p| p.1);
    if equal_axes {
        let half = 0.5 * (x1 - x0).max(y1 - y0) * 1.0;
        let (cx, cy) = (0.5 * (x0 + x1), 0.5 * (y0 + y1));
        (x0, x1, y0, y1) = (cx - half * 1.6, cx + half * 1.6, cy - half, cy + half);
    }
    let mut ch = ChartBuilder::on(&root)
        .caption(title, ("sans-serif", 26))
        .margin(15)
        .x_label_area_size(45)
        .y_label_area_size(70)
        .build_cartesian_2d(x0..x1, y0..y1)
        .map_err(|x| e(&x))?;
    ch.configure_mesh()
        .x_desc(x_label)
        .y_desc(y_label)
        .label_style(("sans-serif", 15))
        .draw()
        .map_err(|x| e(&x))?;
    for s in series {
        let color = *s.color;
        let pts: Vec<(f64, f64)> = s
            .points
            .iter()
            .copied()
            .filter(|p| p.0.is_finite() && p.1.is_finite())
            .collect();
        ch.draw_series(LineSeries::new(pts, color.stroke_width(2)))
            .map_err(|x| e(&x))?
            .label(s.name.clone())
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(3)));
    }
    ch.configure_series_labels()
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .label_font(("sans-serif", 15))
        .draw()
        .map_err(|x| e(&x))?;
    root.present().map_err(|x| e(&x))?;
    Ok(())
}

fn zip(x: &[f64], y: &[f64]) -> Vec<(f64, f64)> {
    x.iter().copied().zip(y.iter().copied()).collect()
}

fn quats(c: &Columns, prefix: &str) -> Vec<Quat> {
    let (w, x, y, z) = (
        c.get(&format!("{prefix}qw")),
        c.get(&format!("{prefix}qx")),
        c.get(&format!("{prefix}qy")),
        c.get(&format!("{prefix}qz")),
    );
    (0..w.len())
        .map(|i| crate::math::quat_from_wxyz([w[i], x[i], y[i], z[i]]))
        .collect()
}

const COLORS: [RGBColor; 8] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(127, 127, 127),
];

/// Renders every plot of a run directory into `<dir>/plots/`; returns the files written.
pub fn plot_run(dir: &Path) -> Result<Vec<PathBuf>, RecordError> {
    let log = read_log(&dir.join("log.csv"))?;
    let out_dir = dir.join("plots");
    std::fs::create_dir_all(&out_dir).map_err(|e| RecordError::file(&out_dir, e))?;
    let mut written = Vec::new();
    for (vehicle, c) in &log {
        let t = c.get("t");
        let file = |name: &str| {
            out_dir.join(if log.len() > 1 {
                format!("{vehicle}_{name}.png")
            } else {
                format!("{name}.png")
            })
        };
        let has_estimate = c.get("est_health").iter().any(|h| *h != 0.0);

        let p = file("trajectory_xy");
        let mut s = vec![Series {
            name: "ground truth".into(),
            points: zip(c.get("px"), c.get("py")),
            color: &COLORS[0],
        }];
        if has_estimate {
            s.push(Series {
                name: "estimate".into(),
                points: zip(c.get("est_px"), c.get("est_py")),
                color: &COLORS[1],
            });
        }
        chart(
            &p,
            &format!("{vehicle}: trajectory (top view, ENU)"),
            "east x (m)",
            "north y (m)",
            &s,
            true,
        )?;
        written.push(p);

        let p = file("altitude");
        let mut s = vec![Series {
            name: "ground truth".into(),
            points: zip(t, c.get("pz")),
            color: &COLORS[0],
        }];
        if has_estimate {
            s.push(Series {
                name: "estimate".into(),
                points: zip(t, c.get("est_pz")),
                color: &COLORS[1],
            });
        }
        chart(&p, &format!("{vehicle}: altitude"), "time (s)", "z (m)", &s, false)?;
        written.push(p);

        let q = quats(c, "");
        let (mut r, mut pi, mut y) = (Vec::new(), Vec::new(), Vec::new());
        for qi in &q {
            let (a, b, g) = qi.euler_angles();
            r.push(a.to_degrees());
            pi.push(b.to_degrees());
            y.push(g.to_degrees());
        }
        let p = file("attitude");
        let s = vec![
            Series {
                name: "cumulative roll (unwrapped)".into(),
                points: zip(
                    t,
                    &crate::math::attitude::cumulative_roll(&q)
                        .iter()
                        .map(|r| r.to_degrees())
                        .collect::<Vec<_>>(),
                ),
                color: &COLORS[3],
            },
            Series {
                name: "roll".into(),
                points: zip(t, &r),
                color: &COLORS[0],
            },
            Series {
                name: "pitch".into(),
                points: zip(t, &pi),
                color: &COLORS[1],
            },
            Series {
                name: "yaw".into(),
                points: zip(t, &y),
                color: &COLORS[2],
            },
        ];
        chart(
            &p,
            &format!("{vehicle}: attitude (ground truth)"),
            "time (s)",
            "angle (deg)",
            &s,
            false,
        )?;
        written.push(p);

        if let Some(p) = flip_chart(&file("flip"), vehicle, c)? {
            written.push(p);
        }

        let p = file("rotor_speeds");
        let mut s = Vec::new();
        for i in 1..=8 {
            let cmd = c.get(&format!("cmd{i}"));
            if cmd.is_empty() || cmd.iter().all(|v| v.is_nan()) {
                continue;
            }
            s.push(Series {
                name: format!("rotor {} speed", i - 1),
                points: zip(t, c.get(&format!("r{i}"))),
                color: &COLORS[(i - 1) % 8],
            });
        }
        chart(
            &p,
            &format!("{vehicle}: rotor speeds (ESC telemetry)"),
            "time (s)",
            "speed (rad/s)",
            &s,
            false,
        )?;
        written.push(p);

        if has_estimate {
            let qe = quats(c, "est_");
            let valid: Vec<bool> = c.get("est_health").iter().map(|h| (*h as u32) & 1 != 0).collect();
            let mask = |v: f64, i: usize| if valid[i] { v } else { f64::NAN };
            let pos: Vec<f64> = (0..t.len())
                .map(|i| {
                    mask(
                        ((c.get("est_px")[i] - c.get("px")[i]).powi(2)
                            + (c.get("est_py")[i] - c.get("py")[i]).powi(2)
                            + (c.get("est_pz")[i] - c.get("pz")[i]).powi(2))
                        .sqrt(),
                        i,
                    )
                })
                .collect();
            let vel: Vec<f64> = (0..t.len())
                .map(|i| {
                    mask(
                        ((c.get("est_vx")[i] - c.get("vx")[i]).powi(2)
                            + (c.get("est_vy")[i] - c.get("vy")[i]).powi(2)
                            + (c.get("est_vz")[i] - c.get("vz")[i]).powi(2))
                        .sqrt(),
                        i,
                    )
                })
                .collect();
            let att: Vec<f64> = (0..t.len())
                .map(|i| mask(qe[i].angle_to(&q[i]).to_degrees(), i))
                .collect();
            let p = file("estimator_error");
            let s = vec![
                Series {
                    name: "position error (m)".into(),
                    points: zip(t, &pos),
                    color: &COLORS[0],
                },
                Series {
                    name: "velocity error (m/s)".into(),
                    points: zip(t, &vel),
                    color: &COLORS[1],
                },
                Series {
                    name: "attitude error (deg)".into(),
                    points: zip(t, &att),
                    color: &COLORS[3],
                },
            ];
            chart(
                &p,
                &format!("{vehicle}: estimator error against ground truth"),
                "time (s)",
                "error (m, m/s, deg)",
                &s,
                false,
            )?;
            written.push(p);
        }
    }
    let timing = dir.join("timing.csv");
    if let Ok(text) = std::fs::read_to_string(&timing) {
        let mut by_vehicle: BTreeMap<String, Vec<(f64, f64)>> = BTreeMap::new();
        for line in text.lines().skip(1) {
            let f: Vec<&str> = line.split(',').collect();
            if let (Some(t), Some(v), Some(us)) = (f.get(1), f.get(2), f.get(3)) {
                if let (Ok(t), Ok(us)) = (t.parse::<f64>(), us.parse::<f64>()) {
                    by_vehicle.entry(v.to_string()).or_default().push((t, us / 1e3));
                }
            }
        }
        for (k, (vehicle, points)) in by_vehicle.into_iter().enumerate() {
            let p = out_dir.join(if log.len() > 1 {
                format!("{vehicle}_mpc_solve_time.png")
            } else {
                "mpc_solve_time.png".into()
            });
            let s = vec![Series {
                name: "iLQR re-solve".into(),
                points,
                color: &COLORS[k % 8],
            }];
            chart(
                &p,
                &format!("{vehicle}: MPC solve time per re-solve"),
                "time (s)",
                "solve time (ms)",
                &s,
                false,
            )?;
            written.push(p);
        }
    }
    Ok(written)
}

/// The flip reports of a run log (`log.csv`), per vehicle that flipped: what `flip.png` marks.
/// The log's ground truth and phases go through the one
/// [`FlipTracker`](crate::record::flip::FlipTracker) the run itself reports from; saturation
/// and solver figures are not logged and read 0.
pub fn flips_from_log(path: &Path) -> Result<Vec<crate::record::flip::FlipReport>, RecordError> {
    Ok(read_log(path)?
        .iter()
        .filter_map(|(vehicle, c)| {
            flip_from_log(c).map(|f| crate::record::flip::FlipReport {
                vehicle: vehicle.clone(),
                ..f
            })
        })
        .collect())
}

fn flip_from_log(c: &Columns) -> Option<crate::record::flip::FlipReport> {
    use crate::messages::{FlightPhase, Stamp, VehicleOdometry};
    let t = c.get("t");
    let col = |n: &str, i: usize| c.get(n).get(i).copied().unwrap_or(f64::NAN);
    let mut tracker = crate::record::flip::FlipTracker::new("");
    for (i, ti) in t.iter().enumerate() {
        let truth = VehicleOdometry {
            stamp: Stamp {
                time_ns: (ti * 1e9).round() as u64,
                ..Default::default()
            },
            position_m: [col("px", i), col("py", i), col("pz", i)],
            velocity_m_s: [col("vx", i), col("vy", i), col("vz", i)],
            q_wxyz: [col("qw", i), col("qx", i), col("qy", i), col("qz", i)],
            angular_velocity_rad_s: [col("wx", i), col("wy", i), col("wz", i)],
            ..Default::default()
        };
        let phase = FlightPhase {
            phase: col("phase", i) as u32,
            ..Default::default()
        };
        tracker.observe(&truth, &phase);
    }
    tracker.report()
}

/// Altitude (relative to the flip's start) and cumulative roll through the flip, the metric
/// window shaded and its events marked; `None` when the log has no flip.
fn flip_chart(path: &Path, vehicle: &str, c: &Columns) -> Result<Option<PathBuf>, RecordError> {
    let Some(f) = flip_from_log(c) else {
        return Ok(None);
    };
    register_font();
    let e = |e: &dyn std::fmt::Display| RecordError::file(path, e.to_string());
    let t = c.get("t");
    let (t0, t_end) = (f.start_s, f.start_s + f.window_s);
    let (from, to) = (t0 - 0.5, t_end + 1.0);
    let idx: Vec<usize> = (0..t.len()).filter(|&i| t[i] >= from && t[i] <= to).collect();
    let Some(&first) = idx.first() else {
        return Ok(None);
    };
    let start = t.iter().position(|x| *x >= t0).unwrap_or(first);
    let z0 = c.get("pz")[start];
    let q = quats(c, "");
    let roll = crate::math::attitude::cumulative_roll(&q[start..]);
    let alt: Vec<(f64, f64)> = idx.iter().map(|&i| (t[i] - t0, c.get("pz")[i] - z0)).collect();
    let rolled: Vec<(f64, f64)> = idx
        .iter()
        .filter(|&&i| i >= start)
        .map(|&i| (t[i] - t0, roll[i - start].to_degrees()))
        .collect();
    let root = BitMapBackend::new(path, (1000, 800)).into_drawing_area();
    root.fill(&WHITE).map_err(|x| e(&x))?;
    let verdict = match f.failure {
        None => format!(
            "hover to hover {:.2} s: loss {:.3} m, climb {:.2} m, deviation {:.3} m, over-rotation {:.1}°",
            f.duration_s.unwrap_or(f64::NAN),
            f.altitude_loss_m,
            f.max_climb_m,
            f.max_horizontal_deviation_m,
            f.over_rotation_deg
        ),
        Some(why) => format!("failed: {why}"),
    };
    let root = root
        .titled(&format!("{vehicle}: flip — {verdict}"), ("sans-serif", 22))
        .map_err(|x| e(&x))?;
    let panels = root.split_evenly((2, 1));
    let (x0, x1) = (from - t0, to - t0);
    let marks: Vec<(f64, &str, RGBColor)> = [
        (Some(0.0), "flip starts", COLORS[7]),
        (f.rotation_s, "360°", COLORS[3]),
        (
            f.rotation_s.zip(f.time_to_upright_s).map(|(a, b)| a + b),
            "upright",
            COLORS[4],
        ),
        (f.duration_s, "back in hover", COLORS[2]),
        (Some(f.window_s), "window ends", COLORS[5]),
    ]
    .into_iter()
    .filter_map(|(t, name, color)| t.map(|t| (t, name, color)))
    .collect();
    for (k, (panel, (name, y_label, points))) in panels
        .iter()
        .zip([
            ("altitude − start altitude (ground truth)", "Δz (m)", alt),
            ("cumulative roll (ground truth)", "roll (deg)", rolled),
        ])
        .enumerate()
    {
        let series = [Series {
            name: name.into(),
            points,
            color: &COLORS[0],
        }];
        let (y0, y1) = range(&series, |p| p.1);
        let mut ch = ChartBuilder::on(panel)
            .margin(15)
            .x_label_area_size(40)
            .y_label_area_size(70)
            .build_cartesian_2d(x0..x1, y0..y1)
            .map_err(|x| e(&x))?;
        ch.configure_mesh()
            .x_desc("time since the flip started (s)")
            .y_desc(y_label)
            .label_style(("sans-serif", 15))
            .draw()
            .map_err(|x| e(&x))?;
        ch.draw_series(std::iter::once(Rectangle::new(
            [(0.0, y0), (f.window_s, y1)],
            COLORS[2].mix(0.12).filled(),
        )))
        .map_err(|x| e(&x))?
        .label("metric window")
        .legend(|(x, y)| Rectangle::new([(x, y - 6), (x + 20, y + 6)], COLORS[2].mix(0.3).filled()));
        let level = if k == 0 { 0.0 } else { 360.0 };
        ch.draw_series(LineSeries::new(
            vec![(x0, level), (x1, level)],
            BLACK.mix(0.5).stroke_width(1),
        ))
        .map_err(|x| e(&x))?;
        if k == 0 {
            let low = -f.altitude_loss_m;
            ch.draw_series(LineSeries::new(
                vec![(0.0, low), (f.window_s, low)],
                COLORS[6].stroke_width(2),
            ))
            .map_err(|x| e(&x))?
            .label(format!("altitude loss {:.3} m", f.altitude_loss_m))
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], COLORS[6].stroke_width(2)));
        }
        for (tm, label, color) in &marks {
            let color = *color;
            ch.draw_series(LineSeries::new(vec![(*tm, y0), (*tm, y1)], color.stroke_width(2)))
                .map_err(|x| e(&x))?
                .label(format!("{label} ({tm:.2} s)"))
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(3)));
        }
        let color = COLORS[0];
        let pts: Vec<(f64, f64)> = series[0].points.iter().copied().filter(|p| p.1.is_finite()).collect();
        ch.draw_series(LineSeries::new(pts, color.stroke_width(2)))
            .map_err(|x| e(&x))?
            .label(name)
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(3)));
        ch.configure_series_labels()
            .position(SeriesLabelPosition::LowerRight)
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .label_font(("sans-serif", 13))
            .draw()
            .map_err(|x| e(&x))?;
    }
    root.present().map_err(|x| e(&x))?;
    Ok(Some(path.to_path_buf()))
}
