//! `leaderboard.html`: the robustness scores as one offline page beside report.md — a sortable
//! table (mCE per scale, CE per scale and dataset), an inline SVG curve of the main error over
//! the levels per scale and dataset, and before/after sliders over clean and foggy views (image
//! files beside the page). CSS and the few lines of script are embedded: no network, no CDN.
//! Only numbers and names go in, so the same run gives the same bytes.

use crate::run::Results;
use crate::scores::{Scores, level_label};
use std::fmt::Write;

/// A before/after pair shown with a slider: file names relative to the page.
#[derive(Clone, Debug)]
pub struct Pair {
    /// `DATASET/SAMPLE_ID · CONDITION`.
    pub title: String,
    /// The clean left view.
    pub clean: String,
    /// The same view under the figures' fog condition.
    pub foggy: String,
}

/// The Okabe–Ito palette the figures use, one colour per model row (cycled).
const PALETTE: [&str; 8] = [
    "#0072B2", "#E69F00", "#009E73", "#CC79A7", "#56B4E9", "#D55E00", "#F0E442", "#000000",
];

const STYLE: &str = "body{font-family:'DejaVu Sans',Verdana,sans-serif;margin:2em;color:#222;max-width:72em}\
table{border-collapse:collapse;margin:1em 0}th,td{border:1px solid #ccc;padding:.3em .6em;text-align:right}\
th:first-child,td:first-child{text-align:left}th{background:#f3f3f3;cursor:pointer;user-select:none}\
th.asc::after{content:' \\25B2'}th.desc::after{content:' \\25BC'}tr:nth-child(even) td{background:#fafafa}\
.curves{display:flex;flex-wrap:wrap;gap:1em}.curves figure{margin:0}figcaption{font-size:.9em}\
.slider{position:relative;display:inline-block;line-height:0}.slider img{max-width:100%}\
.slider .top{position:absolute;left:0;top:0;clip-path:inset(0 50% 0 0)}\
.slider input{width:100%;margin-top:.4em}small{color:#666}.wide{overflow-x:auto}";

const SCRIPT: &str = "document.querySelectorAll('table.sortable th').forEach(function(th,i){\
th.addEventListener('click',function(){var t=th.closest('table'),b=t.tBodies[0],\
asc=!th.classList.contains('asc');t.querySelectorAll('th').forEach(function(h){h.classList.remove('asc','desc')});\
th.classList.add(asc?'asc':'desc');var rows=Array.prototype.slice.call(b.rows);\
rows.sort(function(x,y){var a=x.cells[i].dataset.v,c=y.cells[i].dataset.v;\
if(i===0){return asc?a.localeCompare(c):c.localeCompare(a)}\
if(a===''&&c==='')return 0;if(a==='')return 1;if(c==='')return -1;\
return asc?parseFloat(a)-parseFloat(c):parseFloat(c)-parseFloat(a)});\
rows.forEach(function(r){b.appendChild(r)})})});\
document.querySelectorAll('.slider input').forEach(function(s){s.addEventListener('input',function(){\
s.parentNode.querySelector('.top').style.clipPath='inset(0 '+(100-s.value)+'% 0 0)'})});\
var m=location.hash.match(/^#sort=(\\d+)(desc)?$/);if(m){var h=document.querySelectorAll('#board th')[+m[1]];\
if(h){h.click();if(m[2])h.click()}}";

/// Text safe inside HTML elements and attributes.
pub fn escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

fn cell(v: Option<f64>) -> String {
    match v {
        Some(v) => format!("<td data-v=\"{v}\">{v:.3}</td>"),
        None => "<td data-v=\"\">–</td>".into(),
    }
}

/// The main error of each model over a scale's levels on one dataset, as an SVG line chart.
fn curve(r: &Results, levels: &[String], errors: &[Vec<Option<f64>>], label: &str) -> String {
    let (w, h, pad) = (320.0, 200.0, 36.0);
    let all: Vec<f64> = errors.iter().flatten().flatten().copied().collect();
    let top = all.iter().copied().fold(0.0f64, f64::max).max(1e-9) * 1.05;
    let n = levels.len().max(2) as f64 - 1.0;
    let x = |k: usize| pad + (w - 1.5 * pad) * k as f64 / n;
    let y = |v: f64| h - pad - (h - 1.5 * pad) * v / top;
    let mut s = format!(
        "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{w}\" height=\"{h}\" viewBox=\"0 0 {w} {h}\" \
         role=\"img\" aria-label=\"{}\"><rect width=\"{w}\" height=\"{h}\" fill=\"#fff\"/>",
        escape(label)
    );
    let _ = write!(
        s,
        "<line x1=\"{pad}\" y1=\"{0:.1}\" x2=\"{1:.1}\" y2=\"{0:.1}\" stroke=\"#888\"/>\
         <line x1=\"{pad}\" y1=\"{2:.1}\" x2=\"{pad}\" y2=\"{0:.1}\" stroke=\"#888\"/>\
         <text x=\"2\" y=\"{3:.1}\" font-size=\"10\">{4:.2}</text><text x=\"2\" y=\"{0:.1}\" font-size=\"10\">0</text>",
        y(0.0),
        w - pad / 2.0,
        y(top),
        y(top) + 10.0,
        top
    );
    for (k, l) in levels.iter().enumerate() {
        let _ = write!(
            s,
            "<text x=\"{:.1}\" y=\"{:.1}\" font-size=\"9\" text-anchor=\"middle\">{}</text>",
            x(k),
            h - pad / 2.0,
            escape(l)
        );
    }
    for (mi, e) in errors.iter().enumerate() {
        let pts: Vec<String> = e
            .iter()
            .enumerate()
            .filter_map(|(k, v)| v.map(|v| format!("{:.1},{:.1}", x(k), y(v))))
            .collect();
        let colour = PALETTE[mi % PALETTE.len()];
        let _ = write!(
            s,
            "<polyline fill=\"none\" stroke=\"{colour}\" stroke-width=\"2\" points=\"{}\"><title>{}</title></polyline>",
            pts.join(" "),
            escape(&r.models[mi].label)
        );
    }
    s.push_str("</svg>");
    s
}

/// The whole page.
pub fn html(r: &Results, sc: &Scores, pairs: &[Pair]) -> String {
    let mut s = format!(
        "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>{t}</title>\
         <style>{STYLE}</style></head><body>\n<h1>{t}</h1>\n<p>Fog robustness: corruption error \
         CE = Σ error / Σ error of the reference <b>{rf}</b> over each scale's levels (lower is \
         better; the reference scores 1), mCE its mean over the datasets. Click a heading to \
         sort. Definitions: docs/metrics.md; numbers: scores.csv.</p>\n",
        t = escape(&r.title),
        rf = escape(&sc.reference)
    );
    // `#sort=K` (or `#sort=Kdesc`) in the address sorts by column K on load: a link to a
    // ranking, and what a headless browser can check without clicking.
    s.push_str(
        "<div class=\"wide\"><table class=\"sortable\" id=\"board\"><thead><tr><th>Method</th>",
    );
    for g in &sc.groups {
        let _ = write!(
            s,
            "<th>mCE {}</th><th>mRR {}</th>",
            escape(&g.name),
            escape(&g.name)
        );
    }
    for g in &sc.groups {
        for d in &g.datasets {
            let _ = write!(
                s,
                "<th>CE {} {}</th>",
                escape(&g.name),
                escape(&r.datasets[d.dataset].name)
            );
        }
    }
    s.push_str("</tr></thead><tbody>\n");
    for (mi, m) in r.models.iter().enumerate() {
        let l = escape(&m.label);
        let _ = write!(s, "<tr><td data-v=\"{l}\">{l}</td>");
        for g in &sc.groups {
            s.push_str(&cell(g.means[mi][0]));
            s.push_str(&cell(g.means[mi][2]));
        }
        for g in &sc.groups {
            for d in &g.datasets {
                s.push_str(&cell(d.ce[mi]));
            }
        }
        s.push_str("</tr>\n");
    }
    s.push_str("</tbody></table></div>\n<p>");
    for (mi, m) in r.models.iter().enumerate() {
        let _ = write!(
            s,
            "<span style=\"color:{}\">&#9632;</span> {} &nbsp; ",
            PALETTE[mi % PALETTE.len()],
            escape(&m.label)
        );
    }
    s.push_str("</p>\n");
    for g in &sc.groups {
        let levels: Vec<String> = g.levels.iter().map(|v| level_label(g.scheme, *v)).collect();
        let _ = writeln!(
            s,
            "<h2>{} <small>({})</small></h2>\n<div class=\"curves\">",
            escape(&g.name),
            g.scheme.name()
        );
        for d in &g.datasets {
            let name = &r.datasets[d.dataset].name;
            let label = format!("{} on {name}: {} per level", g.name, d.metric);
            let _ = writeln!(
                s,
                "<figure>{}<figcaption>{}</figcaption></figure>",
                curve(r, &levels, &d.errors, &label),
                escape(&label)
            );
        }
        s.push_str("</div>\n");
    }
    if !pairs.is_empty() {
        s.push_str("<h2>Clean and foggy</h2>\n<p>Drag the slider: clean on the left, fog on the right.</p>\n");
        for p in pairs {
            let _ = writeln!(
                s,
                "<figure><div class=\"slider\"><img src=\"{f}\" alt=\"foggy\"><img class=\"top\" src=\"{c}\" \
                 alt=\"clean\"><input type=\"range\" min=\"0\" max=\"100\" value=\"50\" aria-label=\"reveal\"></div>\
                 <figcaption>{t}</figcaption></figure>",
                f = escape(&p.foggy),
                c = escape(&p.clean),
                t = escape(&p.title)
            );
        }
    }
    let _ = write!(s, "<script>{SCRIPT}</script>\n</body></html>\n");
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_page_is_offline_and_holds_every_score() {
        let r = crate::scores::tests_support::results();
        let sc = crate::scores::compute(&r, "SGM").unwrap();
        let pairs = [Pair {
            title: "k/a · vis-s2".into(),
            clean: "lb-clean.png".into(),
            foggy: "lb-foggy.png".into(),
        }];
        let page = html(&r, &sc, &pairs);
        assert_eq!(page, html(&r, &sc, &pairs), "deterministic");
        // Nothing is fetched from elsewhere: no URL scheme but the SVG namespace.
        let without_ns = page.replace("http://www.w3.org/2000/svg", "");
        assert!(!without_ns.contains("http") && !without_ns.contains("//cdn"));
        // The table: Net's mCE 40/60 sorts by its full-precision value.
        assert!(
            page.contains("<td data-v=\"0.6666666666666666\">0.667</td>"),
            "{page}"
        );
        assert_eq!(page.matches("<polyline").count(), 2);
        assert!(page.contains("src=\"lb-foggy.png\"") && page.contains("type=\"range\""));
        assert_eq!(escape("a<b & \"c\""), "a&lt;b &amp; &quot;c&quot;");
    }
}
