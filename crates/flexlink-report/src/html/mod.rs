//! `report.html`: one self-contained page per output directory (inline SVG figures,
//! styles and script; a Content-Security-Policy that forbids any network access), with
//! the metrics, the scenario as resolved, every figure, and for runs an animation of the
//! link. `#run-selftest` in the URL makes the page check itself (frames advance, the slider
//! moves the link, figures rendered, no script error) and write the verdict into
//! `<pre id="selftest">`, for the headless-browser test.

mod animation;
mod figures;
mod histograms;
mod markdown;
mod page;
mod pages;
mod tables;

pub use animation::animation;
pub use figures::{figures, scenario};
pub use histograms::histograms;
pub use markdown::markdown;
pub use page::{escape, page, section, shell_line};
pub use pages::{paper_page, run_page, study_page};
pub use tables::{key_values, metrics_table};

#[cfg(test)]
mod tests {
    #[test]
    fn json_cells_are_formatted_for_people() {
        let v = serde_json::json!({
            "x": 0.123456789, "n": 40001, "none": null, "list": [1.23456789, 2.0],
            "words": ["a", "b"], "matrix": [[1.0, 0.5], [0.5, 1.0]],
            "records": [{"lo": 0.0, "hi": 2.0}, {"lo": 2.0, "hi": null}],
            "nested": {"k": 1e-10}
        });
        let html = super::key_values(&v);
        for shown in [
            "<td>0.1235</td>",
            "<td>40001</td>",
            "<td>—</td>",
            "[1.235, 2]",
            "<td>a, b</td>",
            "<table class=\"matrix\"><tr><td>1</td><td>0.5</td></tr>",
            "<th>hi</th><th>lo</th>",
            "<td>1.000e−10</td>",
        ] {
            assert!(html.contains(shown), "{shown} not in {html}");
        }
    }

    use super::{markdown, metrics_table};

    #[test]
    fn the_metrics_table_rounds_names_units_and_flattens() {
        let m = serde_json::json!({
            "settling_time_s": 2.204425064724917,
            "max_abs_u": -0.000012345,
            "max_abs_s": 6.9e-5,
            "gain_check": {"proposed": {"alpha": 5.046204955101405}},
            "rmse_q_estimation_error": null
        });
        let t = metrics_table(&m, "V");
        assert!(t.contains("<td>2.204</td><td>s</td>"), "{t}");
        assert!(
            t.contains("<td>\u{2212}1.234e\u{2212}5</td><td>V</td>"),
            "{t}"
        );
        assert!(
            t.contains("<td>6.900e\u{2212}5</td><td>units of s</td>"),
            "{t}"
        );
        assert!(
            t.contains("<th>gain_check.proposed.alpha</th><td>5.046</td>"),
            "{t}"
        );
        assert!(t.contains("<td>—</td>"), "{t}");
    }

    #[test]
    fn markdown_has_bold_lists_and_escapes() {
        let html = markdown("| a | b |\n|---|---|\n| **1** | 2 < 3 |\n\n- **x**: y\n- z\n\nend **");
        assert!(
            html.contains("<td><strong>1</strong></td><td>2 &lt; 3</td>"),
            "{html}"
        );
        assert!(
            html.contains("<ul>\n<li><strong>x</strong>: y</li>\n<li>z</li>\n</ul>"),
            "{html}"
        );
        // An unpaired marker stays as written.
        assert!(html.contains("<p>end **</p>"), "{html}");
    }
}
