//! The figures of the paper crate on the geometry they are drawn with: Figure 5's lines
//! are those its caption names, Figure 8 has its number, units and a W-MSR line that
//! shows under ET-W-MSR's, and the section's table and scenario copies say what the page
//! says of them.
use auxlayer_paper::against::{self, error_panel, CASES};
use auxlayer_paper::report::{
    against_table, look_words, tradeoff_figure, tradeoff_key, Tradeoff, DIFFERENCE_LINES,
    ERROR_LINES, EVENT_LINES, LIMIT_STYLE, ZERO_LABEL, ZERO_STYLE,
};
use auxlayer_plot::{layout, Figure, Style};
use std::sync::OnceLock;

fn runs() -> &'static [against::Compared] {
    static RUNS: OnceLock<Vec<against::Compared>> = OnceLock::new();
    RUNS.get_or_init(|| against::run().unwrap())
}

/// A sweep of 13 gains over [0, 6] whose constraints fail beyond 5.1.
fn sweep() -> Tradeoff {
    let betas: Vec<f64> = (0..=12).map(|k| f64::from(k) * 0.5).collect();
    let eq: Vec<f64> = betas.iter().map(|b| 12.3 / (1.0 + 0.9 * b)).collect();
    Tradeoff {
        physical: betas.iter().map(|b| 20.0 + 200.0 * b).collect(),
        auxiliary: betas.iter().map(|b| 30.0 + 1500.0 * b).collect(),
        at_end: eq
            .iter()
            .enumerate()
            .map(|(k, e)| e + 0.01 * (k % 3) as f64)
            .collect(),
        last_tenth: eq.iter().map(|e| e + 0.02).collect(),
        equilibrium: eq,
        betas,
        limit: Some(5.1),
        t_end: 20.0,
    }
}

/// The legend label of every series of a figure, with its look as drawn.
fn drawn(fig: &Figure) -> Vec<Vec<(String, String)>> {
    let lay = layout(fig).unwrap();
    fig.panels
        .iter()
        .zip(&lay.panels)
        .map(|(p, l)| {
            p.series
                .iter()
                .zip(&l.looks)
                .map(|(s, look)| {
                    (
                        s.label.clone().unwrap_or_default(),
                        look_words(look.style, look.marker),
                    )
                })
                .collect()
        })
        .collect()
}

#[test]
fn figure_5_draws_each_line_as_its_caption_says() {
    let fig = tradeoff_figure(&sweep());
    let key = tradeoff_key();
    let panels = drawn(&fig);
    assert_eq!(panels.len(), 3);
    for (lines, series) in [&EVENT_LINES[..], &ERROR_LINES, &DIFFERENCE_LINES]
        .iter()
        .zip(&panels)
    {
        assert_eq!(lines.len(), series.len());
        for (line, (label, look)) in lines.iter().zip(series) {
            assert_eq!(line.label, label);
            // The caption names the look the line was drawn with.
            let said = format!("{} ({look})", line.what);
            assert!(key.contains(&said), "the caption lacks {said:?}: {key}");
        }
    }
    // One dotted thing stands for x*: the equilibrium's line, and below it the zero of
    // the differences from x*. The limit of the constraints is dashed in every panel.
    let lay = layout(&fig).unwrap();
    for (k, (p, l)) in fig.panels.iter().zip(&lay.panels).enumerate() {
        for (s, look) in p.series.iter().zip(&l.looks) {
            if look.style == Style::Dotted {
                let label = s.label.clone().unwrap_or_default();
                assert!(label.contains("x*"), "panel {k}: {label} is dotted");
            }
        }
        assert_eq!(l.ref_styles.len(), p.ref_lines.len(), "panel {k}");
        for (r, style) in p.ref_lines.iter().zip(&l.ref_styles) {
            if r.horizontal {
                assert_eq!(r.label, ZERO_LABEL, "panel {k}");
                assert_eq!(*style, ZERO_STYLE, "panel {k}: the zero line");
            } else {
                assert_eq!(
                    *style, LIMIT_STYLE,
                    "panel {k}: the limit at beta = {}",
                    r.value
                );
            }
        }
    }
    assert!(key.contains(&format!(
        "x* itself the {} zero line",
        look_words(ZERO_STYLE, None)
    )));
    assert!(key.contains(&format!(
        "The {} vertical line",
        look_words(LIMIT_STYLE, None)
    )));
}

#[test]
fn figure_8_is_numbered_with_units_and_w_msr_shows_under_et_w_msr() {
    let fig = against::figure(runs());
    assert!(fig.title.starts_with("Figure 8. "), "{}", fig.title);
    for p in &fig.panels {
        assert!(
            p.y_label.ends_with(" [-]"),
            "y axis without its unit: {}",
            p.y_label
        );
        assert!(p.title.is_some());
    }
    // On the same numbers the two lines still differ in dash (the legend draws the looks
    // of the plot), W-MSR's drawn wider.
    let o = &runs()[0].outcomes;
    let mut same = o.clone();
    let w = same.iter().position(|o| o.protocol == "w-msr").unwrap();
    let e = same.iter().position(|o| o.protocol == "et-w-msr").unwrap();
    same[e].error = same[w].error.clone();
    same[e].t = same[w].t.clone();
    let panel = error_panel("max_i |x_i - x0| [-]", &same, against::BAND);
    assert!(panel.series[w].width > panel.series[e].width);
    let fig = Figure::new("Figure 8.", "time t [s]").panel(panel);
    let looks = &layout(&fig).unwrap().panels[0].looks;
    assert_ne!(
        (looks[w].style, looks[w].marker),
        (looks[e].style, looks[e].marker),
        "W-MSR and ET-W-MSR drawn alike"
    );
}

/// The band is drawn where some protocol comes near it; where every error stays a
/// decade above it, it is left out (it would squeeze the curves into the axis's top)
/// and the panel's title says so.
#[test]
fn the_band_is_drawn_only_where_an_error_comes_near_it() {
    let fig = against::figure(runs());
    for (c, p) in runs().iter().zip(&fig.panels) {
        let smallest = c
            .outcomes
            .iter()
            .flat_map(|o| o.error.iter().copied())
            .fold(f64::INFINITY, f64::min);
        let far = smallest > 10.0 * against::BAND;
        let title = p.title.clone().unwrap_or_default();
        assert_eq!(p.ref_lines.is_empty(), far, "{}: {title}", c.sc.name);
        assert_eq!(title.contains("below the axis"), far, "{title}");
    }
    // The paper's graph: no protocol reaches the band; the ring: W-MSR does.
    assert!(fig.panels[0].ref_lines.is_empty());
    assert!(!fig.panels[1].ref_lines.is_empty());
}

#[test]
fn only_et_w_msr_s_link_messages_are_counted_in_the_table() {
    let t = against_table(runs());
    let col = t.header.iter().position(|h| h == "link_messages").unwrap();
    for r in &t.rows {
        let cell = &r[col];
        if r[1] == "et-w-msr" {
            assert!(cell.parse::<u64>().is_ok(), "{r:?}");
        } else {
            assert_eq!(cell, "continuous", "{r:?}");
        }
    }
}

#[test]
fn the_compare_scenarios_are_copied_under_the_names_the_page_gives() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("scenarios");
    let list = auxlayer_paper::reproduce::write_compare_scenarios(&out).unwrap();
    assert_eq!(list.len(), CASES.len());
    for case in &CASES {
        let name = std::path::Path::new(case.path).file_name().unwrap();
        let text = std::fs::read_to_string(out.join(name)).unwrap();
        assert!(text.ends_with(case.text));
        assert!(text.contains(&format!("auxlayer compare {}", out.join(name).display())));
    }
}
