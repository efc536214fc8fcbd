//! `cgrail summarize`: arguments -> recordings -> [`cgrail::summary::Summary`].

use std::path::PathBuf;
use std::process::ExitCode;

use cgrail::summary;

/// Output formats of `summarize`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Format {
    /// A table for people.
    Text,
    /// One JSON document (format `cgrail-summary/2`, see README).
    Json,
    /// One row per curve point: series,system,seed,trials,left,centre,right,group.
    Csv,
}

/// Arguments of `cgrail summarize` (the help text is on [`super::Command::Summarize`]).
#[derive(Debug, clap::Args)]
#[command(after_help = "\
Examples:
  cgrail summarize c-grail-seed0.mcap
  cgrail summarize runs/c-grail-seed*.mcap --format csv > curves.csv
  cgrail summarize runs/*.mcap --plot fig3.svg
  cgrail summarize runs/c-grail-seed0.mcap --detail-plot fig9.svg --goal left
  cgrail summarize runs/c-grail-seed0.mcap --detail-plot fig9.svg --log-trials
  rsvg-convert -o fig3.png fig3.svg    # a PNG, if you want one

Exit codes:
  0  summarised
  2  refused or an error, e.g. a plot exists (pass --force) or is not named *.svg")]
pub struct SummarizeArgs {
    /// One or more recordings, or directories (a sweep's output): every
    /// `*.mcap` in them, by name, except `*.foxglove.mcap` copies.
    #[arg(value_name = "FILE", required = true)]
    pub files: Vec<PathBuf>,

    /// Output format.
    #[arg(long, value_enum, default_value_t = Format::Text)]
    pub format: Format,

    /// The same as --format json.
    #[arg(long, hide = true)]
    pub json: bool,

    /// Trials between two curve points [default: 1000, or fewer to give at least 50 points].
    #[arg(long, value_name = "N", value_parser = super::policy::parse_positive)]
    pub every: Option<u64>,

    /// Also draw the learning curves (the paper's Fig. 3) as SVG to FILE:
    /// one panel per group of runs with the same system and settings,
    /// labelled by what differs, each goal's performance (success over the
    /// last 30 attempts per context, mean over contexts) as the mean over
    /// the group's seeds and a band from their min to their max; one legend
    /// above the panels. Goals keep their colour and marker in every plot:
    /// left blue circle, centre orange square, right green triangle.
    /// `-` writes the SVG to standard output, in place of the summary.
    #[arg(long, value_name = "FILE.svg")]
    pub plot: Option<PathBuf>,

    /// Also draw one goal of the first run in detail (the paper's Fig.
    /// 5/7/9) as SVG to FILE: performance in each of the 8 contexts of the
    /// target's own three obstacles (a colour and marker each), a strip of
    /// events (new relevant features: triangles, also dashed lines;
    /// transfers where the teacher drove: circles; copies: diamonds), and
    /// the intrinsic-motivation signal ΔC. The goal is chosen with --goal.
    /// `-` writes the SVG to standard output, in place of the summary.
    #[arg(long, value_name = "FILE.svg")]
    pub detail_plot: Option<PathBuf>,

    /// Also evaluate every file's agent at each of its checkpoints and its
    /// end (`cgrail eval --checkpoints`, --eval-episodes per goal and
    /// context, the agent's noise): prints the eval curve beside the online one and
    /// draws it dashed in --plot.
    #[arg(long)]
    pub eval: bool,

    /// Episodes per goal and context of --eval.
    #[arg(long, value_name = "K", default_value_t = cgrail::eval::EvalOptions::default().episodes, requires = "eval")]
    pub eval_episodes: u32,

    /// Draw the trial axis of --plot and --detail-plot on a log scale
    /// (ticks at the powers of ten, from the power of ten at or below the
    /// first drawn trial), which spreads out the early trials where the
    /// curves rise.
    #[arg(long)]
    pub log_trials: bool,

    /// The goal --detail-plot draws, by target sphere.
    #[arg(long, value_enum, default_value_t = Sphere::Left, requires = "detail_plot")]
    pub goal: Sphere,

    /// Replace existing plots (--plot, --detail-plot).
    #[arg(long)]
    pub force: bool,
}

/// A goal by its target sphere.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Sphere {
    /// Goal 1 in the paper: the left sphere.
    Left,
    /// The centre sphere.
    Centre,
    /// The right sphere.
    Right,
}

/// Run `cgrail summarize`.
pub fn run(args: SummarizeArgs) -> anyhow::Result<ExitCode> {
    let to_stdout = |p: &Option<PathBuf>| p.as_deref().is_some_and(super::policy::is_stdout);
    if to_stdout(&args.plot) && to_stdout(&args.detail_plot) {
        anyhow::bail!(
            "--plot - and --detail-plot -: standard output holds one document; name a file for one of them"
        );
    }
    // A plot on standard output takes the summary's place there.
    let print_summary = !to_stdout(&args.plot) && !to_stdout(&args.detail_plot);
    for (flag, plot) in [("--plot", &args.plot), ("--detail-plot", &args.detail_plot)] {
        if let Some(p) = plot {
            super::policy::svg_output(p, flag, args.force)?;
        }
    }
    if args.log_trials && args.plot.is_none() && args.detail_plot.is_none() {
        anyhow::bail!(
            "--log-trials sets the trial axis of a plot: give --plot FILE.svg or --detail-plot FILE.svg too"
        );
    }
    let opts = cgrail::plot::PlotOptions {
        log_trials: args.log_trials,
    };
    let format = if args.json { Format::Json } else { args.format };
    let files = expand(&args.files)?;
    let recs = files
        .iter()
        .map(|f| cgrail::record::read_with_trials(f))
        .collect::<Result<Vec<_>, _>>()?;
    for r in &recs {
        if let Some(w) = r.warning() {
            eprintln!("cgrail: warning: {w}");
        }
    }
    let mut s = summary::summarize(&recs, args.every)?;
    for a in &s.aggregates {
        if let Some(cut) = &a.cut {
            eprintln!("cgrail: note: {}: {cut}", a.label);
        }
    }
    let evals = if args.eval {
        eval_curves(&files, &mut s.runs, args.eval_episodes)?
    } else {
        Vec::new()
    };
    match format {
        _ if !print_summary => {}
        Format::Text => print!("{}", summary::to_text(&s)),
        Format::Json => println!("{}", summary::to_json(&s)),
        Format::Csv => print!("{}", summary::to_csv(&s)),
    }
    if let Some(out) = &args.plot {
        // One panel per group (system and settings).
        let mut panels: Vec<cgrail::plot::Panel> = Vec::new();
        for (i, (r, run)) in recs.iter().zip(&s.runs).enumerate() {
            let curve = cgrail::metrics::curve(&r.records, s.every);
            let label = &s.groups[run.group].label;
            let k = match panels.iter().position(|p| &p.label == label) {
                Some(k) => k,
                None => {
                    panels.push(cgrail::plot::Panel {
                        label: label.clone(),
                        ..Default::default()
                    });
                    panels.len() - 1
                }
            };
            panels[k].curves.push(curve);
            panels[k].seeds.push(run.seed);
            if let Some(e) = evals.get(i) {
                panels[k].evals.push(e.clone());
            }
        }
        // The paper's order (Fig. 3 a-d): bandit, c-transfer, smart-c-bandit,
        // c-grail; the groups of one system in order of appearance.
        let rank = |label: &str| {
            let g = s.groups.iter().find(|g| g.label == label);
            let system = g.map_or("", |g| g.system.as_str());
            cgrail::agent::System::ALL
                .iter()
                .position(|x| x.name() == system)
        };
        panels.sort_by_key(|p| rank(&p.label));
        let svg = cgrail::plot::learning_curves_svg(&panels, &opts)?;
        super::policy::write(out, svg.as_bytes())?;
    }
    if let Some(out) = &args.detail_plot {
        let sphere = args.goal as usize;
        let h = &recs[0].header;
        let run = format!("{}, seed {}", h.system_name(), h.spec.seed);
        let svg = cgrail::plot::goal_detail_svg(&recs[0].records, sphere, s.every, &run, &opts)?;
        super::policy::write(out, svg.as_bytes())?;
    }
    Ok(ExitCode::SUCCESS)
}

/// Files as given; a directory stands for its `*.mcap` files (sorted by
/// name), leaving out Foxglove copies.
fn expand(args: &[PathBuf]) -> anyhow::Result<Vec<PathBuf>> {
    let mut out = Vec::new();
    for a in args {
        if a.is_dir() {
            let mut found: Vec<PathBuf> = std::fs::read_dir(a)
                .map_err(|e| cgrail::Error::io(a, e))?
                .filter_map(|e| e.ok().map(|e| e.path()))
                .filter(|p| {
                    let name = p
                        .file_name()
                        .map(|n| n.to_string_lossy().into_owned())
                        .unwrap_or_default();
                    name.ends_with(".mcap") && !name.ends_with(".foxglove.mcap")
                })
                .collect();
            found.sort();
            if found.is_empty() {
                anyhow::bail!("{}: no .mcap recordings in this directory", a.display());
            }
            out.extend(found);
        } else {
            out.push(a.clone());
        }
    }
    Ok(out)
}

/// `--eval`: each file's eval curve (at its checkpoints and its end), set
/// on its run too; an outside agent's recording has none (an empty curve,
/// with a note).
fn eval_curves(
    files: &[PathBuf],
    runs: &mut [summary::RunSummary],
    episodes: u32,
) -> anyhow::Result<Vec<Vec<cgrail::metrics::CurvePoint>>> {
    let mut evals = Vec::new();
    for (f, run) in files.iter().zip(runs.iter_mut()) {
        if run.outside {
            eprintln!(
                "cgrail: note: {}: an outside agent's recording has no checkpoints of an \
                 agent cgrail can run: no eval curve (cgrail.evaluate evaluates its policy)",
                f.display()
            );
            evals.push(Vec::new());
            continue;
        }
        let plan = cgrail::eval::EvalPlan {
            path: f.clone(),
            at: None,
            checkpoints: true,
            options: cgrail::eval::EvalOptions {
                episodes,
                ..Default::default()
            },
            // summarize uses the intact trials of a damaged file (and
            // warns): the eval curve does the same.
            partial: true,
        };
        let bar = super::progress::Progress::counting(
            format!("evaluating {}", f.display()),
            "goal-contexts",
        );
        let report = cgrail::eval::run_with_progress(&plan, &|d, t| bar.update(d, t));
        bar.finish();
        let curve = report?.curve();
        run.eval = Some(curve.clone());
        evals.push(curve);
    }
    Ok(evals)
}
