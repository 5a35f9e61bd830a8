//! `snakephase figures`: builds figures of the catalogue (`figures::catalogue`),
//! writes `<id>.png` and data files beside it, an `index.html` gallery
//! (images, captions, parameters, claim status) and a summary table on stdout.
//! Every id and output path is checked before any work starts; all files
//! of a run go through one `export::OutputSet` and appear together when
//! every figure is built (a failure leaves none).

use std::fmt::Write as _;
use std::path::PathBuf;
use std::time::Instant;

use anyhow::{Context as _, Result};

use super::parse::BackendArg;
use super::usage;
use snakephase::export::{OutputKind, OutputSet};
use snakephase::figures::{self, Entry, Env, FigureOutput, Options};
use snakephase::gpu::{Backend, Context};

/// Arguments of `snakephase figures`.
#[derive(Debug, clap::Args)]
#[command(override_usage = "snakephase figures [OPTIONS] <IDS>...\n       \
    snakephase figures [OPTIONS] --all\n       \
    snakephase figures --list")]
pub struct Args {
    /// Figure ids (`fig04`, `supp-fig1`); see `--list`.
    pub ids: Vec<String>,
    /// Build every figure of the catalogue.
    #[arg(long)]
    pub all: bool,
    /// List the catalogue and exit.
    #[arg(long)]
    pub list: bool,
    /// Output folder.
    #[arg(long, default_value = "out/figures")]
    pub out_dir: PathBuf,
    /// Field grid points per axis for shape-space maps (16..=2048).
    #[arg(long, default_value_t = 256)]
    pub res: usize,
    /// Pixel scale of the PNGs (0.25..=4).
    #[arg(long, default_value_t = 1.0)]
    pub scale: f32,
    /// Reduced sizes and durations (as the golden tests use).
    #[arg(long)]
    pub quick: bool,
    /// GPU backend.
    #[arg(long, value_enum, ignore_case = true, default_value_t = BackendArg::Auto)]
    pub backend: BackendArg,
    /// Exit with code 1 when any claim fails (after writing every figure).
    #[arg(long)]
    pub strict: bool,
}

/// A validated request.
pub struct Config {
    /// The figures, in catalogue order.
    pub entries: Vec<Entry>,
    /// Output folder.
    pub out_dir: PathBuf,
    /// Build options.
    pub options: Options,
    /// Backend.
    pub backend: Backend,
    /// Whether a failed claim makes the command fail.
    pub strict: bool,
}

impl Args {
    /// Validates everything before any work starts.
    ///
    /// # Errors
    /// A [`super::UsageError`] naming the first problem.
    pub fn to_config(&self) -> Result<Config> {
        let cat = figures::catalogue();
        let entries: Vec<Entry> = if self.all {
            if !self.ids.is_empty() {
                return Err(usage("give either --all or figure ids, not both"));
            }
            cat
        } else {
            if self.ids.is_empty() {
                return Err(usage(
                    "no figures asked for (give ids such as fig04, or --all)",
                ));
            }
            let mut out: Vec<Entry> = Vec::new();
            for id in &self.ids {
                let e = cat.iter().find(|e| e.id == id).ok_or_else(|| {
                    let known: Vec<&str> = cat.iter().map(|e| e.id).collect();
                    usage(format!(
                        "unknown figure '{id}' (known: {})",
                        known.join(", ")
                    ))
                })?;
                if !out.iter().any(|o| o.id == e.id) {
                    out.push(*e);
                }
            }
            out
        };
        if !(16..=2048).contains(&self.res) {
            return Err(usage(format!("--res {} is outside 16..=2048", self.res)));
        }
        if !self.scale.is_finite() || !(0.25..=4.0).contains(&self.scale) {
            return Err(usage(format!("--scale {} is outside 0.25..=4", self.scale)));
        }
        let backend = self.backend.into();
        Ok(Config {
            entries,
            out_dir: self.out_dir.clone(),
            options: Options {
                res: self.res,
                scale: self.scale,
                quick: self.quick,
            },
            backend,
            strict: self.strict,
        })
    }
}

/// One built figure and its timing, for the table and the gallery.
struct Done {
    entry: Entry,
    out: FigureOutput,
    secs: f64,
}

/// The outputs known before any work: one PNG per figure and the gallery.
fn plan(cfg: &Config) -> Result<OutputSet> {
    let mut set = OutputSet::new();
    for e in &cfg.entries {
        set.plan(
            &cfg.out_dir.join(format!("{}.png", e.id)),
            OutputKind::new("figure", "png"),
        )
        .map_err(usage)?;
    }
    set.plan(
        &cfg.out_dir.join("index.html"),
        OutputKind::new("gallery", "html"),
    )
    .map_err(usage)?;
    Ok(set)
}

/// Builds, renders and stages one figure (its PNG and data files).
fn build_one(ctx: &Context, cfg: &Config, e: &Entry, set: &mut OutputSet) -> Result<Done> {
    let t = Instant::now();
    let env = Env { ctx };
    let mut out = (e.build)(&env, &cfg.options).with_context(|| format!("figure {}", e.id))?;
    out.figure = out.figure.scale(cfg.options.scale);
    out.figure = out
        .figure
        .meta("Title", format!("{} — {}", e.id, e.title))
        .meta("Comment", snakephase::export::command_line());
    let png = snakephase::render::render_png(ctx, &out.figure)
        .with_context(|| format!("rendering {}", e.id))?;
    set.stage(&cfg.out_dir.join(format!("{}.png", e.id)), &png)?;
    for d in &out.data {
        let path = cfg.out_dir.join(&d.name);
        set.plan(&path, OutputKind::any("figure data"))
            .with_context(|| format!("figure {}", e.id))?;
        set.stage(&path, &d.bytes)?;
    }
    Ok(Done {
        entry: *e,
        out,
        secs: t.elapsed().as_secs_f64(),
    })
}

/// Runs the command.
///
/// # Errors
/// Usage errors for bad input; GPU, build and I/O failures otherwise.
pub fn run(args: Args) -> Result<()> {
    if args.list {
        for e in figures::catalogue() {
            println!("{:<10} {}", e.id, e.title);
        }
        return Ok(());
    }
    let cfg = args.to_config()?;
    let mut set = plan(&cfg)?;
    let t_all = Instant::now();
    let ctx = Context::new(cfg.backend).context("cannot create the GPU context")?;
    let bar = indicatif::ProgressBar::new(cfg.entries.len() as u64);
    bar.set_style(
        indicatif::ProgressStyle::with_template("{bar:30} {pos}/{len} {msg} [{elapsed}]")
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
    );
    let mut done: Vec<Done> = Vec::new();
    for e in &cfg.entries {
        bar.set_message(e.id);
        done.push(build_one(&ctx, &cfg, e, &mut set)?);
        bar.inc(1);
    }
    bar.finish_and_clear();
    let index = cfg.out_dir.join("index.html");
    set.stage(&index, gallery_html(&done, &cfg).as_bytes())?;
    set.commit()?;
    print!("{}", summary_table(&done));
    let failed = done
        .iter()
        .flat_map(|d| d.out.claims.iter())
        .filter(|c| !c.passed)
        .count();
    println!(
        "{} figures in {:.1} s on {}; {} claim(s) failed; gallery: {}",
        done.len(),
        t_all.elapsed().as_secs_f64(),
        ctx.describe(),
        failed,
        index.display()
    );
    if cfg.strict && failed > 0 {
        anyhow::bail!("{failed} claim(s) failed (--strict)");
    }
    Ok(())
}

/// The summary on stdout: one row per claim (figure id, claim id, status,
/// build time of the figure on its first row, statement and measurement),
/// columns as wide as their longest entry.
fn summary_table(done: &[Done]) -> String {
    let wide = |f: &dyn Fn(&Done) -> Vec<usize>, head: &str| {
        done.iter()
            .flat_map(f)
            .chain([head.chars().count()])
            .max()
            .unwrap_or(0)
    };
    let wf = wide(&|d| vec![d.entry.id.chars().count()], "figure");
    let wc = wide(
        &|d| d.out.claims.iter().map(|c| c.id.chars().count()).collect(),
        "claim",
    );
    let mut s = String::new();
    let _ = writeln!(
        s,
        "{:<wf$} {:<wc$} {:<6} {:>7}  statement — measured",
        "figure", "claim", "status", "time"
    );
    for d in done {
        if d.out.claims.is_empty() {
            let _ = writeln!(
                s,
                "{:<wf$} {:<wc$} {:<6} {:>6.2}s  (no claim)",
                d.entry.id, "-", "-", d.secs
            );
        }
        for (k, c) in d.out.claims.iter().enumerate() {
            let time = if k == 0 {
                format!("{:.2}s", d.secs)
            } else {
                String::new()
            };
            let status = if c.passed { "ok" } else { "FAIL" };
            let _ = writeln!(
                s,
                "{:<wf$} {:<wc$} {:<6} {:>7}  {} — {}",
                d.entry.id, c.id, status, time, c.statement, c.measured
            );
        }
    }
    s
}

/// HTML-escapes text.
fn esc(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

fn gallery_html(done: &[Done], cfg: &Config) -> String {
    let mut h = String::new();
    h.push_str(
        "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">\
         <title>snakephase figures</title><style>\
         body{font-family:sans-serif;max-width:1150px;margin:1em auto;color:#222}\
         figure{border:1px solid #ccc;margin:1.5em 0;padding:.8em}\
         img{max-width:100%;height:auto}\
         .ok{color:#1a7f37}.fail{color:#c62828;font-weight:bold}\
         table{border-collapse:collapse;font-size:90%}td,th{border:1px solid #ddd;padding:2px 6px}\
         </style></head><body>\n",
    );
    let failed = done
        .iter()
        .flat_map(|d| d.out.claims.iter())
        .filter(|c| !c.passed)
        .count();
    let _ = writeln!(
        h,
        "<h1>snakephase figures</h1><p>{} figures, res {}, scale {}{}; {} claim(s) failed. \
         Command: <code>{}</code></p>",
        done.len(),
        cfg.options.res,
        cfg.options.scale,
        if cfg.options.quick { ", quick" } else { "" },
        failed,
        esc(&snakephase::export::command_line())
    );
    for d in done {
        let id = d.entry.id;
        let _ = writeln!(
            h,
            "<figure id=\"{id}\"><h2>{id}: {}</h2><img src=\"{id}.png\" alt=\"{id}\">\
             <figcaption><p>{}</p>",
            esc(d.entry.title),
            esc(&d.out.caption)
        );
        h.push_str("<ul>");
        for c in &d.out.claims {
            let (cls, st) = if c.passed {
                ("ok", "PASS")
            } else {
                ("fail", "FAIL")
            };
            let _ = write!(
                h,
                "<li><span class=\"{cls}\">{st}</span> <code>{}</code> {} — measured: {}</li>",
                esc(c.id),
                esc(&c.statement),
                esc(&c.measured)
            );
        }
        h.push_str("</ul><table><tr><th>parameter</th><th>value</th></tr>");
        for (k, v) in &d.out.params {
            let _ = write!(h, "<tr><td>{}</td><td>{}</td></tr>", esc(k), esc(v));
        }
        h.push_str("</table>");
        if !d.out.data.is_empty() {
            h.push_str("<p>data: ");
            for f in &d.out.data {
                let _ = write!(h, "<a href=\"{0}\">{0}</a> ", esc(&f.name));
            }
            h.push_str("</p>");
        }
        let _ = writeln!(h, "<p>built in {:.2} s</p></figcaption></figure>", d.secs);
    }
    h.push_str("</body></html>\n");
    h
}
