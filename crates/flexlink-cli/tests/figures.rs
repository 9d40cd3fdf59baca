//! Figures and reports: the PNG is the SVG rasterized, curves stay inside their frame
//! (the defect of the old bitmap renderer), and report.html is self-contained.

use flexlink_report::plot::{self, Figure, Frame, PALETTE, PNG_SCALE, line};

mod common;
use common::flexlink;

/// Pixels of palette colour `colors` outside the plot frame and above the legend band,
/// with `margin` pixels of slack for the stroke width and antialiasing.
fn strays(svg: &str, frame: Frame, colors: &[usize], margin: i32) -> usize {
    let pixmap = plot::rasterize(svg, PNG_SCALE).unwrap();
    let s = PNG_SCALE as i32;
    let (x0, y0, x1, y1) = (
        frame.x0 * s - margin,
        frame.y0 * s - margin,
        frame.x1 * s + margin,
        frame.y1 * s + margin,
    );
    let legend = frame.legend_top * s;
    let mut n = 0;
    for y in 0..pixmap.height() as i32 {
        for x in 0..pixmap.width() as i32 {
            let inside = (x0..=x1).contains(&x) && (y0..=y1).contains(&y);
            if inside || y >= legend {
                continue;
            }
            let p = pixmap.pixel(x as u32, y as u32).unwrap().demultiply();
            let hit = colors.iter().any(|&c| {
                let q = PALETTE[c];
                // Exact series colour, up to antialiasing of a full-opacity stroke.
                (p.red() as i32 - q.0 as i32).abs() < 8
                    && (p.green() as i32 - q.1 as i32).abs() < 8
                    && (p.blue() as i32 - q.2 as i32).abs() < 8
                    && p.alpha() > 200
            });
            n += hit as usize;
        }
    }
    n
}

#[test]
fn a_chattering_series_stays_inside_the_frame() {
    // The sliding variable of a noisy run: every sample flips sign, with spikes.
    let t: Vec<f64> = (0..20_000).map(|k| k as f64 * 1e-3).collect();
    let y: Vec<f64> = (0..20_000)
        .map(|k| if k % 2 == 0 { 1.0 } else { -1.0 } * if k % 997 == 0 { 40.0 } else { 1.0 })
        .collect();
    let fig = Figure {
        title: "chattering".to_string(),
        y_label: "s".to_string(),
        y_log10: false,
        x_label: None,
        series: vec![line("s", &t, &y, 0, false)],
    };
    let (svg, frame) = plot::render_svg(&fig, plot::Style::Screen).unwrap();
    assert!(
        frame.x1 > frame.x0 + 500 && frame.y1 > frame.y0 + 300,
        "{frame:?}"
    );
    assert_eq!(strays(&svg, frame, &[0], 3), 0);
    // The check can fail: a colour drawn outside the frame is found.
    let marked = svg.replacen(
        "</svg>",
        // In the SVG's drawing units (a tenth of a pixel): 20 px square at (2, 2).
        "<rect x=\"20\" y=\"20\" width=\"200\" height=\"200\" fill=\"#0072B2\"/></svg>",
        1,
    );
    assert!(strays(&marked, frame, &[0], 3) > 100);
}

#[test]
fn the_png_is_the_svg_rasterized_and_fig3_stays_in_its_axes() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("paper");
    let o = flexlink(&["paper", "--out", out.to_str().unwrap()]);
    assert!(o.status.success());
    let svg = std::fs::read_to_string(out.join("fig3_theta.svg")).unwrap();
    let png = std::fs::read(out.join("fig3_theta.png")).unwrap();
    let again = plot::rasterize(&svg, PNG_SCALE)
        .unwrap()
        .encode_png()
        .unwrap();
    assert!(png == again, "the PNG is not the SVG's rasterization");
    let decoded = resvg::tiny_skia::Pixmap::decode_png(&png).unwrap();
    assert!(decoded.width() >= 1920, "print size");
    // Fig. 3's layout (four legend entries, one row) is that of any four-series figure.
    let t = [0.0, 10.0];
    let y = [0.0, 3.1];
    let same_layout = Figure {
        title: "Fig. 3".to_string(),
        y_label: "θ (rad)".to_string(),
        y_log10: false,
        x_label: None,
        series: (0..4).map(|i| line("x", &t, &y, i, false)).collect(),
    };
    let (_, frame) = plot::render_svg(&same_layout, plot::Style::Screen).unwrap();
    // The three curves (the grey reference line is the colour of antialiased text).
    assert_eq!(strays(&svg, frame, &[0, 1, 2], 3), 0);
}

#[test]
fn report_html_is_self_contained_and_has_every_part() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("run");
    let scenario = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../scenarios/robust_stismc_eq35.toml"
    );
    let o = flexlink(&["run", scenario, "--out", out.to_str().unwrap()]);
    assert!(o.status.success());
    let html = std::fs::read_to_string(out.join("report.html")).unwrap();
    assert!(html.contains("Content-Security-Policy") && html.contains("default-src 'none'"));
    for part in [
        "id=\"metrics\"",
        "id=\"animation-data\"",
        "id=\"slider\"",
        "id=\"play\"",
        "Scenario as resolved",
        "settling_time_s",
    ] {
        assert!(html.contains(part), "missing {part}");
    }
    // Every figure inline, and nothing fetched from anywhere.
    for stem in ["theta", "q", "torque", "sliding_variable", "tip_deflection"] {
        assert!(
            html.contains(&format!("id=\"fig-{stem}\"")),
            "figure {stem}"
        );
    }
    assert!(!html.contains("src=\"") && !html.contains("https://"));
    assert!(!html.replace("http://www.w3.org/", "").contains("http://"));
}
