//! Plots of learning curves as SVG (the paper's Fig. 3 and Fig. 5/7/9).
//!
//! Pure functions from curves and trial records to SVG text; callers write
//! the file. Drawn with `plotters`' SVG backend without a font backend, so
//! text is emitted as SVG `<text>` and rendered by the viewer.

use plotters::coord::CoordTranslate;
use plotters::prelude::*;

use crate::experiment::TrialRecord;
use crate::metrics::{CurvePoint, Performance, SPHERES};

/// Colours of the three goals (left, centre, right sphere).
const GOAL_COLOURS: [RGBColor; SPHERES] = [
    RGBColor(31, 119, 180),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
];

/// Names of the three goals by target sphere.
pub const GOAL_NAMES: [&str; SPHERES] = [
    "goal 1 (left sphere)",
    "goal 2 (centre sphere)",
    "goal 3 (right sphere)",
];

/// Mean, min and max over seeds of one goal's curve, point by point, at
/// the trial counts every curve has (a cut or damaged run has fewer).
pub fn spread(seeds: &[Vec<CurvePoint>], sphere: usize) -> Vec<(u64, f64, f64, f64)> {
    let Some(first) = seeds.first() else {
        return vec![];
    };
    first
        .iter()
        .filter_map(|p| {
            let vals: Vec<f64> = seeds
                .iter()
                .map(|c| {
                    c.binary_search_by_key(&p.trials, |q| q.trials)
                        .ok()
                        .map(|i| c[i].perf[sphere])
                })
                .collect::<Option<Vec<f64>>>()?;
            let mean = vals.iter().sum::<f64>() / vals.len() as f64;
            let lo = vals.iter().copied().fold(f64::INFINITY, f64::min);
            let hi = vals.iter().copied().fold(f64::NEG_INFINITY, f64::max);
            Some((p.trials, mean, lo, hi))
        })
        .collect()
}

fn plot_err<E: std::error::Error + Send + Sync>(e: DrawingAreaErrorKind<E>) -> crate::Error {
    crate::Error::Invalid(format!("plot: {e}"))
}

/// The legend box of every chart: upper left, clear of rising curves.
fn draw_legend<'a, DB: DrawingBackend + 'a, CT: CoordTranslate>(
    chart: &mut ChartContext<'a, DB, CT>,
) -> crate::Result<()> {
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperLeft)
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK.mix(0.3))
        .draw()
        .map_err(plot_err)
}

/// Fig. 3: one panel per system, each goal's performance over trials, the
/// mean over seeds as a line and the min..max over seeds shaded.
///
/// `panels` is `(title, curves of each seed)`. `evals`, if not empty, holds
/// per panel the eval curves of its seeds (`cgrail eval --checkpoints`),
/// drawn dashed (mean over seeds) beside the online metric.
pub fn learning_curves_svg(
    panels: &[(String, Vec<Vec<CurvePoint>>)],
    evals: &[Vec<Vec<CurvePoint>>],
) -> crate::Result<String> {
    let mut svg = String::new();
    {
        let cols = if panels.len() > 1 { 2 } else { 1 };
        let rows = panels.len().div_ceil(cols).max(1);
        let root = SVGBackend::with_string(&mut svg, (560 * cols as u32, 380 * rows as u32))
            .into_drawing_area();
        root.fill(&WHITE).map_err(plot_err)?;
        let areas = root.split_evenly((rows, cols));
        for (k, (area, (title, seeds))) in areas.iter().zip(panels).enumerate() {
            let max_t = seeds
                .iter()
                .filter_map(|c| c.last())
                .map(|p| p.trials)
                .max()
                .unwrap_or(1)
                .max(1);
            let mut chart = ChartBuilder::on(area)
                .caption(
                    match seeds.len() {
                        1 => format!("{title} (1 seed)"),
                        n => format!("{title} ({n} seeds)"),
                    },
                    ("sans-serif", 20),
                )
                .margin(12)
                .margin_right(28)
                .x_label_area_size(40)
                .y_label_area_size(50)
                .build_cartesian_2d(0u64..max_t, 0.0f64..1.02)
                .map_err(plot_err)?;
            chart
                .configure_mesh()
                .x_desc("trials")
                .y_desc("performance")
                .x_labels(6)
                .y_labels(6)
                .draw()
                .map_err(plot_err)?;
            for s in 0..SPHERES {
                let band = spread(seeds, s);
                if band.is_empty() {
                    continue;
                }
                let colour = GOAL_COLOURS[s];
                let mut poly: Vec<(u64, f64)> = band.iter().map(|&(t, _, _, hi)| (t, hi)).collect();
                poly.extend(band.iter().rev().map(|&(t, _, lo, _)| (t, lo)));
                chart
                    .draw_series(std::iter::once(Polygon::new(
                        poly,
                        colour.mix(0.15).filled(),
                    )))
                    .map_err(plot_err)?;
                chart
                    .draw_series(LineSeries::new(
                        band.iter().map(|&(t, m, _, _)| (t, m)),
                        colour.stroke_width(2),
                    ))
                    .map_err(plot_err)?
                    .label(GOAL_NAMES[s])
                    .legend(move |(x, y)| {
                        PathElement::new(vec![(x, y), (x + 18, y)], colour.stroke_width(2))
                    });
                if let Some(ev) = evals.get(k).filter(|e| !e.is_empty()) {
                    let mean = spread(ev, s);
                    chart
                        .draw_series(DashedLineSeries::new(
                            mean.iter().map(|&(t, m, _, _)| (t, m)),
                            6,
                            4,
                            colour.stroke_width(2),
                        ))
                        .map_err(plot_err)?;
                }
            }
            if evals.get(k).is_some_and(|e| !e.is_empty()) {
                // One legend entry for the dashed eval curves.
                chart
                    .draw_series(std::iter::empty::<PathElement<(u64, f64)>>())
                    .map_err(plot_err)?
                    .label("dashed: eval, all 512 contexts")
                    .legend(|(x, y)| {
                        PathElement::new(vec![(x, y), (x + 18, y)], BLACK.mix(0.6).stroke_width(1))
                    });
            }
            draw_legend(&mut chart)?;
        }
        root.present().map_err(plot_err)?;
    }
    Ok(svg)
}

/// Fig. 5/7/9 for the goal of target `sphere` in one run: performance in each
/// of the target's 8 local contexts (the three obstacles next to it), the
/// trials where a relevant feature was added for this goal (red dashes),
/// transfers (green: teacher drove; purple: parameters copied), and the
/// intrinsic-motivation signal Delta C of the trials at this goal (orange).
pub fn goal_detail_svg(
    records: &[TrialRecord],
    sphere: usize,
    every: u64,
) -> crate::Result<String> {
    let every = every.max(1);
    let mut perf = Performance::new();
    let mut goal_of_sphere: Option<u8> = None;
    let mut lines: Vec<Vec<(u64, f64)>> = vec![Vec::new(); 8];
    let mut im: Vec<(u64, f64)> = Vec::new();
    let mut rcf_marks: Vec<u64> = Vec::new();
    let mut partial: Vec<u64> = Vec::new();
    let mut copied: Vec<u64> = Vec::new();
    for (i, rec) in records.iter().enumerate() {
        perf.observe(rec);
        for &(g, s) in &rec.discovered_goals {
            if s as usize == sphere {
                goal_of_sphere = Some(g);
            }
        }
        let t = rec.trial + 1;
        if let Some(g) = goal_of_sphere {
            if rec.goal == Some(g) {
                im.push((t, rec.delta_c));
                if let Some(tr) = &rec.transfer {
                    if tr.copied {
                        copied.push(t)
                    } else {
                        partial.push(t)
                    }
                }
            }
            if rec.rcf_added.iter().any(|&(rg, bits)| rg == g && bits != 0) {
                rcf_marks.push(t);
            }
        }
        if t.is_multiple_of(every) || i + 1 == records.len() {
            for (c, v) in perf.per_context(sphere).into_iter().enumerate() {
                if let Some(v) = v {
                    lines[c].push((t, v));
                }
            }
        }
    }
    let max_t = records.last().map_or(1, |r| r.trial + 1);
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (1000, 700)).into_drawing_area();
        root.fill(&WHITE).map_err(plot_err)?;
        let (top, bottom) = root.split_vertically(470);
        let mut chart = ChartBuilder::on(&top)
            .caption(
                format!("{}: performance per local context", GOAL_NAMES[sphere]),
                ("sans-serif", 20),
            )
            .margin(12)
            .margin_right(28)
            .x_label_area_size(35)
            .y_label_area_size(50)
            .build_cartesian_2d(0u64..max_t, 0.0f64..1.02)
            .map_err(plot_err)?;
        chart
            .configure_mesh()
            .x_desc("trials")
            .y_desc("performance")
            .draw()
            .map_err(plot_err)?;
        let marks =
            |chart: &mut ChartContext<_, _>, ts: &[u64], colour: RGBColor| -> crate::Result<()> {
                chart
                    .draw_series(ts.iter().map(|&t| {
                        PathElement::new(vec![(t, 0.0), (t, 1.02)], colour.mix(0.5).stroke_width(1))
                    }))
                    .map_err(plot_err)?;
                Ok(())
            };
        marks(&mut chart, &partial, RGBColor(120, 200, 120))?;
        marks(&mut chart, &copied, RGBColor(148, 103, 189))?;
        marks(&mut chart, &rcf_marks, RGBColor(220, 0, 0))?;
        for (c, pts) in lines.iter().enumerate() {
            if pts.is_empty() {
                continue;
            }
            let colour = Palette99::pick(c).to_rgba();
            chart
                .draw_series(LineSeries::new(pts.iter().copied(), colour.stroke_width(2)))
                .map_err(plot_err)?
                .label(format!(
                    "obstacles L,M,R = {},{},{}",
                    c & 1,
                    (c >> 1) & 1,
                    (c >> 2) & 1
                ))
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 18, y)], colour.stroke_width(2))
                });
        }
        draw_legend(&mut chart)?;

        let (lo, hi) = im
            .iter()
            .fold((0.0f64, 0.0f64), |(lo, hi), &(_, v)| (lo.min(v), hi.max(v)));
        let pad = ((hi - lo) * 0.05).max(1e-3);
        let mut imc = ChartBuilder::on(&bottom)
            .caption(
                "intrinsic motivation (ΔC); red: new relevant feature, green: transfer, purple: copy",
                ("sans-serif", 16),
            )
            .margin(12)
        .margin_right(28)
            .x_label_area_size(35)
            .y_label_area_size(50)
            .build_cartesian_2d(0u64..max_t, (lo - pad)..(hi + pad))
            .map_err(plot_err)?;
        imc.configure_mesh()
            .x_desc("trials")
            .y_desc("ΔC")
            .y_labels(5)
            .draw()
            .map_err(plot_err)?;
        imc.draw_series(LineSeries::new(
            im.iter().copied(),
            RGBColor(255, 127, 14).stroke_width(1),
        ))
        .map_err(plot_err)?;
        root.present().map_err(plot_err)?;
    }
    Ok(svg)
}

/// The eval heatmap: per goal, its success in each of the 8 settings of
/// its target's own three obstacles (rows, bit k = obstacle k present) by
/// each of the 64 settings of the other six (columns, in index order of
/// the remaining bits); dark = fails, light = succeeds.
pub fn eval_heatmap_svg(eval: &crate::eval::Evaluation) -> crate::Result<String> {
    let mut svg = String::new();
    {
        let panels = eval.goals.len().max(1);
        let root =
            SVGBackend::with_string(&mut svg, (760, 230 * panels as u32)).into_drawing_area();
        root.fill(&WHITE).map_err(plot_err)?;
        for (area, g) in root.split_evenly((panels, 1)).iter().zip(&eval.goals) {
            let s = g.sphere.map(|s| s as usize).unwrap_or(0).min(SPHERES - 1);
            let mut chart = ChartBuilder::on(area)
                .caption(
                    format!(
                        "{} after {} trials: success {:.2} over all 512 contexts",
                        g.name, eval.trials, g.success_all
                    ),
                    ("sans-serif", 15),
                )
                .margin(8)
                .x_label_area_size(30)
                .y_label_area_size(60)
                .build_cartesian_2d(0u32..64u32, 0u32..8u32)
                .map_err(plot_err)?;
            chart
                .configure_mesh()
                .disable_mesh()
                .x_desc("setting of the other six obstacles")
                .y_desc("own obstacles")
                .y_label_formatter(&|c| {
                    if *c < 8 {
                        format!("{c:03b}")
                    } else {
                        String::new()
                    }
                })
                .y_labels(8)
                .draw()
                .map_err(plot_err)?;
            let cells = g.by_context.iter().enumerate().map(|(x, &v)| {
                let x = x as u16;
                let own = crate::probe::local_setting(x, s) as u32;
                let rest = (x & 0x1ff) & !(0b111 << (3 * s));
                let other =
                    ((rest & ((1 << (3 * s)) - 1)) | (rest >> (3 * s + 3) << (3 * s))) as u32;
                let shade = (40.0 + 215.0 * v) as u8;
                Rectangle::new(
                    [(other, own), (other + 1, own + 1)],
                    RGBColor(shade, shade, (shade as f64 * 0.6 + 100.0) as u8).filled(),
                )
            });
            chart.draw_series(cells).map_err(plot_err)?;
        }
        root.present().map_err(plot_err)?;
    }
    Ok(svg)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::experiment::Transfer;
    use crate::metrics::curve;

    /// A synthetic run: goal 0 is the left sphere and gets better over time.
    fn synthetic(seed: u64) -> Vec<TrialRecord> {
        let mut s = crate::rng::Stream::new(seed, crate::rng::StreamId::Statistics);
        (0..2000u64)
            .map(|t| {
                let p = t as f64 / 2000.0;
                let context = (s.next_u64() & 0x1ff) as u16;
                TrialRecord {
                    trial: t,
                    context,
                    goal: (t > 0).then_some((t % 3) as u8),
                    success: s.uniform() < p,
                    delta_c: 0.1 * (1.0 - p),
                    discovered_goals: if t == 0 {
                        vec![(0, 0), (1, 1), (2, 2)]
                    } else {
                        vec![]
                    },
                    rcf_added: if t == 300 { vec![(0, 1)] } else { vec![] },
                    transfer: (t % 400 == 3).then_some(Transfer {
                        teacher: 1,
                        teacher_context: 0,
                        copied: t % 800 == 3,
                    }),
                    ..Default::default()
                }
            })
            .collect()
    }

    #[test]
    fn learning_curves_have_one_panel_per_system_and_a_legend() {
        let seeds: Vec<Vec<CurvePoint>> = (0..3).map(|s| curve(&synthetic(s), 100)).collect();
        let panels = [
            ("c-grail".into(), seeds.clone()),
            ("bandit".into(), seeds.clone()),
        ];
        let svg = learning_curves_svg(&panels, &[]).unwrap();
        assert!(svg.starts_with("<svg"));
        assert!(svg.contains("c-grail (3 seeds)") && svg.contains("bandit (3 seeds)"));
        assert_eq!(svg.matches("goal 2 (centre sphere)").count(), 2);
        // One mean line per goal per panel.
        let lines = svg.matches("<polyline").count();
        assert!(lines >= 6);
        assert!(!svg.contains("dashed: eval"));
        // Eval curves for the first panel only: three more lines and one legend entry.
        let with_eval = learning_curves_svg(&panels, &[seeds, Vec::new()]).unwrap();
        assert_eq!(with_eval.matches("dashed: eval").count(), 1);
        assert!(with_eval.matches("<polyline").count() >= lines + 3);
    }

    #[test]
    fn spread_is_mean_min_max_over_seeds() {
        let a = vec![CurvePoint {
            trials: 10,
            perf: [0.2, 0.0, 0.0],
        }];
        let b = vec![CurvePoint {
            trials: 10,
            perf: [0.6, 0.0, 0.0],
        }];
        let s = spread(&[a, b], 0);
        assert_eq!(s.len(), 1);
        let (t, m, lo, hi) = s[0];
        assert_eq!((t, lo, hi), (10, 0.2, 0.6));
        assert!((m - 0.4).abs() < 1e-12);
    }

    #[test]
    fn goal_detail_marks_features_and_transfers() {
        let svg = goal_detail_svg(&synthetic(1), 0, 50).unwrap();
        assert!(svg.contains("goal 1 (left sphere)"));
        assert!(svg.contains("obstacles L,M,R = 0,0,0"));
        assert!(svg.contains("intrinsic motivation"));
    }
}
