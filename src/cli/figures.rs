//! `snakephase figures`: builds figures of the catalogue (`figures::catalogue`),
//! writes `<id>.png` and data files beside it, an `index.html` gallery
//! (images, captions, parameters, claim status) and a summary table on stdout.
//! Every id is checked before any work starts; every file goes through
//! `export::write_atomic`.

use std::fmt::Write as _;
use std::path::PathBuf;
use std::time::Instant;

use anyhow::{Context as _, Result};

use super::parse::BackendArg;
use super::usage;
use snakephase::figures::{self, Entry, Env, FigureOutput, Options};
use snakephase::gpu::{Backend, Context};

/// Arguments of `snakephase figures`.
#[derive(Debug, clap::Args)]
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
    /// Figure width in inches (0.5..=40; text stays 10 pt, the panels get the room).
    #[arg(long)]
    pub width_in: Option<f32>,
    /// Figure height in inches (0.5..=40).
    #[arg(long)]
    pub height_in: Option<f32>,
    /// Print resolution in px per inch (25..=1200; replaces --scale, 100 dpi = scale 1).
    #[arg(long)]
    pub dpi: Option<f32>,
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
    /// Width and height (in) and resolution (px per inch) asked for.
    pub size: (Option<f32>, Option<f32>, Option<f32>),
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
        for (flag, v, lo, hi) in [
            ("--width-in", self.width_in, 0.5, 40.0),
            ("--height-in", self.height_in, 0.5, 40.0),
            ("--dpi", self.dpi, 25.0, 1200.0),
        ] {
            if let Some(v) = v.filter(|v| !(v.is_finite() && (lo..=hi).contains(v))) {
                return Err(usage(format!("{flag} {v} is outside {lo}..={hi}")));
            }
        }
        let backend = self.backend.into();
        Ok(Config {
            size: (self.width_in, self.height_in, self.dpi),
            entries,
            out_dir: self.out_dir.clone(),
            options: Options {
                res: self.res,
                scale: self.scale,
                quick: self.quick,
                published_layout: false,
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
    let t_all = Instant::now();
    let ctx = Context::new(cfg.backend).context("cannot create the GPU context")?;
    let env = Env { ctx: &ctx };
    let bar = indicatif::ProgressBar::new(cfg.entries.len() as u64);
    bar.set_style(
        indicatif::ProgressStyle::with_template("{bar:30} {pos}/{len} {msg} [{elapsed}]")
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
    );
    let mut done: Vec<Done> = Vec::new();
    for e in &cfg.entries {
        bar.set_message(e.id);
        let t = Instant::now();
        let mut out = (e.build)(&env, &cfg.options).with_context(|| format!("figure {}", e.id))?;
        out.figure = out.figure.scale(cfg.options.scale);
        let (w_in, h_in, dpi) = cfg.size;
        out.figure = out.figure.sized(w_in, h_in, dpi);
        out.figure = out
            .figure
            .meta("Title", format!("{} — {}", e.id, e.title))
            .meta("Comment", snakephase::export::command_line());
        let png = snakephase::render::render_png(&ctx, &out.figure)
            .with_context(|| format!("rendering {}", e.id))?;
        snakephase::export::write_atomic(&cfg.out_dir.join(format!("{}.png", e.id)), &png)?;
        for d in &out.data {
            snakephase::export::write_atomic(&cfg.out_dir.join(&d.name), &d.bytes)?;
        }
        done.push(Done {
            entry: *e,
            out,
            secs: t.elapsed().as_secs_f64(),
        });
        bar.inc(1);
    }
    bar.finish_and_clear();
    snakephase::export::write_atomic(
        &cfg.out_dir.join("index.html"),
        gallery_html(&done, &cfg).as_bytes(),
    )?;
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
        cfg.out_dir.join("index.html").display()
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
