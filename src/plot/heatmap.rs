//! The eval heatmap: per goal, success in every context, with a colour bar.

use std::fmt::Write as _;

use super::axis::*;
use super::svg::*;
use super::*;

/// The viridis colour map at `v` in 0..1 (11 stops, linear in between).
pub(super) fn viridis(v: f64) -> String {
    const STOPS: [(u8, u8, u8); 11] = [
        (0x44, 0x01, 0x54),
        (0x48, 0x24, 0x75),
        (0x41, 0x44, 0x87),
        (0x35, 0x5f, 0x8d),
        (0x2a, 0x78, 0x8e),
        (0x21, 0x91, 0x8c),
        (0x22, 0xa8, 0x84),
        (0x44, 0xbf, 0x70),
        (0x7a, 0xd1, 0x51),
        (0xbd, 0xdf, 0x26),
        (0xfd, 0xe7, 0x25),
    ];
    let v = if v.is_nan() { 0.0 } else { v.clamp(0.0, 1.0) };
    let f = v * 10.0;
    let i = (f as usize).min(9);
    let t = f - i as f64;
    let mix = |a: u8, b: u8| (a as f64 + (b as f64 - a as f64) * t).round() as u8;
    let (a, b) = (STOPS[i], STOPS[i + 1]);
    format!(
        "#{:02X}{:02X}{:02X}",
        mix(a.0, b.0),
        mix(a.1, b.1),
        mix(a.2, b.2)
    )
}

/// The eval heatmap of `eval` (one state of `report`): per goal, in the
/// order left, centre, right, its success in each of the 8 settings of
/// its target's own three obstacles (rows, bit k = obstacle k present) by
/// each of the 64 settings of the other six (columns, in index order of
/// the remaining bits), in the viridis colour map (dark = fails, light =
/// succeeds), with a colour bar.
pub fn eval_heatmap_svg(
    report: &crate::eval::EvalReport,
    eval: &crate::eval::Evaluation,
) -> crate::Result<String> {
    const CW: f64 = 11.0;
    const CH: f64 = 17.0;
    const LEFT: f64 = 112.0;
    let grid_w = 64.0 * CW;
    let grid_h = 8.0 * CH;
    let panel_h = 40.0 + grid_h + 30.0;
    let header = 70.0;
    let mut goals: Vec<&crate::eval::GoalEval> = eval.goals.iter().collect();
    goals.sort_by_key(|g| (g.sphere.unwrap_or(u8::MAX), g.goal));
    let panels = goals.len().max(1);
    let bar_x = LEFT + grid_w + 40.0;
    let w = bar_x + 110.0;
    let h = header + panels as f64 * panel_h + 30.0;
    let mut svg = Svg::new(w, h);
    let noise = match report.options.noise {
        crate::eval::EvalNoise::Agent => "the experts' own noise",
        crate::eval::EvalNoise::None => "no noise",
    };
    svg.title(
        w / 2.0,
        26.0,
        18.0,
        "middle",
        &format!(
            "Eval success per context after {} trials · {}, seed {}",
            thousands(eval.trials),
            report.system,
            report.seed
        ),
    );
    svg.text(
        w / 2.0,
        48.0,
        13.0,
        "middle",
        &format!(
            "success over {} episodes per goal and context, {noise}, no learning; \
             rows: the goal's own obstacles, columns: the other six",
            report.options.episodes
        ),
    );
    if goals.is_empty() {
        svg.text(
            w / 2.0,
            header + 40.0,
            14.0,
            "middle",
            "no goal discovered yet",
        );
    }
    for (k, g) in goals.iter().enumerate() {
        let top = header + k as f64 * panel_h + 34.0;
        let known = g.sphere.map(|s| s as usize).filter(|&s| s < SPHERES);
        let s = known.unwrap_or(0);
        let name = match known {
            Some(s) => GOAL_NAMES[s].to_string(),
            None => format!("{} (sphere unknown; rows as for the left sphere)", g.name),
        };
        if let Some(s) = known {
            svg.marker(
                GOAL_MARKERS[s],
                (LEFT + 6.0, top - 14.0),
                5.5,
                GOAL_COLOURS[s],
            );
        }
        svg.title(
            LEFT + 18.0,
            top - 9.0,
            15.0,
            "start",
            &format!("{name}: success {:.2} over all 512 contexts", g.success_all),
        );
        let _ = writeln!(
            svg.s,
            r#"<g class="heatmap" data-goal="{}">"#,
            known.map_or(String::from("unknown"), |s| s.to_string())
        );
        for (x, &v) in g.by_context.iter().enumerate().take(512) {
            let x = x as u16;
            let own = crate::probe::local_setting(x, s) as f64;
            let rest = (x & 0x1ff) & !(0b111 << (3 * s));
            let other = ((rest & ((1 << (3 * s)) - 1)) | (rest >> (3 * s + 3) << (3 * s))) as f64;
            svg.rect(LEFT + other * CW, top + own * CH, CW, CH, &viridis(v), "");
        }
        svg.group_end();
        let _ = writeln!(
            svg.s,
            r#"<rect x="{}" y="{}" width="{}" height="{}" fill="none" stroke="{FRAME}" stroke-width="1"/>"#,
            n(LEFT),
            n(top),
            n(grid_w),
            n(grid_h)
        );
        svg.text(LEFT - 10.0, top - 4.0, 12.0, "end", "L M R");
        for r in 0..8u32 {
            svg.text(
                LEFT - 10.0,
                top + (r as f64 + 0.5) * CH + 4.5,
                13.0,
                "end",
                &format!("{} {} {}", r & 1, (r >> 1) & 1, (r >> 2) & 1),
            );
        }
        svg.vtext(LEFT - 72.0, top + grid_h / 2.0, 13.0, "own obstacles");
        let tick = Stroke {
            colour: FRAME,
            width: 1.0,
            dash: None,
        };
        for c in (0..64u32).step_by(8).chain(std::iter::once(63)) {
            let px = LEFT + (c as f64 + 0.5) * CW;
            svg.line((px, top + grid_h), (px, top + grid_h + 4.0), tick);
            svg.text(px, top + grid_h + 17.0, 13.0, "middle", &c.to_string());
        }
        if k + 1 == goals.len() {
            svg.text(
                LEFT + grid_w / 2.0,
                top + grid_h + 36.0,
                14.0,
                "middle",
                "setting of the other six obstacles (their presence bits as a number)",
            );
        }
    }

    // The colour bar.
    let bar_top = header + 34.0;
    let bar_h = (panels as f64 * panel_h - 70.0).clamp(grid_h, 300.0);
    let steps = 50;
    let _ = writeln!(
        svg.s,
        r#"<g class="colour-bar" data-x="{}" data-y="{}" data-height="{}">"#,
        n(bar_x),
        n(bar_top),
        n(bar_h)
    );
    for i in 0..steps {
        let v0 = i as f64 / steps as f64;
        let y0 = bar_top + bar_h * (1.0 - (i + 1) as f64 / steps as f64);
        svg.rect(
            bar_x,
            y0,
            18.0,
            bar_h / steps as f64 + 0.2,
            &viridis(v0 + 0.5 / steps as f64),
            "",
        );
    }
    let _ = writeln!(
        svg.s,
        r#"<rect x="{}" y="{}" width="18" height="{}" fill="none" stroke="{FRAME}" stroke-width="1"/>"#,
        n(bar_x),
        n(bar_top),
        n(bar_h)
    );
    let tick = Stroke {
        colour: FRAME,
        width: 1.0,
        dash: None,
    };
    for (v, label) in linear_ticks(0.0, 1.0, 5, false) {
        let py = bar_top + bar_h * (1.0 - v);
        svg.line((bar_x + 18.0, py), (bar_x + 23.0, py), tick);
        svg.text(bar_x + 27.0, py + 4.5, 13.0, "start", &label);
    }
    svg.vtext(bar_x + 70.0, bar_top + bar_h / 2.0, 14.0, "success");
    svg.group_end();
    Ok(svg.finish())
}
