//! `caudal keys`: every numeric design key with its unit, bounds, default and meaning.

use super::*;

/// List every numeric design key: its unit, bounds, default and meaning.
#[derive(Debug, Clone, clap::Args)]
pub struct KeysArgs {
    /// Print one JSON array (one object a key).
    #[arg(long)]
    json: bool,
}

/// `caudal keys`.
pub fn keys(args: KeysArgs, out: &mut dyn Write) -> Result<()> {
    use caudal::design::keys::{KEYS, KeyDefault, default_of};
    let rows: Vec<_> = KEYS.iter().map(|k| (k, default_of(k))).collect();
    if args.json {
        let v = caudal::design::registry_json();
        writeln!(out, "{}", serde_json::to_string_pretty(&v)?)?;
        return Ok(());
    }
    let width = rows.iter().map(|(k, _)| k.name.len()).max().unwrap_or(0);
    writeln!(
        out,
        "{:width$}  {:6}  {:22}  {:>12}  meaning",
        "key", "unit", "bounds", "default"
    )?;
    for (k, d) in &rows {
        let [lo, hi] = k.bounds;
        let bounds = format!(
            "{}{}, {}]{}",
            if k.open_low { "(" } else { "[" },
            num(lo),
            num(hi),
            if k.dependent { "*" } else { "" }
        );
        let default = match d {
            KeyDefault::Builtin(v) | KeyDefault::Effect(v) => num(*v),
            KeyDefault::Derived { value, .. } => format!("{}†", num(*value)),
            KeyDefault::Absent => "-".into(),
        };
        writeln!(
            out,
            "{:width$}  {:6}  {:22}  {:>12}  {}",
            k.name, k.unit, bounds, default, k.doc
        )?;
    }
    writeln!(
        out,
        "default: the built-in design's value, or for an effect's key the value its \
         [effects.NAME] section takes when the key is left out.\n\
         *: other keys narrow the range; validation names them.\n\
         †: follows from the rest of the design (the built-in's value shown):"
    )?;
    for (key, rule) in caudal::design::DERIVED_DEFAULTS {
        writeln!(out, "  {key} = {rule}")?;
    }
    writeln!(
        out,
        "\nthe effect catalog ([effects.NAME]; `caudal fit --free` takes the fittable keys, a \
         diagnosis searches the plausible ranges):"
    )?;
    for e in &caudal::design::catalog::CATALOG {
        let frame = match e.frame {
            caudal::design::catalog::Frame::Body => "body frame",
            caudal::design::catalog::Frame::World => "tank frame",
        };
        writeln!(out, "  {:20}  {frame}: {}", e.name, e.doc)?;
        let fit: Vec<String> = e
            .fittable
            .iter()
            .map(|k| match e.plausible_of(k) {
                Some([lo, hi]) => format!("{k} (plausible {}..{})", num(lo), num(hi)),
                None => k.to_string(),
            })
            .collect();
        writeln!(out, "  {:20}  fittable: {}", "", fit.join(", "))?;
    }
    Ok(())
}

/// A number as a person reads it: short, exact where it is short.
fn num(v: f64) -> String {
    let s = format!("{v}");
    if s.len() <= 10 { s } else { format!("{v:.4e}") }
}
