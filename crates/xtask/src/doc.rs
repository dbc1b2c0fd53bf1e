//! `documentation/index.html` of an FMU: Markdown (the model text in `crates/xtask/doc/`, the
//! interface tables generated from the variable table, the figure of the reference run, the
//! platforms) rendered to HTML with pulldown-cmark. Used by xtask only: nothing of it is in the
//! FMU binaries.

use std::fmt::Write;

use fmi2::{Causality, Kind, Logger, Slave, Variability};
use pulldown_cmark::{Options, Parser, html};

use crate::reference::Experiment;

const PLATFORMS: &str = include_str!("../doc/platforms.md");

/// The whole page of model `T`: `model_md` is its text, `panels` the signals of the figure.
pub fn page<T: Slave>(model_md: &str, exp: &Experiment, panels: &[(&str, &[&str])]) -> Result<String, String> {
    let info = T::INFO;
    let mut md = String::new();
    let _ = writeln!(md, "# {} {}\n\n{}\n", info.model_identifier, info.version, info.description);
    let _ = writeln!(
        md,
        "FMI 2.0 co-simulation FMU; GUID `{}`; author {}; license {}.\n",
        fmi2::guid::<T>(),
        info.author,
        info.license
    );
    md.push_str(model_md);
    md.push('\n');
    let id = info.model_identifier;
    let _ = writeln!(
        md,
        "## Reference run\n\n{}. The FMU carries it under the FMI-LS-REF layered standard in \
         `extra/org.fmi-standard.fmi-ls-ref/`: `experiments.xml` (start 0 s, stop {} s, step {} s), \
         the inputs `{id}_in.csv` and the reference outputs `{id}_ref.csv`, computed with this FMU's \
         code through its FMI state machine. Replay it, for example, with fmpy (which plots at most \
         17 signals: name them)\n\n\
         ```\nfmpy simulate {id}.fmu --input-file {id}_in.csv --stop-time {} --output-interval {} \
         --output-variables {} --show-plot\n```\n",
        exp.description,
        exp.stop,
        exp.step,
        exp.stop,
        exp.step,
        exp.reference.names[1..].iter().take(6).cloned().collect::<Vec<_>>().join(" ")
    );
    md.push_str(&figure(exp, panels)?);
    md.push_str("\n\n## Interface\n\n");
    md.push_str(&tables::<T>()?);
    md.push('\n');
    md.push_str(PLATFORMS);
    let mut body = String::new();
    html::push_html(&mut body, Parser::new_ext(&md, Options::ENABLE_TABLES));
    Ok(format!(
        "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>{id}</title>\n<style>\
         body{{font-family:sans-serif;max-width:75em;margin:auto;padding:0 1em}}table{{border-collapse:collapse}}\
         td,th{{border:1px solid #ccc;padding:2px 6px;font-size:90%;vertical-align:top}}\
         code{{background:#f4f4f4}}svg text{{font-family:sans-serif;font-size:11px}}</style></head><body>\n{body}</body></html>\n"
    ))
}

fn esc(s: &str) -> String {
    s.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;").replace('|', "\\|")
}

fn num(x: f64) -> String {
    format!("{x}")
}

/// Which variables go into a table.
type Select = fn(Causality, Variability) -> bool;

/// Markdown tables of the inputs, outputs, parameters and other variables.
fn tables<T: Slave>() -> Result<String, String> {
    let model = T::instantiate(None, &Logger::silent())?;
    let groups: [(&str, Select); 5] = [
        ("Inputs", |c, _| c == Causality::Input),
        ("Outputs", |c, _| c == Causality::Output),
        ("Tunable parameters", |c, v| c == Causality::Parameter && v == Variability::Tunable),
        ("Fixed parameters", |c, v| c == Causality::Parameter && v != Variability::Tunable),
        ("Other variables (readable)", |c, _| {
            !matches!(c, Causality::Input | Causality::Output | Causality::Parameter)
        }),
    ];
    let mut md = String::new();
    for (title, select) in groups {
        let vars: Vec<_> = T::variables().iter().filter(|v| select(v.causality, v.variability)).collect();
        if vars.is_empty() {
            continue;
        }
        let _ = writeln!(
            md,
            "### {title} ({})\n\n| name | type | unit | start | range | description |\n|---|---|---|---|---|---|",
            vars.len()
        );
        for v in vars {
            let (ty, unit, start, range) = match &v.kind {
                Kind::Real { unit, min, max, get, .. } => (
                    "Real".to_string(),
                    unit.unwrap_or("").to_string(),
                    v.has_start().then(|| num(get(&model))),
                    range(min.map(num), max.map(num)),
                ),
                Kind::Integer { min, max, get, .. } => (
                    "Integer".to_string(),
                    String::new(),
                    v.has_start().then(|| get(&model).to_string()),
                    range(min.map(|x| x.to_string()), max.map(|x| x.to_string())),
                ),
                Kind::Boolean { get, .. } => (
                    "Boolean".to_string(),
                    String::new(),
                    v.has_start().then(|| get(&model).to_string()),
                    String::new(),
                ),
                Kind::Enumeration { type_name, items, get, .. } => (
                    format!("Enumeration {type_name}"),
                    String::new(),
                    v.has_start().then(|| {
                        let k = get(&model);
                        items.get((k - 1).max(0) as usize).map(|(n, _)| format!("{n} ({k})")).unwrap_or(k.to_string())
                    }),
                    items.iter().enumerate().map(|(i, (n, _))| format!("{}={n}", i + 1)).collect::<Vec<_>>().join(", "),
                ),
            };
            let _ = writeln!(
                md,
                "| `{}` | {} | {} | {} | {} | {} |",
                v.name,
                ty,
                esc(&unit),
                start.unwrap_or_default(),
                esc(&range),
                esc(v.description)
            );
        }
        md.push('\n');
    }
    Ok(md)
}

fn range(min: Option<String>, max: Option<String>) -> String {
    match (min, max) {
        (None, None) => String::new(),
        (a, b) => format!("[{}, {}]", a.unwrap_or("−∞".into()), b.unwrap_or("∞".into())),
    }
}

/// An SVG figure of the reference run: one panel per entry of `panels` (title, signals).
fn figure(exp: &Experiment, panels: &[(&str, &[&str])]) -> Result<String, String> {
    const W: f64 = 720.0;
    const PH: f64 = 110.0;
    const L: f64 = 70.0;
    const R: f64 = 10.0;
    const COLORS: [&str; 4] = ["#1f77b4", "#d62728", "#2ca02c", "#9467bd"];
    let all = |name: &str| exp.reference.column(name).or_else(|| exp.stimuli.column(name));
    let (t0, t1) = (0.0, exp.stop);
    let h_total = panels.len() as f64 * (PH + 30.0) + 20.0;
    let mut s = format!(
        "<figure><svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{W}\" height=\"{h_total}\" viewBox=\"0 0 {W} {h_total}\">"
    );
    for (p, (title, names)) in panels.iter().enumerate() {
        let y0 = p as f64 * (PH + 30.0) + 20.0;
        let mut series = Vec::new();
        for n in names.iter() {
            let ys = all(n).ok_or_else(|| format!("figure: no signal {n}"))?;
            let ts = if exp.reference.column(n).is_some() {
                exp.reference.column("time")
            } else {
                exp.stimuli.column("time")
            }
            .ok_or("figure: no time column")?;
            series.push((n, ts, ys));
        }
        let lo = series.iter().flat_map(|(_, _, y)| y.iter().copied()).fold(f64::INFINITY, f64::min);
        let hi = series.iter().flat_map(|(_, _, y)| y.iter().copied()).fold(f64::NEG_INFINITY, f64::max);
        let pad = if hi > lo { 0.05 * (hi - lo) } else { 0.5 * lo.abs().max(1.0) };
        let (lo, hi) = (lo - pad, hi + pad);
        let x = |t: f64| L + (t - t0) / (t1 - t0) * (W - L - R);
        let y = |v: f64| y0 + PH - (v - lo) / (hi - lo) * PH;
        let _ = write!(
            s,
            "<rect x=\"{L}\" y=\"{y0}\" width=\"{}\" height=\"{PH}\" fill=\"none\" stroke=\"#888\"/>\
             <text x=\"{L}\" y=\"{}\">{}</text><text x=\"{}\" y=\"{}\" text-anchor=\"end\">{}</text>\
             <text x=\"{}\" y=\"{}\" text-anchor=\"end\">{}</text>",
            W - L - R,
            y0 - 4.0,
            esc_xml(title),
            L - 4.0,
            y0 + 10.0,
            short(hi),
            L - 4.0,
            y0 + PH,
            short(lo)
        );
        for (i, (name, ts, ys)) in series.iter().enumerate() {
            let pts: Vec<String> = ts.iter().zip(ys).map(|(t, v)| format!("{:.1},{:.1}", x(*t), y(*v))).collect();
            let c = COLORS[i % COLORS.len()];
            let _ = write!(
                s,
                "<polyline fill=\"none\" stroke=\"{c}\" stroke-width=\"1.2\" points=\"{}\"/>\
                 <text x=\"{}\" y=\"{}\" fill=\"{c}\" text-anchor=\"end\">{}</text>",
                pts.join(" "),
                W - R - 4.0,
                y0 + 12.0 + 12.0 * i as f64,
                esc_xml(name)
            );
        }
        let ticks = 10;
        for k in 0..=ticks {
            let t = t0 + (t1 - t0) * k as f64 / ticks as f64;
            let _ = write!(
                s,
                "<text x=\"{:.1}\" y=\"{}\" text-anchor=\"middle\">{}</text>",
                x(t),
                y0 + PH + 12.0,
                short(t)
            );
        }
    }
    let _ =
        write!(s, "</svg><figcaption>Reference run (time in s): {}</figcaption></figure>", esc_xml(exp.description));
    Ok(s)
}

fn short(x: f64) -> String {
    let a = x.abs();
    if a != 0.0 && !(1e-3..1e5).contains(&a) { format!("{x:.3e}") } else { format!("{}", (x * 1e4).round() / 1e4) }
}

fn esc_xml(s: &str) -> String {
    s.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;")
}

#[cfg(test)]
mod tests {
    use fmi2::Slave;

    /// The descriptions cite the repository's docs or the papers, never the external "spec":
    /// they are shown verbatim in the interface tables.
    #[test]
    fn no_description_cites_the_external_spec() {
        let cites = |d: &str| d.split(|c: char| !c.is_alphanumeric()).any(|w| w == "spec");
        assert!(cites("Engine speed (spec §1.1)") && !cites("specific heat"));
        let plant = airpath::fmu::DieselAirPath::variables().iter().map(|v| (v.name, v.description));
        let ctrl = ftc::fmu::AirPathFTC::variables().iter().map(|v| (v.name, v.description));
        let items = <ftc::Algorithm as fmi2::FmiEnum>::ITEMS
            .iter()
            .chain(<ftc::Discretisation as fmi2::FmiEnum>::ITEMS)
            .chain(<ftc::params::SetpointSource as fmi2::FmiEnum>::ITEMS)
            .chain(<airpath::solver::SolverKind as fmi2::FmiEnum>::ITEMS)
            .copied();
        for (name, d) in plant.chain(ctrl).chain(items) {
            assert!(!cites(d), "{name}: {d}");
        }
    }
}
