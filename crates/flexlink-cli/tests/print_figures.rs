//! Figures a journal accepts, checked on everything `flexlink paper` and `flexlink
//! compare` draw in both styles: sub-pixel vector geometry, a PDF twin that parses with
//! the page size of the SVG, a PNG of at least 1920 px, no two curves of a figure alike
//! in (colour, dash, marker), true minus signs, the font named with fallbacks; in the
//! paper style fonts of at least 8 pt at print size and no title (the caption is in
//! figures.md). And `flexlink paper`'s case trajectories are `flexlink run`'s.

use std::collections::HashSet;
use std::path::{Path, PathBuf};

mod common;
use common::{flexlink, stderr};

fn repo(p: &str) -> String {
    format!("{}/../../{p}", env!("CARGO_MANIFEST_DIR"))
}

/// The numbers of every `points="..."` and `d="..."` attribute.
fn coordinates(svg: &str) -> Vec<f64> {
    let mut out = Vec::new();
    for attr in ["points=\"", " d=\""] {
        for part in svg.split(attr).skip(1) {
            let value = part.split('"').next().unwrap_or("");
            out.extend(
                value
                    .split(|c: char| !(c.is_ascii_digit() || c == '.' || c == '-'))
                    .filter_map(|n| n.parse::<f64>().ok()),
            );
        }
    }
    out
}

/// `(viewBox width, display width in CSS px)`.
fn scale(svg: &str) -> (f64, f64) {
    let head = &svg[..svg.find('>').unwrap()];
    let attr = |name: &str| {
        head.split(&format!("{name}=\""))
            .nth(1)
            .unwrap()
            .split('"')
            .next()
            .unwrap()
            .to_string()
    };
    let view: f64 = attr("viewBox").split(' ').nth(2).unwrap().parse().unwrap();
    let w = attr("width");
    let px = match w.strip_suffix("in") {
        Some(inches) => inches.parse::<f64>().unwrap() * 96.0,
        None => w.parse().unwrap(),
    };
    (view, px)
}

/// The curves' (colour, dash, marker) lines of the figure's metadata.
fn curve_styles(svg: &str) -> Vec<String> {
    let meta = svg
        .split("<metadata id=\"flexlink-curves\">")
        .nth(1)
        .and_then(|m| m.split("</metadata>").next())
        .expect("every figure lists its curves");
    meta.lines()
        .filter(|l| !l.trim().is_empty())
        .map(|l| l.splitn(4, '\t').take(3).collect::<Vec<_>>().join(" "))
        .collect()
}

fn repeated(styles: &[String]) -> Option<&String> {
    let mut seen = HashSet::new();
    styles.iter().find(|s| !seen.insert(*s))
}

fn svgs(dir: &Path) -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "svg"))
        .collect();
    v.sort();
    v
}

fn check_dir(dir: &Path, paper: bool) {
    let figures = svgs(dir);
    assert!(
        figures.len() >= 6,
        "{}: {} figures",
        dir.display(),
        figures.len()
    );
    let captions = std::fs::read_to_string(dir.join("figures.md")).unwrap();
    for svg_path in figures {
        let name = svg_path.display().to_string();
        let svg = std::fs::read_to_string(&svg_path).unwrap();
        // Sub-pixel geometry: at least 0.1 px of resolution, and used.
        let (view, px) = scale(&svg);
        let per_px = view / px;
        assert!(per_px >= 10.0, "{name}: {per_px} units per px");
        let coords = coordinates(&svg);
        assert!(coords.len() > 100, "{name}");
        assert!(
            coords.iter().any(|c| (c / per_px).fract().abs() > 1e-6),
            "{name}: every coordinate is a whole pixel"
        );
        // The font named, with fallbacks; true minus signs in the text.
        assert!(svg.contains("font-family=\"DejaVu Sans, "), "{name}");
        assert!(!svg.contains("font-family=\"sans-serif\""), "{name}");
        for text in svg.split("<text").skip(1) {
            let shown = text
                .split('>')
                .nth(1)
                .unwrap_or("")
                .split('<')
                .next()
                .unwrap_or("");
            let bytes = shown.as_bytes();
            let hyphen_number = bytes
                .windows(2)
                .any(|w| w[0] == b'-' && w[1].is_ascii_digit());
            assert!(!hyphen_number, "{name}: a hyphen for a minus in {shown:?}");
        }
        // Curves told apart by colour, dash and marker.
        let styles = curve_styles(&svg);
        assert!(!styles.is_empty(), "{name}");
        assert_eq!(repeated(&styles), None, "{name}: two curves alike");
        // The PDF twin parses and has the SVG's page size (1 px = 0.75 pt).
        let pdf = lopdf::Document::load(svg_path.with_extension("pdf")).unwrap();
        let pages = pdf.get_pages();
        assert_eq!(pages.len(), 1, "{name}");
        let page = pdf.get_object(*pages.values().next().unwrap()).unwrap();
        let media = page
            .as_dict()
            .unwrap()
            .get(b"MediaBox")
            .unwrap()
            .as_array()
            .unwrap();
        let width = media[2]
            .as_float()
            .map(|f| f as f64)
            .or_else(|_| media[2].as_i64().map(|i| i as f64))
            .unwrap();
        assert!(
            (width - 0.75 * px).abs() < 1.0,
            "{name}: PDF {width} pt for {px} px"
        );
        // The PNG twin, wide enough for print.
        let png = resvg::tiny_skia::Pixmap::load_png(svg_path.with_extension("png")).unwrap();
        assert!(png.width() >= 1920, "{name}: {} px", png.width());
        let stem = svg_path.file_stem().unwrap().to_string_lossy().to_string();
        assert!(
            captions.contains(&format!("`{stem}`")),
            "{stem} has no caption"
        );
        if paper {
            let pt = view / (px * 0.75);
            for part in svg.split("font-size=\"").skip(1) {
                let size: f64 = part
                    .split('"')
                    .next()
                    .unwrap()
                    .trim_end_matches("px")
                    .parse()
                    .unwrap();
                assert!(size / pt >= 8.0 - 1e-9, "{name}: {} pt", size / pt);
            }
        }
    }
}

#[test]
fn every_figure_is_print_ready_in_both_styles() {
    let tmp = tempfile::tempdir().unwrap();
    for (style, paper) in [("screen", false), ("paper", true)] {
        let out = tmp.path().join(style);
        let o = flexlink(&[
            "paper",
            "--figure-style",
            style,
            "--out",
            out.to_str().unwrap(),
        ]);
        assert!(o.status.success(), "{}", stderr(&o));
        check_dir(&out, paper);
        let compare = tmp.path().join(format!("compare_{style}"));
        let o = flexlink(&[
            "compare",
            "--figure-style",
            style,
            "--out",
            compare.to_str().unwrap(),
        ]);
        assert!(o.status.success(), "{}", stderr(&o));
        check_dir(&compare, paper);
        // No title is drawn in the paper style; the screen style keeps it.
        let fig3 = std::fs::read_to_string(out.join("fig3_theta.svg")).unwrap();
        assert_eq!(fig3.contains("prediction horizons"), !paper, "{style}");
    }
}

#[test]
fn the_checks_can_fail() {
    let alike = vec![
        "#0072b2 solid Circle".to_string(),
        "#0072b2 solid Circle".to_string(),
    ];
    assert!(repeated(&alike).is_some());
    let whole = "<svg width=\"960\" height=\"540\" viewBox=\"0 0 9600 5400\"><polyline points=\"10,20 30,40\"/></svg>";
    assert!(coordinates(whole).iter().all(|c| (c / 10.0).fract() == 0.0));
}

#[test]
fn paper_writes_every_cases_trajectory_as_run_does() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("paper");
    let o = flexlink(&["paper", "--no-plots", "--out", out.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    for dir in [
        "case1",
        "case2",
        "case3",
        "robust_disturbed",
        "robust_stismc_eq34",
        "robust_stismc_eq35",
        "robust_stismc_eq35_proposed",
        "robust_sign",
        "robust_mismatch_none",
        "robust_mismatch_stismc",
    ] {
        assert!(out.join(dir).join("trajectory.csv").is_file(), "{dir}");
        assert!(out.join(dir).join("metrics.json").is_file(), "{dir}");
    }
    let run = tmp.path().join("run");
    let o = flexlink(&[
        "run",
        &repo("scenarios/paper_case2.toml"),
        "--no-plots",
        "--out",
        run.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(
        std::fs::read(out.join("case2/trajectory.csv")).unwrap(),
        std::fs::read(run.join("trajectory.csv")).unwrap()
    );
}
