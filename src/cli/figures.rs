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

use super::common_args::GpuArgs;
use super::usage;
use crate::figures::{self, Entry, Env, FigureOutput, Options};
use snakephase::export::{OutputKind, OutputSet, Provenance};
use snakephase::gpu::{Backend, Context};

/// Arguments of `snakephase figures`.
#[derive(Debug, clap::Args)]
#[command(override_usage = "snakephase figures [OPTIONS] <IDS>...\n       \
    snakephase figures [OPTIONS] --all\n       \
    snakephase figures --list")]
pub(crate) struct Args {
    /// Figure ids (`fig04`, `supp-fig1`); see `--list`.
    pub(crate) ids: Vec<String>,
    /// Build every figure of the catalogue.
    #[arg(long)]
    pub(crate) all: bool,
    /// List the catalogue and exit.
    #[arg(long)]
    pub(crate) list: bool,
    /// Output folder.
    #[arg(long, default_value = "out/figures")]
    pub(crate) out_dir: PathBuf,
    /// Field grid points per axis for shape-space maps (16..=2048).
    #[arg(long, default_value_t = 256)]
    pub(crate) res: usize,
    /// Pixel scale of the PNGs (0.25..=4).
    #[arg(long, default_value_t = 1.0)]
    pub(crate) scale: f32,
    /// Figure width in inches (0.5..=40; text stays 10 pt, the panels get the room).
    #[arg(long)]
    pub(crate) width_in: Option<f32>,
    /// Figure height in inches (0.5..=40).
    #[arg(long)]
    pub(crate) height_in: Option<f32>,
    /// Print resolution in px per inch (25..=1200; replaces --scale, 100 dpi = scale 1).
    #[arg(long)]
    pub(crate) dpi: Option<f32>,
    /// Reduced sizes and durations (as the golden tests use).
    #[arg(long)]
    pub(crate) quick: bool,
    /// GPU backend.
    #[command(flatten)]
    pub(crate) gpu: GpuArgs,
    /// Exit with code 1 when any claim fails (after writing every figure).
    #[arg(long)]
    pub(crate) strict: bool,
}

/// A validated request.
pub(crate) struct Config {
    /// The figures, in catalogue order.
    pub(crate) entries: Vec<Entry>,
    /// Output folder.
    pub(crate) out_dir: PathBuf,
    /// Build options.
    pub(crate) options: Options,
    /// Backend.
    pub(crate) backend: Backend,
    /// The backend as given (`vulkan`, `gl`, `auto`), for the commands that
    /// rebuild a figure.
    pub(crate) backend_name: String,
    /// Whether a failed claim makes the command fail.
    pub(crate) strict: bool,
    /// Width and height (in) and resolution (px per inch) asked for.
    pub(crate) size: (Option<f32>, Option<f32>, Option<f32>),
}

impl Args {
    /// Validates everything before any work starts.
    ///
    /// # Errors
    /// A [`super::UsageError`] naming the first problem.
    pub(crate) fn to_config(&self) -> Result<Config> {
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
        let backend = self.gpu.backend();
        let backend_name = clap::ValueEnum::to_possible_value(&self.gpu.arg())
            .map_or_else(|| "auto".to_string(), |v| v.get_name().to_string());
        Ok(Config {
            size: (self.width_in, self.height_in, self.dpi),
            entries,
            out_dir: self.out_dir.clone(),
            backend_name,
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
    let (out, png) = render_one(ctx, cfg, e)?;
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

/// Builds figure `e` as `cfg` asks (scale, size, metadata) and renders it:
/// the figure's output and its PNG bytes.
///
/// # Errors
/// Build and render failures, naming the figure.
pub(crate) fn render_one(
    ctx: &Context,
    cfg: &Config,
    e: &Entry,
) -> Result<(FigureOutput, Vec<u8>)> {
    let env = Env { ctx };
    let mut out = (e.build)(&env, &cfg.options).with_context(|| format!("figure {}", e.id))?;
    out.figure = out.figure.scale(cfg.options.scale);
    let (w_in, h_in, dpi) = cfg.size;
    out.figure = out.figure.sized(w_in, h_in, dpi);
    out.figure = out
        .figure
        .meta("Title", format!("{} — {}", e.id, e.title))
        .meta("Comment", snakephase::export::command_line());
    let png = snakephase::render::render_png(ctx, &out.figure)
        .with_context(|| format!("rendering {}", e.id))?;
    Ok((out, png))
}

/// Runs the command.
///
/// # Errors
/// Usage errors for bad input; GPU, build and I/O failures otherwise.
pub(crate) fn run(args: Args) -> Result<()> {
    if args.list {
        let cat = figures::catalogue();
        let w = cat.iter().map(|e| e.id.chars().count()).max().unwrap_or(0);
        for e in cat {
            outln!("{:<w$}  {}", e.id, e.title);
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
    set.stage(
        &index,
        gallery_html(&done, &cfg, &ctx.provenance()).as_bytes(),
    )?;
    set.commit()?;
    out!("{}", summary_table(&done));
    let failed = done
        .iter()
        .flat_map(|d| d.out.claims.iter())
        .filter(|c| !c.passed)
        .count();
    outln!(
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
    let wt = wide(&|d| vec![format!("{:.2}s", d.secs).len()], "time").max(7);
    let mut s = String::new();
    let _ = writeln!(
        s,
        "{:<wf$} {:<wc$} {:<6} {:>wt$}  statement — measured",
        "figure", "claim", "status", "time"
    );
    for d in done {
        let secs = format!("{:.2}s", d.secs);
        if d.out.claims.is_empty() {
            let _ = writeln!(
                s,
                "{:<wf$} {:<wc$} {:<6} {secs:>wt$}  (no claim)",
                d.entry.id, "-", "-"
            );
        }
        for (k, c) in d.out.claims.iter().enumerate() {
            let time = if k == 0 { secs.as_str() } else { "" };
            let status = if c.passed { "ok" } else { "FAIL" };
            let _ = writeln!(
                s,
                "{:<wf$} {:<wc$} {:<6} {time:>wt$}  {} — {}",
                d.entry.id, c.id, status, c.statement, c.measured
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

/// Figure text markup (`α_{i+2}`, `dA_θ`, `x^2`: see
/// `snakephase::figure::text::parse_markup`) as escaped HTML with
/// `<sub>`/`<sup>`.
fn markup_html(s: &str) -> String {
    use snakephase::figure::text::{parse_markup, Shift};
    let mut h = String::new();
    for run in parse_markup(s) {
        let text = esc(&run.text);
        match run.shift {
            Shift::Normal => h.push_str(&text),
            Shift::Sub => {
                let _ = write!(h, "<sub>{text}</sub>");
            }
            Shift::Sup => {
                let _ = write!(h, "<sup>{text}</sup>");
            }
        }
    }
    h
}

/// The command that rebuilds one figure exactly as this run did.
fn regenerate_command(id: &str, cfg: &Config) -> String {
    format!(
        "snakephase figures {id} --res {} --scale {}{} --backend {}",
        cfg.options.res,
        cfg.options.scale,
        if cfg.options.quick { " --quick" } else { "" },
        cfg.backend_name
    )
}

const GALLERY_STYLE: &str = "body{font-family:sans-serif;max-width:1150px;margin:1em auto;color:#222}\
     figure{border:1px solid #ccc;margin:1.5em 0;padding:.8em}\
     img{max-width:100%;height:auto}\
     .ok{color:#1a7f37}.fail{color:#c62828;font-weight:bold}\
     table{border-collapse:collapse;font-size:90%}td,th{border:1px solid #ddd;padding:2px 6px;text-align:left}\
     td.num{text-align:right}code{background:#f4f4f4;padding:0 3px}";

/// The head of the gallery: what was run, where, and a summary table
/// (figure, title, claims passed/failed, build time) linking to each figure.
fn gallery_head(done: &[Done], cfg: &Config, prov: &Provenance) -> String {
    let mut h = String::new();
    let _ = writeln!(
        h,
        "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">\
         <title>snakephase figures</title><style>{GALLERY_STYLE}</style></head><body>"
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
    h.push_str("<table id=\"provenance\"><tr><th colspan=\"2\">provenance</th></tr>");
    for (k, v) in prov.metadata_pairs() {
        let _ = write!(h, "<tr><td>{}</td><td>{}</td></tr>", esc(&k), esc(&v));
    }
    h.push_str(
        "</table>\n<h2>Summary</h2><table id=\"summary\"><tr><th>figure</th>\
        <th>title</th><th>claims</th><th>time (s)</th></tr>\n",
    );
    for d in done {
        let id = d.entry.id;
        let pass = d.out.claims.iter().filter(|c| c.passed).count();
        let fail = d.out.claims.len() - pass;
        let claims = match (pass, fail) {
            (0, 0) => "—".to_string(),
            (p, 0) => format!("<span class=\"ok\">{p} pass</span>"),
            (p, f) => format!("<span class=\"fail\">{f} FAIL</span>, {p} pass"),
        };
        let _ = writeln!(
            h,
            "<tr><td><a href=\"#{id}\">{id}</a></td><td>{}</td><td>{claims}</td>\
             <td class=\"num\">{:.2}</td></tr>",
            markup_html(d.entry.title),
            d.secs
        );
    }
    h.push_str("</table>\n");
    h
}

/// One figure's section: image, caption, claims, parameters, data files,
/// the command that rebuilds it and its build time.
fn gallery_figure(d: &Done, cfg: &Config) -> String {
    let mut h = String::new();
    let id = d.entry.id;
    let _ = writeln!(
        h,
        "<figure id=\"{id}\"><h2>{id}: {}</h2><img src=\"{id}.png\" alt=\"{id}\">\
         <figcaption><p>{}</p>",
        markup_html(d.entry.title),
        markup_html(&d.out.caption)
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
            markup_html(&c.statement),
            markup_html(&c.measured)
        );
    }
    h.push_str("</ul><table><tr><th>parameter</th><th>value</th></tr>");
    for (k, v) in &d.out.params {
        let _ = write!(
            h,
            "<tr><td>{}</td><td>{}</td></tr>",
            markup_html(k),
            markup_html(v)
        );
    }
    h.push_str("</table>");
    if !d.out.data.is_empty() {
        h.push_str("<p>data: ");
        for f in &d.out.data {
            let _ = write!(h, "<a href=\"{0}\">{0}</a> ", esc(&f.name));
        }
        h.push_str("</p>");
    }
    let _ = writeln!(
        h,
        "<p>regenerate: <code class=\"regen\">{}</code></p>\
         <p>built in {:.2} s</p></figcaption></figure>",
        esc(&regenerate_command(id, cfg)),
        d.secs
    );
    h
}

/// The `index.html` gallery: [`gallery_head`], then every figure.
fn gallery_html(done: &[Done], cfg: &Config, prov: &Provenance) -> String {
    let mut h = gallery_head(done, cfg, prov);
    for d in done {
        h.push_str(&gallery_figure(d, cfg));
    }
    h.push_str("</body></html>\n");
    h
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::figures::Claim;
    use snakephase::figure::Figure;

    fn never(_: &Env, _: &Options) -> Result<FigureOutput> {
        anyhow::bail!("not built in tests")
    }

    fn done(id: &'static str, claims: Vec<Claim>, secs: f64) -> Done {
        Done {
            entry: Entry {
                id,
                title: "α_{2} against dA_θ",
                build: never,
            },
            out: FigureOutput::new(Figure::new(10, 10), "x^2 and α_{i+2}").claims(claims),
            secs,
        }
    }

    #[test]
    fn summary_columns_align_for_long_ids() {
        let rows = [
            done("fig04", vec![Claim::new("a", "s", "m", true)], 1.5),
            done(
                "supp-friction-very-long-id",
                vec![
                    Claim::new("a-much-longer-claim-id", "s", "m", false),
                    Claim::new("b", "s", "m", true),
                ],
                12345.678,
            ),
            done("fig05", Vec::new(), 0.25),
        ];
        let table = summary_table(&rows);
        eprintln!("{table}");
        let lines: Vec<&str> = table.lines().collect();
        let status_at = lines[0].find("status").unwrap();
        let time_end = lines[0].find("time").unwrap() + "time".len();
        for l in &lines[1..] {
            // The status cell starts under its header; a time cell, where the
            // row has one, ends under the header's end.
            let cell = l[status_at..].split(' ').next().unwrap_or_default();
            assert!(["ok", "FAIL", "-"].contains(&cell), "{table}");
            let time = &l[status_at + 6..time_end];
            assert!(time.trim().is_empty() || time.ends_with('s'), "{table}");
        }
    }

    #[test]
    fn gallery_marks_up_scripts_and_links_each_figure() {
        let cfg = Config {
            entries: Vec::new(),
            out_dir: PathBuf::from("out"),
            options: Options {
                res: 64,
                scale: 0.5,
                quick: true,
                published_layout: false,
            },
            backend: Backend::Vulkan,
            backend_name: "vulkan".into(),
            strict: false,
            size: (None, None, None),
        };
        let rows = [done("fig04", vec![Claim::new("a", "s", "m", false)], 1.0)];
        let mut prov = Provenance::build();
        prov.adapter = Some("lavapipe (Vulkan)".into());
        let h = gallery_html(&rows, &cfg, &prov);
        assert!(h.contains("α<sub>2</sub> against dA<sub>θ</sub>"), "{h}");
        assert!(h.contains("x<sup>2</sup>"), "{h}");
        assert!(h.contains("<a href=\"#fig04\">fig04</a>"), "{h}");
        assert!(h.contains("1 FAIL"), "{h}");
        assert!(
            h.contains("snakephase figures fig04 --res 64 --scale 0.5 --quick --backend vulkan")
        );
        assert!(
            h.contains("<td>adapter</td><td>lavapipe (Vulkan)</td>"),
            "{h}"
        );
    }
}
