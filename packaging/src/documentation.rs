//! documentation/index.html: what the FMU does, its variables, and an fmpy example,
//! generated from the same variable table as modelDescription.xml.

use fmi_export::xml::format_real;
use fmi_export::{ModelDescription, Start};

fn escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// The interfaces the FMU offers, as the page names them.
fn interfaces<S>(d: &ModelDescription<S>) -> &'static str {
    if d.model_exchange {
        "Co-Simulation and Model Exchange"
    } else {
        "Co-Simulation"
    }
}

pub fn index_html<S>(d: &ModelDescription<S>) -> String {
    let mut rows = String::new();
    for (vr, v) in d.variables.iter().enumerate() {
        let start = match v.start {
            Some(Start::Real(x)) => format_real(x),
            Some(Start::Integer(i)) => i.to_string(),
            Some(Start::Boolean(b)) => b.to_string(),
            None => String::new(),
        };
        rows.push_str(&format!(
            "<tr><td><code>{}</code></td><td>{vr}</td><td>{}</td><td>{}</td><td>{}</td></tr>\n",
            escape(&v.name),
            v.causality.name(),
            escape(&start),
            escape(&v.description)
        ));
    }
    let mut clocks = String::new();
    if !d.clocks.is_empty() {
        clocks.push_str(
            "<h2>Clocks (FMI 3.0 only)</h2>\n<table><tr><th>name</th><th>causality</th><th>interval</th><th>description</th></tr>\n",
        );
        for c in &d.clocks {
            clocks.push_str(&format!(
                "<tr><td><code>{}</code></td><td>output</td><td>triggered</td><td>{}</td></tr>\n",
                escape(&c.name),
                escape(&c.description)
            ));
        }
        clocks.push_str("</table>\n");
    }
    format!(
        r#"<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8"><title>{id}</title>
<style>body{{font-family:sans-serif;max-width:60em;margin:2em auto}}td,th{{border-bottom:1px solid #ccc;padding:.2em .6em;text-align:left}}</style>
</head><body>
<h1>{id}</h1>
<p>{description}</p>
<p>FMI 2.0 {interfaces}, state dimension n = {n}, GUID <code>{guid}</code>. Variable
communication step sizes, first-order input interpolation (canInterpolateInputs), output
derivatives of order 1, FMU state get/set/serialize. Log categories: logEvents,
logStatusWarning, logStatusError, logAll.</p>
{model_text}<h2>Variables</h2>
<table><tr><th>name</th><th>value reference</th><th>causality</th><th>start</th><th>description</th></tr>
{rows}</table>
{clocks}<h2>Example (fmpy)</h2>
<pre>{example}</pre>
</body></html>
"#,
        id = d.model_identifier,
        description = escape(d.description),
        n = d.dimension,
        guid = d.guid,
        interfaces = interfaces(d),
        model_text = d.documentation.model_html,
        example = escape(d.documentation.example),
    )
}
