//! `--config FILE.toml`: a command's options read from a file with the same
//! names (`-` written `_`), under the flags. The option struct is declared
//! once, deriving both `clap::Args` and `serde::Deserialize`; the keys a file
//! may hold are that struct's clap argument ids, so a key the command does
//! not know is rejected even through `#[serde(flatten)]` (where serde's own
//! `deny_unknown_fields` does not apply).

use std::path::Path;

use serde::de::DeserializeOwned;

use super::usage;

/// Options that merge a file's values under the flags' ones.
pub(crate) trait Merge {
    /// `self` (the flags) over `file`: a value given as a flag wins; a list
    /// given as flags replaces the file's; a switch is on if either sets it.
    #[must_use]
    fn merge(self, file: Self) -> Self;
}

/// Implements [`Merge`] field by field: `opt` fields are `Option`s (flag
/// or file), `list` fields are `Vec`s (flags if any, else file), `switch`
/// fields are `bool`s (either), `nested` fields implement [`Merge`], `own`
/// fields are taken from the flags.
macro_rules! impl_merge {
    ($ty:ty { $(opt: $($o:ident),*;)? $(list: $($l:ident),*;)? $(switch: $($s:ident),*;)? $(nested: $($n:ident),*;)? $(own: $($w:ident),*;)? }) => {
        impl $crate::cli::config::Merge for $ty {
            fn merge(self, file: Self) -> Self {
                Self {
                    $($($o: self.$o.or(file.$o),)*)?
                    $($($l: if self.$l.is_empty() { file.$l } else { self.$l },)*)?
                    $($($s: self.$s || file.$s,)*)?
                    $($($n: $crate::cli::config::Merge::merge(self.$n, file.$n),)*)?
                    $($($w: self.$w,)*)?
                }
            }
        }
    };
}
pub(crate) use impl_merge;

/// The flags `flags` over the file at `config`, if any. Keys of the file
/// must be argument ids of `T` other than `flag_only` (options that only
/// make sense on the command line, such as `config` itself).
///
/// # Errors
/// Usage errors for an unreadable file, invalid TOML, an unknown key or a
/// value of the wrong type.
pub(crate) fn merged<T>(flags: T, config: Option<&Path>, flag_only: &[&str]) -> anyhow::Result<T>
where
    T: Merge + DeserializeOwned + clap::Args,
{
    match config {
        None => Ok(flags),
        Some(p) => Ok(flags.merge(read::<T>(p, flag_only)?)),
    }
}

/// The largest config file read, bytes.
pub(crate) const MAX_CONFIG_BYTES: u64 = 1 << 20;

/// The text of a config file: a regular file of at most
/// [`MAX_CONFIG_BYTES`] bytes (never `/dev/zero`, a FIFO or a folder).
fn read_text(path: &Path) -> anyhow::Result<String> {
    let bytes = snakephase::export::read_input(path, "config", MAX_CONFIG_BYTES).map_err(usage)?;
    String::from_utf8(bytes).map_err(|_| {
        usage(format!(
            "cannot read config {}: not UTF-8 text",
            path.display()
        ))
    })
}

/// Reads a config file into `T`, checking its keys against `T`'s arguments.
fn read<T: DeserializeOwned + clap::Args>(path: &Path, flag_only: &[&str]) -> anyhow::Result<T> {
    let text = read_text(path)?;
    let bad = |msg: String| usage(format!("config {}: {msg}", path.display()));
    let table: toml::Table = toml::from_str(&text).map_err(|e| bad(e.message().to_string()))?;
    let cmd = T::augment_args(clap::Command::new("config"));
    let known: Vec<&str> = cmd
        .get_arguments()
        .map(|a| a.get_id().as_str())
        .filter(|id| !flag_only.contains(id))
        .collect();
    if let Some(key) = table.keys().find(|k| !known.contains(&k.as_str())) {
        return Err(bad(format!(
            "unknown key `{key}`, expected one of {}",
            known
                .iter()
                .map(|k| format!("`{k}`"))
                .collect::<Vec<_>>()
                .join(", ")
        )));
    }
    toml::Value::Table(table)
        .try_into()
        .map_err(|e: toml::de::Error| bad(e.message().to_string()))
}

#[cfg(test)]
mod tests {
    use std::path::PathBuf;

    use serde::Deserialize;

    use super::*;

    #[derive(Debug, Default, clap::Args, Deserialize)]
    #[serde(default)]
    struct Inner {
        #[arg(long)]
        depth: Option<f64>,
    }

    #[derive(Debug, Default, clap::Parser, Deserialize)]
    #[serde(default)]
    struct Outer {
        #[arg(long)]
        #[serde(skip)]
        config: Option<PathBuf>,
        #[arg(long)]
        links: Option<usize>,
        #[arg(long)]
        gait: Vec<String>,
        #[arg(long)]
        rates: bool,
        #[command(flatten)]
        #[serde(flatten)]
        inner: Inner,
    }

    impl_merge!(Outer { opt: links; list: gait; switch: rates; nested: inner; own: config; });
    impl_merge!(Inner { opt: depth; });

    fn file(text: &str) -> PathBuf {
        static N: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);
        let n = N.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        let p =
            std::env::temp_dir().join(format!("snakephase-config-{}-{n}.toml", std::process::id()));
        std::fs::write(&p, text).unwrap();
        p
    }

    #[test]
    fn flags_override_the_file_and_lists_replace() {
        use clap::Parser as _;
        let p = file("links = 4\ngait = [\"a\", \"b\"]\ndepth = 2.5\nrates = true\n");
        let flags = Outer::parse_from(["x", "--links", "5"]);
        let m = merged(flags, Some(&p), &["config"]).unwrap();
        assert_eq!(m.links, Some(5));
        assert_eq!(m.gait, ["a", "b"]);
        assert!(m.rates);
        assert_eq!(m.inner.depth, Some(2.5));
        let flags = Outer::parse_from(["x", "--gait", "c", "--depth", "1"]);
        let m = merged(flags, Some(&p), &["config"]).unwrap();
        assert_eq!(
            (m.links, m.gait, m.inner.depth),
            (Some(4), vec!["c".into()], Some(1.0))
        );
    }

    #[test]
    fn unknown_keys_are_rejected_also_through_flatten() {
        use clap::Parser as _;
        for text in [
            "wobble = 1\n",
            "config = \"x.toml\"\n",
            "[inner]\ndepth = 1\n",
        ] {
            let p = file(text);
            let err = merged(Outer::parse_from(["x"]), Some(&p), &["config"]).unwrap_err();
            assert!(err.to_string().contains("unknown key"), "{text}: {err}");
        }
        for text in ["links = \"four\"\n", "gait = [\"a\", 2]\n"] {
            let p = file(text);
            let err = merged(Outer::parse_from(["x"]), Some(&p), &["config"]).unwrap_err();
            assert!(err.to_string().contains("config"), "{text}: {err}");
        }
        let p = file("links = \"four\"\n");
        let err = merged(Outer::parse_from(["x"]), Some(&p), &["config"]).unwrap_err();
        assert!(err.to_string().contains("config"), "{err}");
    }

    #[test]
    fn only_small_regular_files_are_read() {
        use clap::Parser as _;
        for p in ["/dev/zero", "/dev/null", "/tmp"] {
            let err =
                merged(Outer::parse_from(["x"]), Some(Path::new(p)), &["config"]).unwrap_err();
            assert!(err.to_string().contains("not a regular file"), "{p}: {err}");
        }
        let p = file(&"# padding\n".repeat(120_000));
        let err = merged(Outer::parse_from(["x"]), Some(&p), &["config"]).unwrap_err();
        assert!(err.to_string().contains("over 1 MiB"), "{err}");
    }
}
